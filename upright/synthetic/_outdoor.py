"""Outdoor scenes: sky, a ground plane meeting a straight horizon at latitude 0, and objects standing on it.

Camera at (0, 0, 1.5) m, z up. "outdoor" scenes hold buildings with window grids, poles, trees and
maybe a road; "sparse" scenes (open field, desert, sea) hold only sky, horizon and perhaps a distant hill
band, the hard case for a gravity estimator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from upright.synthetic import _noise as nz
from upright.synthetic._shadow import Occluders, sun_visibility
from upright.synthetic._trace import (
    Box,
    Frame,
    GBuffer,
    Surface,
    surface,
    trace_box,
    trace_cylinder,
    trace_ground,
    trace_sphere,
)
from upright.synthetic.textures import Texture, textured_colour

SKY, GROUND, BUILDING, POLE, TRUNK, CROWN, HILL, CLUTTER = 0, 1, 2, 3, 4, 5, 6, 7
CAMERA = (0.0, 0.0, 1.5)
HILL_DISTANCE = 1e4  # metres: the hill band is a backdrop behind every object

GROUND_COLOURS = {
    "grass": np.array([[0.24, 0.36, 0.13], [0.33, 0.42, 0.16], [0.20, 0.30, 0.12]]),
    "dirt": np.array([[0.45, 0.37, 0.27], [0.52, 0.45, 0.33]]),
    "desert": np.array([[0.76, 0.62, 0.42], [0.70, 0.55, 0.36], [0.82, 0.70, 0.52]]),
    "sea": np.array([[0.05, 0.17, 0.27], [0.04, 0.22, 0.28], [0.08, 0.15, 0.22]]),
    "paving": np.array([[0.55, 0.53, 0.50], [0.48, 0.46, 0.44]]),
}
BUILDING_COLOURS = np.array(
    [
        [0.78, 0.75, 0.68],
        [0.65, 0.62, 0.58],
        [0.55, 0.32, 0.25],
        [0.72, 0.60, 0.45],
        [0.50, 0.55, 0.60],
        [0.85, 0.83, 0.78],
        [0.40, 0.40, 0.42],
    ],
    np.float32,
)


@dataclass
class Sky:
    zenith: np.ndarray
    horizon: np.ndarray
    sun: np.ndarray  # unit direction
    cloud_cover: float  # threshold shift: 0 clear … 1 overcast
    overcast: bool


@dataclass
class Building:
    box: Box
    colour: np.ndarray
    period: tuple[float, float]  # window spacing along the facade and between floors
    fill: tuple[float, float]  # window fraction of each period
    glass: bool


@dataclass
class Scene:
    yaw: float
    sky: Sky
    ground: str
    ground_colour: np.ndarray
    haze: float  # visibility distance (metres)
    hills: tuple[float, float] | None  # base and amplitude of the hill band elevation (radians)
    hill_colour: np.ndarray
    road: tuple[float, float, float] | None  # direction angle, signed offset of its axis, width
    buildings: list[Building] = field(default_factory=list)
    poles: list[tuple[float, float, float, float]] = field(default_factory=list)  # x, y, radius, height
    trees: list[tuple[float, float, float, float, float]] = field(default_factory=list)  # x,y,r,h,R
    pole_colour: np.ndarray = field(default_factory=lambda: np.full(3, 0.4, np.float32))
    grids: tuple[np.ndarray, np.ndarray] = (np.zeros(1), np.zeros(1))
    ambient: float = 0.5
    sun_power: float = 0.8
    wall_texture: Texture | None = None  # a real patch instead of the facade colours
    ground_texture: Texture | None = None  # ... and of the ground's (not the sea)
    clutter: list[tuple[Box, np.ndarray]] = field(default_factory=list)  # cars, kiosks, benches, bins
    occluders: Occluders | None = None  # what casts the sun's shadows (None: no cast shadows)


CLUTTER_COLOURS = np.array(
    [[0.7, 0.1, 0.1], [0.15, 0.2, 0.45], [0.85, 0.85, 0.85], [0.1, 0.1, 0.1], [0.5, 0.5, 0.52], [0.35, 0.3, 0.2]],
    np.float32,
)


def _pick(rng: np.random.Generator, palette: np.ndarray, jitter: float = 0.05) -> np.ndarray:
    colour = palette[rng.integers(len(palette))] * rng.uniform(1 - jitter, 1 + jitter, 3)
    return np.clip(colour, 0, 1).astype(np.float32)


def _sky(rng: np.random.Generator) -> Sky:
    elevation, azimuth = math.radians(rng.uniform(8, 65)), rng.uniform(-math.pi, math.pi)
    sun = np.array(
        [math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth), math.sin(elevation)],
        np.float32,
    )
    overcast = bool(rng.random() < 0.15)
    if overcast:
        grey = rng.uniform(0.68, 0.85)
        zenith = np.array([grey, grey, grey * 1.03], np.float32) * rng.uniform(0.9, 1.0)
        horizon = np.array([grey, grey, grey], np.float32) * 1.08
        cover = 0.9
    else:
        zenith = _pick(rng, np.array([[0.22, 0.42, 0.80], [0.30, 0.50, 0.85], [0.35, 0.55, 0.78]]))
        horizon = _pick(rng, np.array([[0.78, 0.86, 0.95], [0.85, 0.88, 0.92], [0.90, 0.86, 0.80]]), 0.03)
        cover = rng.choice([0.0, rng.uniform(0.2, 0.6)], p=[0.35, 0.65])
    return Sky(zenith, horizon, sun, float(cover), overcast)


def layout(rng: np.random.Generator, sparse: bool) -> Scene:
    """Draw a random landscape (sparse: no objects, only sky, ground and maybe hills)."""
    sky = _sky(rng)
    if sparse:
        ground = str(rng.choice(["grass", "desert", "sea", "dirt"], p=[0.3, 0.3, 0.3, 0.1]))
    else:
        ground = str(rng.choice(["grass", "dirt", "paving", "paving"]))
    hills = None
    if rng.random() < (0.35 if sparse else 0.6):
        hills = (math.radians(rng.uniform(0.3, 1.5)), math.radians(rng.uniform(0.5, 4.0)))
    scene = Scene(
        yaw=rng.uniform(-math.pi, math.pi),
        sky=sky,
        ground=ground,
        ground_colour=_pick(rng, GROUND_COLOURS[ground].astype(np.float32)),
        haze=rng.uniform(150, 800),
        hills=hills,
        hill_colour=_pick(rng, np.array([[0.30, 0.38, 0.32], [0.38, 0.40, 0.45], [0.45, 0.42, 0.38]])),
        road=None,
        grids=(nz.make_grid(rng), nz.make_grid(rng)),
        ambient=rng.uniform(0.45, 0.6) if not sky.overcast else rng.uniform(0.7, 0.85),
        sun_power=rng.uniform(0.6, 0.9) if not sky.overcast else 0.1,
    )
    if not sparse:
        _place_objects(rng, scene)
    return scene


def _place_objects(rng: np.random.Generator, scene: Scene) -> None:
    """Buildings (a shared street-grid orientation), a road, street poles and trees."""
    urban = scene.ground == "paving" or rng.random() < 0.3
    grid_angle = rng.uniform(-math.pi, math.pi)
    if urban and rng.random() < 0.7:
        scene.road = (grid_angle, rng.uniform(-8, 8), rng.uniform(6, 12))
    n_buildings = int(rng.integers(4, 13)) if urban else int(rng.integers(0, 4))
    for _ in range(n_buildings):
        for _ in range(10):
            hx, hy = rng.uniform(4, 15), rng.uniform(4, 15)
            dist, az = rng.uniform(12, 110), rng.uniform(-math.pi, math.pi)
            x, y = dist * math.cos(az), dist * math.sin(az)
            angle = grid_angle + (rng.normal(0, 0.1) if rng.random() < 0.3 else 0.0)
            box = Box(x, y, hx, hy, 0.0, rng.uniform(6, 45), angle)
            if box.contains_xy(0, 0, margin=3.0) or _on_road(scene.road, box):
                continue
            glass = bool(rng.random() < 0.2)
            period = (rng.uniform(1.4, 3.5), rng.uniform(2.9, 3.6))
            fill = (rng.uniform(0.4, 0.75), rng.uniform(0.4, 0.65)) if not glass else (0.94, 0.9)
            colour = _pick(rng, BUILDING_COLOURS, 0.08)
            if glass:
                colour = np.array([0.35, 0.42, 0.48], np.float32) * rng.uniform(0.8, 1.1)
            scene.buildings.append(Building(box, colour, period, fill, glass))
            break
    scene.pole_colour = _pick(rng, np.array([[0.42, 0.43, 0.45], [0.22, 0.22, 0.24], [0.40, 0.30, 0.20]]))
    if scene.road is not None and rng.random() < 0.8:
        # Street lamps at a regular spacing along one kerb.
        angle, offset, width = scene.road
        side = rng.choice([-1, 1])
        spacing = rng.uniform(12, 30)
        ux, uy, vx, vy = math.cos(angle), math.sin(angle), -math.sin(angle), math.cos(angle)
        kerb = offset + side * (width / 2 + 0.6)
        height = rng.uniform(5, 9)
        for k in range(-4, 5):
            s = k * spacing + rng.uniform(-1, 1)
            scene.poles.append((ux * s + vx * kerb, uy * s + vy * kerb, 0.09, height))
    for _ in range(int(rng.integers(0, 5))):
        dist, az = rng.uniform(2.5, 40), rng.uniform(-math.pi, math.pi)
        scene.poles.append((dist * math.cos(az), dist * math.sin(az), rng.uniform(0.05, 0.15), rng.uniform(3, 8)))
    scene.poles = [p for p in scene.poles if math.hypot(p[0], p[1]) > p[2] + 1.0]
    for _ in range(int(rng.integers(1, 6) if urban else rng.integers(3, 12))):
        big = rng.uniform(1.2, 3.5)
        dist, az = rng.uniform(big + 2.0, 60), rng.uniform(-math.pi, math.pi)
        x, y = dist * math.cos(az), dist * math.sin(az)
        if any(b.box.contains_xy(x, y, big) for b in scene.buildings):
            continue
        scene.trees.append((x, y, rng.uniform(0.1, 0.3), rng.uniform(1.8, 4.0), big))


def add_clutter(rng: np.random.Generator, scene: Scene, amount: float) -> None:
    """Street furniture: about 3·amount boxes 3–25 m away (cars along the street grid, kiosks, benches, bins)
    and 3·amount more poles, none on the camera or inside a building."""
    grid_angle = scene.road[0] if scene.road is not None else rng.uniform(-math.pi, math.pi)
    for _ in range(int(rng.poisson(3 * amount))):
        kind = rng.choice(["car", "car", "kiosk", "bench", "bin"])
        hx, hy, tall = {
            "car": (rng.uniform(0.8, 1.0), rng.uniform(2.0, 2.5), rng.uniform(1.3, 1.8)),
            "kiosk": (rng.uniform(0.8, 2.0), rng.uniform(0.8, 2.0), rng.uniform(2.2, 3.0)),
            "bench": (rng.uniform(0.25, 0.35), rng.uniform(0.8, 1.2), rng.uniform(0.45, 0.9)),
            "bin": (0.3, 0.3, rng.uniform(0.8, 1.1)),
        }[kind]
        dist, az = rng.uniform(3, 25), rng.uniform(-math.pi, math.pi)
        angle = grid_angle + (math.pi / 2 if rng.random() < 0.5 else 0.0) + rng.normal(0, 0.05)
        box = Box(dist * math.cos(az), dist * math.sin(az), hx, hy, 0.0, tall, angle)
        if box.contains_xy(0, 0, margin=1.0) or any(b.box.contains_xy(box.cx, box.cy, 1.0) for b in scene.buildings):
            continue
        scene.clutter.append((box, _pick(rng, CLUTTER_COLOURS, 0.1)))
    for _ in range(int(rng.poisson(3 * amount))):
        dist, az = rng.uniform(2.5, 30), rng.uniform(-math.pi, math.pi)
        scene.poles.append((dist * math.cos(az), dist * math.sin(az), rng.uniform(0.04, 0.12), rng.uniform(2, 6)))


def _on_road(road: tuple[float, float, float] | None, box: Box) -> bool:
    if road is None:
        return False
    angle, offset, width = road
    xs, ys = box.corners()
    across = -math.sin(angle) * xs + math.cos(angle) * ys - offset
    lim = width / 2 + 3.0  # road plus pavement
    return not (np.all(across > lim) or np.all(across < -lim))


def render_outdoor(
    rng: np.random.Generator,
    height: int,
    sparse: bool,
    textures: dict[str, Texture],
    clutter: float,
    clutter_rng: np.random.Generator,
    shadows: bool,
) -> np.ndarray:
    """Linear-ish RGB float32 H×W×3 render of a random landscape; ``textures`` (``"wall"``, ``"ground"``: real
    patches of :mod:`upright.synthetic.textures`) replace the facades' and the ground's colours; ``clutter`` > 0
    adds street furniture and more poles (not to sparse scenes), drawn from ``clutter_rng``; ``shadows``: every
    object casts the sun's shadow (on the ground and on each other), unless the sky is overcast."""
    scene = layout(rng, sparse)
    if clutter > 0 and not sparse:
        add_clutter(clutter_rng, scene, clutter)
    if shadows and not scene.sky.overcast:
        scene.occluders = occluders(scene)
    scene.wall_texture, scene.ground_texture = textures.get("wall"), textures.get("ground")
    frame = Frame(height, scene.yaw)
    gb = GBuffer(frame.h, frame.w)
    trace_ground(frame, gb, CAMERA, GROUND)
    if scene.hills is not None:
        _trace_hills(frame, gb, scene)
    for k, b in enumerate(scene.buildings):
        trace_box(frame, gb, CAMERA, b.box, BUILDING, k)
    for k, (x, y, r, h) in enumerate(scene.poles):
        trace_cylinder(frame, gb, CAMERA, (x, y), r, 0.0, h, POLE, k)
    for k, (x, y, r, h, big) in enumerate(scene.trees):
        trace_cylinder(frame, gb, CAMERA, (x, y), r, 0.0, h + 0.5 * big, TRUNK, k)
        trace_sphere(frame, gb, CAMERA, (x, y, h + 0.7 * big), big, CROWN, k)
    for k, (box, _) in enumerate(scene.clutter):
        trace_box(frame, gb, CAMERA, box, CLUTTER, k)
    out = np.zeros((frame.h * frame.w, 3), np.float32)
    sky_colour = _sky_shader(scene)
    idx = np.flatnonzero(gb.mat.ravel() == SKY)
    if idx.size:
        out[idx] = sky_colour(frame.dx.ravel()[idx], frame.dy.ravel()[idx], frame.dz.ravel()[idx], frame)
    for mat, shade in (
        (GROUND, _shade_ground),
        (HILL, _shade_hills),
        (BUILDING, _shade_buildings),
        (POLE, _shade_poles),
        (TRUNK, _shade_trunks),
        (CROWN, _shade_crowns),
        (CLUTTER, _shade_clutter),
    ):
        s = surface(frame, gb, CAMERA, mat)
        if s is None:
            continue
        colour = shade(s, scene, sky_colour, frame)
        # Aerial perspective: distant surfaces fade towards the horizon colour, never fully (the horizon
        # line must stay visible).
        mix = 0.65 * (1 - np.exp(-s.t / np.float32(scene.haze)))
        out[s.idx] = colour + (scene.sky.horizon - colour) * mix[:, None]
    return out.reshape(frame.h, frame.w, 3)


def _sky_shader(scene: Scene):
    """A function (dx, dy, dz, frame, clouds=True) -> sky colours in those directions (also for reflections)."""
    sky = scene.sky
    g0, g1 = scene.grids

    # Sky colour = weights (N×4) @ basis (4×3): horizon, zenith, cloud and sun colours. One small matmul
    # instead of a dozen N×3 blends.
    cloud_colour = sky.horizon if sky.overcast else np.full(3, 0.95, np.float32)
    basis = np.stack([sky.horizon, sky.zenith, cloud_colour, np.array([1.0, 0.95, 0.85], np.float32)])
    basis = basis.astype(np.float32)

    def colour(dx: np.ndarray, dy: np.ndarray, dz: np.ndarray, frame: Frame, clouds: bool = True) -> np.ndarray:
        weights = np.empty((dx.size, 4), np.float32)
        e = np.clip(dz, 0, 1)
        zenith = np.sqrt(e)
        cos_sun = np.minimum(dx * sky.sun[0] + dy * sky.sun[1] + dz * sky.sun[2], 1) - 1
        glow = 0.35 * np.exp(cos_sun * 6) + 2.0 * np.exp(cos_sun * 2500)
        if clouds and sky.cloud_cover > 0:
            # Clouds live on a plane above the camera: perspective squeezes them towards the horizon.
            lift = e + 0.06
            scale = np.float32(1.2) / lift
            fp = scale * np.float32(frame.pixel) / lift
            dens = nz.fbm(dx * scale, dy * scale, g0, fp, octaves=3, gain=0.55)
            cover = np.clip((dens + 0.6 * sky.cloud_cover - 0.25) * 3.0, 0, 1)
            cover *= np.clip(e / 0.04, 0, 1) * 0.5 + 0.5
            # Cloud brightness: overcast decks vary around the horizon grey, fair-weather clouds have
            # darker, denser cores.
            shade = 0.85 + 0.2 * dens if sky.overcast else 0.95 - 0.25 * np.clip(dens, 0, 1)
            clear = 1 - cover
            weights[:, 0] = clear * (1 - zenith)
            weights[:, 1] = clear * zenith
            weights[:, 2] = cover * shade
            weights[:, 3] = glow * (1 - 0.8 * cover)
        else:
            weights[:, 0] = 1 - zenith
            weights[:, 1] = zenith
            weights[:, 2] = 0
            weights[:, 3] = glow
        return weights @ basis

    return colour


def _trace_hills(frame: Frame, gb: GBuffer, scene: Scene) -> None:
    """A far backdrop: sky pixels below an elevation that varies smoothly (and periodically) in azimuth."""
    base, amp = scene.hills
    g1 = scene.grids[1]
    for win in frame.window(-math.pi, math.pi, 0.0, base + amp):
        dx, dy, dz = frame.dx[win], frame.dy[win], frame.dz[win]
        rho = np.sqrt(dx * dx + dy * dy)
        # Noise on a circle of radius 3 is periodic in azimuth: no seam at ±180°.
        ridge = nz.fbm(dx / rho * 3 + 11, dy / rho * 3 + 5, g1, np.float32(frame.pixel * 3), octaves=4)
        elev = base + amp * np.clip(0.5 + ridge, 0, 1)
        hit = (dz >= 0) & (dz < np.sin(elev) * 1.0) & (gb.t[win] == np.inf)
        gb.write(win, hit, t=HILL_DISTANCE, mat=HILL, obj=0, nx=0.0, ny=0.0, nz=1.0, u=dx[hit], v=dz[hit])


def occluders(scene: Scene) -> Occluders:
    """The scene's solid objects: buildings and street furniture, poles and trunks, tree crowns."""
    return Occluders(
        boxes=[b.box for b in scene.buildings] + [box for box, _ in scene.clutter],
        cylinders=[(x, y, r, 0.0, h) for x, y, r, h in scene.poles]
        + [(x, y, r, 0.0, h + 0.5 * big) for x, y, r, h, big in scene.trees],
        spheres=[(x, y, h + 0.7 * big, big) for x, y, _, h, big in scene.trees],
    )


def _lambert(s: Surface, scene: Scene) -> np.ndarray:
    """Sky light (more on upward faces) plus direct sun, past the scene's occluders when it casts shadows."""
    sun = scene.sky.sun
    ndl = np.maximum(s.nx * sun[0] + s.ny * sun[1] + s.nz * sun[2], 0)
    if scene.occluders is not None:
        lit = np.flatnonzero(ndl > 0)
        points = (s.px[lit], s.py[lit], s.pz[lit])
        ndl[lit] *= sun_visibility(points, sun, scene.occluders, 0.5 * s.footprint[lit])
    return np.float32(scene.ambient) * (0.7 + 0.3 * s.nz) + np.float32(scene.sun_power) * ndl


def _shade_ground(s: Surface, scene: Scene, sky_colour, frame: Frame) -> np.ndarray:
    g0, g1 = scene.grids
    fp, u, v = s.footprint, s.u, s.v
    base = scene.ground_colour
    if scene.ground == "sea":
        waves = nz.fbm(u * 0.15, v * 0.6, g0, fp * 0.6, octaves=4)
        # Fresnel: grazing views reflect the sky, steep views show the dark water.
        fres = 0.02 + 0.6 * (1 - np.minimum(-s.dz * 1.3, 1)) ** 5
        # Mirror direction, wobbled by the waves and renormalised.
        rz = np.maximum(-s.dz + 0.05 * waves, 0)
        norm = 1 / np.sqrt(s.dx * s.dx + s.dy * s.dy + rz * rz)
        refl = sky_colour(s.dx * norm, s.dy * norm, rz * norm, frame, clouds=False) * 0.8
        water = base * (1 + 0.25 * waves)[:, None]
        return water + (refl - water) * fres[:, None]
    # One broad fbm (10 m patches down to ~0.5 m) and one fine grain layer; dry patches reuse the broad one.
    broad = nz.fbm(u * 0.08, v * 0.08, g0, fp * 0.08, octaves=4, gain=0.6)
    fine = nz.fbm(u * 6, v * 6, g1, fp * 6, octaves=2)
    if scene.ground_texture is not None:
        base = textured_colour(scene.ground_texture, base, u, v, fp)
    colour = base * (1 + 0.3 * broad + 0.12 * fine)[:, None]
    if scene.ground == "grass":
        dry = np.clip(broad * 2.5 - 0.3, 0, 1)
        colour = colour + (np.array([0.45, 0.42, 0.2], np.float32) - colour) * (0.5 * dry)[:, None]
    elif scene.ground == "desert":
        across = u * 0.8 + v * 0.6 + 3.0 * broad  # wind ripples, warped by the dunes
        ripple = np.sin(across * (2 * np.pi / 0.6)) * nz.fade(fp / 0.6)
        colour *= (1 + 0.08 * ripple)[:, None]
    elif scene.ground == "paving":
        tiles = np.maximum(nz.lines(u, 0.5, 0.01, fp), nz.lines(v, 0.5, 0.01, fp))
        colour *= (1 - 0.3 * tiles + 0.06 * nz.cell_value(u / 0.5, v / 0.5, g1) * nz.fade(fp / 0.5))[:, None]
    if scene.road is not None:
        colour = _paint_road(colour, s, scene)
    return colour * _lambert(s, scene)[:, None]


def _paint_road(colour: np.ndarray, s: Surface, scene: Scene) -> np.ndarray:
    """Asphalt strip with kerb lines and a dashed centre line: straight lines converging to the horizon."""
    angle, offset, width = scene.road
    g0, _ = scene.grids
    fp = s.footprint
    ca, sa = np.float32(math.cos(angle)), np.float32(math.sin(angle))
    along = ca * s.u + sa * s.v
    across = -sa * s.u + ca * s.v - np.float32(offset)
    road = nz.box(across, -width / 2, width / 2, fp)
    asphalt = np.float32(0.3) * (1 + 0.12 * nz.fbm(s.u * 3, s.v * 3, g0, fp * 3))
    paint = nz.lines(across, 1e4, 0.15, fp) * (1 - nz.lines(along, 6.0, 3.0, fp))
    kerb = np.maximum(
        nz.lines(across - width / 2 + 0.3, 1e4, 0.1, fp), nz.lines(across + width / 2 - 0.3, 1e4, 0.1, fp)
    )
    tarmac = asphalt + (0.75 - asphalt) * np.maximum(paint, kerb)
    return colour + (tarmac[:, None] - colour) * road[:, None]


def _shade_hills(s: Surface, scene: Scene, sky_colour, frame: Frame) -> np.ndarray:
    g0, _ = scene.grids
    tone = 1 + 0.15 * nz.fbm(s.u * 40, s.v * 400, g0, np.float32(frame.pixel * 400), octaves=2)
    # The haze mix in render_outdoor adds the rest of the distance fade.
    return scene.hill_colour * tone[:, None] * np.float32(0.8 + 0.4 * scene.ambient)


def _shade_buildings(s: Surface, scene: Scene, sky_colour, frame: Frame) -> np.ndarray:
    g0, _ = scene.grids
    fp = s.footprint
    b = scene.buildings
    colour = np.stack([x.colour for x in b])[s.obj]
    if scene.wall_texture is not None:
        colour = textured_colour(scene.wall_texture, colour.mean(0), s.u, s.v, fp, CAMERA[2])
    pu = np.array([x.period[0] for x in b], np.float32)[s.obj]
    pv = np.array([x.period[1] for x in b], np.float32)[s.obj]
    fu = np.array([x.fill[0] for x in b], np.float32)[s.obj]
    fv = np.array([x.fill[1] for x in b], np.float32)[s.obj]
    top = np.array([x.box.z1 for x in b], np.float32)[s.obj]
    side = np.abs(s.nz) < 0.5
    # Windows are the gaps between "lines" of wall; lines() filters them per period, so the mean of a
    # window grid far away is the mix of wall and glass colours.
    wall_u = nz.lines(s.u, pu, (1 - fu) * pu, fp)
    wall_v = nz.lines(s.v - 0.5 * pv, pv, (1 - fv) * pv, fp)
    window = (1 - wall_u) * (1 - wall_v) * side * nz.box(s.v, 1.0, 1e4, fp) * nz.box(s.v, -1.0, top - 1.0, fp)
    glass = np.array([0.10, 0.13, 0.17], np.float32) + 0.25 * np.clip(-s.dz + 0.3, 0, 1)[:, None] * np.array(
        [0.6, 0.7, 0.8], np.float32
    )
    wall = colour * (1 + 0.06 * nz.fbm(s.u * 0.5, s.v * 0.5, g0, fp * 0.5))[:, None]
    # Cornice band at the top, flat dark roofs.
    wall *= (1 - 0.3 * nz.box(s.v, top - 0.6, top + 1.0, fp) * side)[:, None]
    wall = np.where(side[:, None], wall, np.float32(0.32))
    out = wall + (glass - wall) * window[:, None]
    return out * _lambert(s, scene)[:, None]


def _shade_clutter(s: Surface, scene: Scene, sky_colour, frame: Frame) -> np.ndarray:
    g0, _ = scene.grids
    colour = np.stack([c for _, c in scene.clutter])[s.obj]
    # Darker lower part (wheels, shade under a bench), a little grain.
    colour = colour * (1 - 0.5 * nz.box(s.pz, -1.0, 0.35, s.footprint))[:, None]
    return colour * (1 + 0.05 * nz.fbm(s.u * 2, s.v * 2, g0, s.footprint * 2))[:, None] * _lambert(s, scene)[:, None]


def _shade_poles(s: Surface, scene: Scene, sky_colour, frame: Frame) -> np.ndarray:
    return scene.pole_colour * _lambert(s, scene)[:, None]


def _shade_trunks(s: Surface, scene: Scene, sky_colour, frame: Frame) -> np.ndarray:
    g0, _ = scene.grids
    bark = 1 + 0.2 * nz.fbm(s.u * 30, s.v * 3, g0, s.footprint * 30, octaves=2)
    return np.array([0.30, 0.22, 0.15], np.float32) * bark[:, None] * _lambert(s, scene)[:, None]


def _shade_crowns(s: Surface, scene: Scene, sky_colour, frame: Frame) -> np.ndarray:
    g0, g1 = scene.grids
    leaves = nz.fbm(s.u * 1.5, s.v * 1.5, g1, s.footprint * 1.5, octaves=3)
    # One random hue shift per tree, read from the noise lattice.
    shift = g0[(s.obj.astype(np.int32) * 37) % g0.size]
    tint = np.array([0.20, 0.36, 0.12], np.float32) + np.array([0.10, 0.08, 0.02], np.float32) * shift[:, None]
    # Leaf clumps: dark gaps where the noise is low (self-shadowing inside the crown).
    return tint * (0.8 + 0.45 * leaves)[:, None] * _lambert(s, scene)[:, None]
