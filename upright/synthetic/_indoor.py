"""Indoor scenes: one Manhattan room with doors, windows, ceiling lights and furniture boxes.

The room is [0, sx]×[0, sy]×[0, sz] (metres, z up); the camera stands inside it at 1–1.8 m. Gravity cues a
network can learn from: vertical wall corners, door and window jambs, furniture edges and table legs
(meridians in ERP), the floor/wall and wall/ceiling junctions, and brighter ceilings and windows above a
darker floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from upright.synthetic import _noise as nz
from upright.synthetic._shadow import Occluders, point_visibility, sun_visibility
from upright.synthetic._trace import Box, Frame, GBuffer, Surface, surface, trace_box, trace_room
from upright.synthetic.textures import Texture, textured_colour

WALL, FLOOR, CEILING, FURNITURE = 1, 2, 3, 4

WALL_COLOURS = np.array(
    [
        [0.86, 0.84, 0.80],
        [0.90, 0.89, 0.86],
        [0.80, 0.76, 0.68],
        [0.72, 0.75, 0.76],
        [0.70, 0.78, 0.74],
        [0.84, 0.78, 0.66],
        [0.62, 0.66, 0.74],
        [0.78, 0.62, 0.56],
    ],
    np.float32,
)
FLOOR_COLOURS = {
    "tiles": np.array([[0.75, 0.74, 0.70], [0.55, 0.52, 0.48], [0.40, 0.40, 0.42], [0.70, 0.62, 0.52]]),
    "planks": np.array([[0.55, 0.38, 0.22], [0.66, 0.50, 0.33], [0.42, 0.28, 0.17], [0.72, 0.60, 0.45]]),
    "carpet": np.array([[0.45, 0.42, 0.38], [0.35, 0.38, 0.45], [0.50, 0.30, 0.28], [0.38, 0.42, 0.34]]),
    "concrete": np.array([[0.52, 0.52, 0.50], [0.60, 0.58, 0.55], [0.45, 0.46, 0.48]]),
}
FURNITURE_COLOURS = np.array(
    [
        [0.50, 0.33, 0.20],
        [0.68, 0.52, 0.36],
        [0.85, 0.84, 0.82],
        [0.25, 0.25, 0.27],
        [0.45, 0.48, 0.55],
        [0.55, 0.22, 0.20],
        [0.30, 0.40, 0.32],
        [0.72, 0.68, 0.58],
    ],
    np.float32,
)


@dataclass
class Opening:
    """A door or window on wall `wall` (0..3): u in [u0, u1] along the wall, height in [v0, v1]."""

    kind: str  # "door", "doorway" (open, dark), "window" or "picture" (hung on the wall)
    wall: int
    u0: float
    u1: float
    v0: float
    v1: float
    colour: np.ndarray


@dataclass
class Room:
    size: tuple[float, float, float]
    camera: tuple[float, float, float]
    yaw: float
    boxes: list[Box] = field(default_factory=list)
    box_colours: list[np.ndarray] = field(default_factory=list)
    openings: list[Opening] = field(default_factory=list)
    lights: list[tuple[float, float, float, float]] = field(default_factory=list)  # x, y, half size, round
    point_lights: list[tuple[float, float, float, float]] = field(default_factory=list)  # x, y, z, power
    wall_colours: np.ndarray = field(default_factory=lambda: WALL_COLOURS[:4])
    wall_style: str = "plain"
    floor_style: str = "tiles"
    floor_colour: np.ndarray = field(default_factory=lambda: FLOOR_COLOURS["tiles"][0])
    floor_period: float = 0.5
    ceiling_tiles: bool = False
    ambient: float = 0.5
    grids: tuple[np.ndarray, np.ndarray] = (np.zeros(1), np.zeros(1))
    wall_texture: Texture | None = None  # a real patch instead of the wall colours (not on brick walls)
    floor_texture: Texture | None = None
    shadows: bool = False  # the furniture casts the ceiling lights' shadows (and the sun's)
    sun: np.ndarray | None = None  # unit direction towards the sun, shining in through the windows
    sun_power: float = 0.0


PICTURE_COLOURS = np.array(
    [
        [0.75, 0.30, 0.22],
        [0.25, 0.40, 0.65],
        [0.85, 0.75, 0.35],
        [0.30, 0.55, 0.35],
        [0.90, 0.90, 0.88],
        [0.2, 0.2, 0.2],
    ],
    np.float32,
)


def _pick(rng: np.random.Generator, palette: np.ndarray, jitter: float = 0.04) -> np.ndarray:
    colour = palette[rng.integers(len(palette))] * rng.uniform(1 - jitter, 1 + jitter, 3)
    return np.clip(colour, 0, 1).astype(np.float32)


def wall_length(size: tuple[float, float, float], wall: int) -> float:
    """Walls 0, 1 (x = 0, x = sx) run along y; walls 2, 3 (y = 0, y = sy) run along x."""
    return size[1] if wall < 2 else size[0]


def layout(rng: np.random.Generator) -> Room:
    """Draw a random room, its camera, openings, lights and furniture."""
    sx, sy, sz = rng.uniform(3, 10), rng.uniform(3, 10), rng.uniform(2.4, 4.0)
    margin = min(0.8, 0.3 * min(sx, sy))
    camera = (rng.uniform(margin, sx - margin), rng.uniform(margin, sy - margin), rng.uniform(1.0, 1.8))
    room = Room(size=(sx, sy, sz), camera=camera, yaw=rng.uniform(-math.pi, math.pi))
    base = _pick(rng, WALL_COLOURS)
    room.wall_colours = np.stack([base] * 4)
    if rng.random() < 0.3:  # one accent wall
        room.wall_colours[rng.integers(4)] = _pick(rng, WALL_COLOURS, 0.1)
    room.wall_style = rng.choice(["plain", "plain", "plain", "wainscot", "panels", "bricks", "stripes"])
    room.floor_style = rng.choice(["tiles", "planks", "planks", "carpet", "concrete"])
    room.floor_colour = _pick(rng, FLOOR_COLOURS[room.floor_style].astype(np.float32))
    room.floor_period = {"tiles": rng.uniform(0.3, 0.8), "planks": rng.uniform(0.1, 0.25)}.get(room.floor_style, 1.0)
    room.ceiling_tiles = bool(rng.random() < 0.35)
    room.ambient = rng.uniform(0.35, 0.5)
    room.grids = (nz.make_grid(rng), nz.make_grid(rng))
    _place_openings(rng, room)
    _place_lights(rng, room)
    _place_furniture(rng, room)
    return room


def _place_openings(rng: np.random.Generator, room: Room) -> None:
    """1–2 doors and 0–4 windows, non-overlapping, away from the wall ends."""
    wanted = ["door"] * int(rng.integers(1, 3)) + ["window"] * int(rng.integers(0, 5))
    taken: dict[int, list[tuple[float, float]]] = {w: [] for w in range(4)}
    window_sill, window_top = rng.uniform(0.7, 1.0), rng.uniform(1.9, min(2.3, room.size[2] - 0.2))
    for kind in wanted:
        width = rng.uniform(0.8, 1.0) if kind == "door" else rng.uniform(0.6, 2.0)
        for _ in range(8):
            wall = int(rng.integers(4))
            length = wall_length(room.size, wall)
            if length < width + 0.6:
                continue
            u0 = rng.uniform(0.3, length - width - 0.3)
            if all(u0 + width + 0.2 < a or u0 > b + 0.2 for a, b in taken[wall]):
                taken[wall].append((u0, u0 + width))
                break
        else:
            continue
        if kind == "door":
            style = "doorway" if rng.random() < 0.25 else "door"
            colour = _pick(rng, np.array([[0.55, 0.38, 0.24], [0.88, 0.87, 0.84], [0.45, 0.47, 0.50]]))
            room.openings.append(Opening(style, wall, u0, u0 + width, 0.0, rng.uniform(2.0, 2.15), colour))
        else:
            # Windows are the brightest things indoors (over-exposed daylight), slightly blue.
            colour = np.array([1.0, 1.02, 1.08], np.float32) * rng.uniform(1.0, 1.6)
            room.openings.append(Opening("window", wall, u0, u0 + width, window_sill, window_top, colour))
            # Daylight brightens the whole room a little (a point light per window would cost too much).
            room.ambient += 0.03 * width


def _place_lights(rng: np.random.Generator, room: Room) -> None:
    """A regular grid of 1–4 ceiling lights (panels or round spots), each also a point light below."""
    sx, sy, sz = room.size
    # At most 2×2: every light is also a point light, and each costs ~20 full-frame operations.
    nx, ny = min(2, max(1, round(sx / rng.uniform(2.5, 4.5)))), min(2, max(1, round(sy / rng.uniform(2.5, 4.5))))
    round_light = float(rng.random() < 0.4)
    half = rng.uniform(0.08, 0.2) if round_light else rng.uniform(0.2, 0.35)
    power = rng.uniform(0.6, 1.2) / math.sqrt(nx * ny)
    for i in range(nx):
        for j in range(ny):
            x, y = (i + 0.5) * sx / nx, (j + 0.5) * sy / ny
            room.lights.append((x, y, half, round_light))
            room.point_lights.append((x, y, sz - 0.3, power))


def add_clutter(rng: np.random.Generator, room: Room, amount: float) -> None:
    """More of a lived-in room: about 3·amount framed pictures (posters, paintings, screens) hung at eye level
    and 3·amount more pieces of furniture, none over a door or window."""
    for _ in range(int(rng.poisson(3 * amount))):
        width, tall = rng.uniform(0.3, 1.3), rng.uniform(0.3, 0.9)
        bottom = rng.uniform(0.9, 1.6)
        top = min(bottom + tall, room.size[2] - 0.15)
        wall = int(rng.integers(4))
        length = wall_length(room.size, wall)
        if length < width + 0.6 or top - bottom < 0.2:
            continue
        u0 = rng.uniform(0.3, length - width - 0.3)
        if any(op.wall == wall and u0 < op.u1 + 0.15 and u0 + width > op.u0 - 0.15 for op in room.openings):
            continue
        colour = _pick(rng, PICTURE_COLOURS, 0.15)
        room.openings.append(Opening("picture", wall, u0, u0 + width, bottom, top, colour))
    _place_furniture(rng, room, int(rng.poisson(3 * amount)))


def add_lighting(rng: np.random.Generator, room: Room) -> None:
    """Cast shadows of the ceiling lights under and beside the furniture and, in most rooms with a window,
    the sun shining in through one: a bright patch on the floor or a wall, crossed by the mullions' shadows."""
    room.shadows = True
    windows = [op for op in room.openings if op.kind == "window"]
    if not windows or rng.random() < 0.3:
        return
    window = windows[rng.integers(len(windows))]
    # Towards the outside of the window's wall (x = 0, x = sx, y = 0, y = sy), up to ~57° off its normal.
    azimuth = (math.pi, 0.0, -math.pi / 2, math.pi / 2)[window.wall] + rng.uniform(-1.0, 1.0)
    elevation = math.radians(rng.uniform(15, 55))
    room.sun = np.array(
        [math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth), math.sin(elevation)],
        np.float32,
    )
    room.sun_power = rng.uniform(1.5, 3.5)


def _place_furniture(rng: np.random.Generator, room: Room, count: int | None = None) -> None:
    """`count` pieces (default 2–6): cabinets and sofas against walls, free-standing tables on four legs,
    crates."""
    sx, sy, _ = room.size
    cx, cy, _ = room.camera
    for _ in range(int(rng.integers(2, 7)) if count is None else count):
        kind = rng.choice(["cabinet", "low", "table", "crate"])
        for _ in range(10):
            if kind == "table":
                hx, hy = rng.uniform(0.35, 0.9), rng.uniform(0.35, 0.6)
                x, y = rng.uniform(hx + 0.2, sx - hx - 0.2), rng.uniform(hy + 0.2, sy - hy - 0.2)
            else:
                w = rng.uniform(0.4, 1.2) if kind != "crate" else rng.uniform(0.2, 0.4)
                d = rng.uniform(0.2, 0.5) if kind != "low" else rng.uniform(0.35, 0.5)
                wall = int(rng.integers(4))
                along = rng.uniform(w, wall_length(room.size, wall) - w)
                # Against the wall, long side along it.
                if wall < 2:
                    hx, hy, y = d, w, along
                    x = d if wall == 0 else sx - d
                else:
                    hx, hy, x = w, d, along
                    y = d if wall == 2 else sy - d
                if kind == "crate":
                    hx = hy = w
            if hx > x or hy > y or x + hx > sx or y + hy > sy:
                continue
            top = Box(x, y, hx, hy, 0.0, 1.0)
            if top.contains_xy(cx, cy, margin=0.35):
                continue
            break
        else:
            continue
        colour = _pick(rng, FURNITURE_COLOURS, 0.08)
        if kind == "table":
            height, leg = rng.uniform(0.7, 0.78), 0.03
            room.boxes.append(Box(x, y, hx, hy, height - 0.04, height))
            for sx_, sy_ in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
                lx, ly = x + sx_ * (hx - 2 * leg), y + sy_ * (hy - 2 * leg)
                room.boxes.append(Box(lx, ly, leg, leg, 0.0, height - 0.04))
            room.box_colours += [colour] * 5
        else:
            height = {"cabinet": rng.uniform(1.2, 2.2), "low": rng.uniform(0.4, 0.9)}.get(kind, rng.uniform(0.3, 0.8))
            room.boxes.append(Box(x, y, hx, hy, 0.0, height))
            room.box_colours.append(colour)


def render_indoor(
    rng: np.random.Generator,
    height: int,
    textures: dict[str, Texture],
    clutter: float,
    clutter_rng: np.random.Generator,
    lighting_rng: np.random.Generator | None,
) -> np.ndarray:
    """Linear-ish RGB float32 H×W×3 render of a random room; ``textures`` (``"wall"``, ``"ground"``: real
    patches of :mod:`upright.synthetic.textures`) replace the walls' and the floor's colours; ``clutter`` > 0
    adds framed pictures on the walls and more furniture, drawn from ``clutter_rng``; ``lighting_rng`` (None:
    no cast shadows) lights the room with cast shadows and maybe sunlight (:func:`add_lighting`)."""
    room = layout(rng)
    if clutter > 0:
        add_clutter(clutter_rng, room, clutter)
    if lighting_rng is not None:
        add_lighting(lighting_rng, room)
    room.wall_texture, room.floor_texture = textures.get("wall"), textures.get("ground")
    frame = Frame(height, room.yaw)
    gb = GBuffer(frame.h, frame.w)
    trace_room(frame, gb, room.camera, room.size, (WALL, FLOOR, CEILING))
    for k, box in enumerate(room.boxes):
        trace_box(frame, gb, room.camera, box, FURNITURE, k)
    out = np.zeros((frame.h * frame.w, 3), np.float32)
    for mat, shade in ((WALL, _shade_walls), (FLOOR, _shade_floor), (CEILING, _shade_ceiling)):
        s = surface(frame, gb, room.camera, mat)
        if s is not None:
            albedo, emission, ao = shade(s, room)
            out[s.idx] = albedo * (_irradiance(s, room) * ao)[:, None] + emission
    s = surface(frame, gb, room.camera, FURNITURE)
    if s is not None:
        albedo, ao = _shade_furniture(s, room)
        out[s.idx] = albedo * (_irradiance(s, room) * ao)[:, None]
    return out.reshape(frame.h, frame.w, 3)


def _irradiance(s: Surface, room: Room) -> np.ndarray:
    """Ambient light growing towards the ceiling (bounce light) plus Lambert point lights, shadowed by the
    furniture when the room has cast shadows, plus the sun through the windows."""
    e = np.float32(room.ambient) * (0.55 + 0.45 * s.pz / np.float32(room.size[2]))
    occluders = Occluders(boxes=room.boxes) if room.shadows and room.boxes else None
    for (lx, ly, lz, power), (_, _, half, _) in zip(room.point_lights, room.lights, strict=True):
        qx, qy, qz = lx - s.px, ly - s.py, lz - s.pz
        ndq = s.nx * qx
        ndq += s.ny * qy
        ndq += s.nz * qz
        np.maximum(ndq, 0, out=ndq)
        qx *= qx
        qy *= qy
        qz *= qz
        qx += qy
        qx += qz  # squared distance
        # power · cos(angle) / (1 + 0.15 d²): a soft inverse-square falloff.
        falloff = np.sqrt(qx)
        qx *= 0.15
        qx += 1
        falloff *= qx
        ndq /= falloff
        ndq *= np.float32(power)
        if occluders is not None:
            ndq *= point_visibility((s.px, s.py, s.pz), (lx, ly, lz), occluders, 0.5 * s.footprint, half)
        e += ndq
    if room.sun is not None:
        e += np.float32(room.sun_power) * _sunlight(s, room, occluders)
    return e


def _sunlight(s: Surface, room: Room, occluders: Occluders | None) -> np.ndarray:
    """Lambert sun through the windows: soft-edged patches with the mullions' shadows, past `occluders`."""
    sun = room.sun
    sx, sy, sz = room.size
    lit = np.zeros_like(s.px)
    ndl = s.nx * sun[0] + s.ny * sun[1] + s.nz * sun[2]
    idx = np.flatnonzero(ndl > 0)
    if idx.size == 0:
        return lit
    px, py, pz = s.px[idx], s.py[idx], s.pz[idx]
    # Where the ray towards the sun leaves the room: through the wall it meets first, or the ceiling.
    wall_x, plane_x = (1, sx) if sun[0] > 0 else (0, 0.0)
    wall_y, plane_y = (3, sy) if sun[1] > 0 else (2, 0.0)
    dx, dy = (float(c) if c != 0 else 1e-9 for c in sun[:2])
    tx, ty = (np.float32(plane_x) - px) / dx, (np.float32(plane_y) - py) / dy
    t = np.minimum(tx, ty)
    wall = np.where(tx <= ty, wall_x, wall_y)
    wall[(sz - pz) / sun[2] < t] = -1
    u = np.where(wall < 2, py + t * sun[1], px + t * sun[0])
    v = pz + t * sun[2]
    width = 0.5 * s.footprint[idx] + 0.01 * t  # the sun's half a degree, and the pixel
    through = np.zeros_like(px)
    for op in (op for op in room.openings if op.kind == "window"):
        on = np.flatnonzero(wall == op.wall)
        w, uo, vo = width[on], u[on], v[on]
        aperture = nz.box(uo, op.u0, op.u1, w) * nz.box(vo, op.v0, op.v1, w)
        # The same mullions as _paint_opening draws.
        mullion = np.maximum(
            nz.lines(uo - (op.u0 + op.u1) / 2, 1000.0, 0.05, w),
            nz.lines(vo - (op.v0 + 0.62 * (op.v1 - op.v0)), 1000.0, 0.05, w),
        )
        through[on] += aperture * (1 - mullion)
    sunny = np.flatnonzero(through > 0)
    if sunny.size == 0:
        return lit
    idx, through = idx[sunny], through[sunny]
    lit[idx] = ndl[idx] * through
    if occluders is not None:
        points = (s.px[idx], s.py[idx], s.pz[idx])
        lit[idx] *= sun_visibility(points, sun, occluders, 0.5 * s.footprint[idx])
    return lit


def _corner_ao(dist: np.ndarray, strength: float = 0.35, scale: float = 0.25) -> np.ndarray:
    """Darkening towards a concave edge (cheap ambient occlusion, makes corners read as lines)."""
    return 1 - strength * np.exp(-dist / scale)


def _shade_walls(s: Surface, room: Room) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sx, sy, sz = room.size
    g0, g1 = room.grids
    fp, u, v, wall = s.footprint, s.u, s.v, s.obj
    shade = 1 + 0.05 * nz.fbm(u * 3, v * 3, g0, fp * 3, octaves=2)
    if room.wall_style == "wainscot":
        shade *= 1 - 0.2 * nz.box(v, -1.0, 1.0, fp) - 0.3 * nz.lines(v - 1.0, 100.0, 0.04, fp)
    elif room.wall_style == "panels":
        shade *= 1 - 0.35 * nz.lines(u, 0.6, 0.02, fp)
    elif room.wall_style == "stripes":
        shade *= 1 - 0.12 * nz.lines(u, 0.3, 0.15, fp)
    elif room.wall_style == "bricks":
        row = np.floor(v / 0.075)
        uu = u + 0.11 * np.mod(row, 2)
        shade *= 1 + 0.12 * nz.cell_value(uu / 0.22, row, g1) * nz.fade(fp / 0.15)
        mortar = np.maximum(nz.lines(v, 0.075, 0.012, fp), nz.lines(uu, 0.22, 0.012, fp))
        shade += (1.2 - shade) * mortar
    # Skirting board: a darker strip along the floor junction (a horizontal line).
    shade *= 1 - 0.3 * nz.box(v, -1.0, 0.09, fp)
    colours = room.wall_colours
    if room.wall_style == "bricks":
        colours = np.broadcast_to(np.array([0.62, 0.36, 0.28], np.float32), colours.shape)
    if room.wall_texture is not None and room.wall_style != "bricks":
        albedo = textured_colour(room.wall_texture, colours[0], u, v, fp, room.camera[2]) * shade[:, None]
    else:
        albedo = colours[wall] * shade[:, None]
    emission = np.zeros_like(albedo)
    walls = {op.wall for op in room.openings}
    on_wall = {k: np.flatnonzero(wall == k) for k in walls}
    for op in room.openings:
        on = on_wall[op.wall]
        on = on[(u[on] > op.u0 - 0.1) & (u[on] < op.u1 + 0.1) & (v[on] < op.v1 + 0.1)]
        if on.size:
            albedo[on], emission[on] = _paint_opening(op, u[on], v[on], fp[on], albedo[on], s.pz[on], room)
    length = np.where(wall < 2, np.float32(sy), np.float32(sx))
    ao = _corner_ao(np.minimum(u, length - u)) * _corner_ao(np.minimum(v, sz - v), 0.3)
    return albedo, emission, ao


def _paint_opening(
    op: Opening, u: np.ndarray, v: np.ndarray, fp: np.ndarray, albedo: np.ndarray, z: np.ndarray, room: Room
) -> tuple[np.ndarray, np.ndarray]:
    """Albedo and emission of a door, doorway or window (with its frame) over the wall pixels (u, v)."""
    g1 = room.grids[1]
    frame_cov = nz.box(u, op.u0 - 0.06, op.u1 + 0.06, fp) * nz.box(v, op.v0 - 0.06, op.v1 + 0.06, fp)
    inner = nz.box(u, op.u0, op.u1, fp) * nz.box(v, op.v0, op.v1, fp)
    frame_colour = np.float32(0.92) if op.kind == "window" else op.colour * 0.8
    if op.kind == "picture":
        frame_colour = np.float32(0.12 + 0.7 * g1[int(op.u0 * 97) % g1.size] ** 2)  # black, wood or white
    a = albedo + (frame_colour - albedo) * frame_cov[:, None]
    e = np.zeros_like(a)
    if op.kind == "window":
        mullion = np.maximum(
            nz.lines(u - (op.u0 + op.u1) / 2, 1000.0, 0.05, fp),
            nz.lines(v - (op.v0 + 0.62 * (op.v1 - op.v0)), 1000.0, 0.05, fp),
        )
        glass = inner * (1 - mullion)
        # The view outside: bright sky above the eye-level horizon, darker ground below it.
        outside = 0.55 + 0.45 * np.clip((z - room.camera[2]) / 0.05 + 0.5, 0, 1)
        e = (glass * outside)[:, None] * op.colour
        a = a * (1 - glass)[:, None]
    elif op.kind == "picture":
        # A painting or poster: blotches of its colour, lighter towards its top (a landscape, a window view).
        paint = 1 + 0.35 * nz.fbm(u * 5, v * 5, g1, fp * 5, octaves=3) + 0.25 * (v - op.v0) / (op.v1 - op.v0)
        picture = op.colour * paint[:, None]
        a = a + (picture - a) * inner[:, None]
    elif op.kind == "doorway":
        a = a + (np.float32(0.08) - a) * inner[:, None]
    else:
        panel = 1 + 0.08 * nz.fbm(u * 8, v * 0.8, g1, fp * 8, octaves=2)
        handle = nz.box(u, op.u1 - 0.14, op.u1 - 0.07, fp) * nz.box(v, 0.98, 1.04, fp)
        door = op.colour * (panel * (1 - 0.8 * handle))[:, None]
        a = a + (door - a) * inner[:, None]
    return a, e


def _shade_floor(s: Surface, room: Room) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sx, sy, _ = room.size
    g0, g1 = room.grids
    fp, u, v, p = s.footprint, s.u, s.v, room.floor_period
    shade = 1 + 0.06 * nz.fbm(u * 2, v * 2, g0, fp * 2)
    if room.floor_style == "tiles":
        shade += 0.1 * nz.cell_value(u / p, v / p, g1) * nz.fade(fp / p)
        grout = np.maximum(nz.lines(u, p, 0.008, fp), nz.lines(v, p, 0.008, fp))
        shade = shade * (1 - 0.45 * grout)
    elif room.floor_style == "planks":
        row = np.floor(v / p)
        plank_len = 1.2
        uu = u + plank_len * 0.37 * np.mod(row * 7, 5)
        shade += 0.15 * nz.cell_value(uu / plank_len, row, g1) * nz.fade(fp / p)
        shade += 0.08 * nz.fbm(uu * 1.5, v * 40, g0, np.maximum(fp * 1.5, fp * 40)) * nz.fade(fp / p)
        joint = np.maximum(nz.lines(v, p, 0.004, fp), nz.lines(uu, plank_len, 0.004, fp))
        shade = shade * (1 - 0.5 * joint)
    elif room.floor_style == "carpet":
        shade += 0.08 * nz.fbm(u * 30, v * 30, g1, fp * 30, octaves=2)
    else:
        shade += 0.1 * nz.fbm(u * 0.7, v * 0.7, g1, fp * 0.7)
    if room.floor_texture is not None:
        albedo = textured_colour(room.floor_texture, room.floor_colour, u, v, fp) * shade[:, None]
    else:
        albedo = room.floor_colour * shade[:, None]
    ao = _corner_ao(np.minimum(np.minimum(u, sx - u), np.minimum(v, sy - v)), 0.4)
    # Contact shadows under furniture, wider under raised boxes (table tops).
    for box in room.boxes:
        if min(box.hx, box.hy) < 0.1:  # table legs: too thin to matter
            continue
        d = np.hypot(np.maximum(np.abs(u - box.cx) - box.hx, 0), np.maximum(np.abs(v - box.cy) - box.hy, 0))
        ao *= 1 - (0.55 / (1 + 2 * box.z0)) * np.exp(-d / (0.08 + 0.25 * box.z0))
    return albedo, np.zeros_like(albedo), ao


def _shade_ceiling(s: Surface, room: Room) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sx, sy, _ = room.size
    g0, _ = room.grids
    fp, u, v = s.footprint, s.u, s.v
    shade = 0.92 + 0.03 * nz.fbm(u * 2, v * 2, g0, fp * 2)
    if room.ceiling_tiles:
        shade = shade * (1 - 0.25 * np.maximum(nz.lines(u, 0.6, 0.02, fp), nz.lines(v, 0.6, 0.02, fp)))
    albedo = np.repeat(shade[:, None], 3, 1).astype(np.float32)
    lit = np.zeros_like(shade)
    for x, y, half, is_round in room.lights:
        near = np.flatnonzero((np.abs(u - x) < half + 0.2) & (np.abs(v - y) < half + 0.2))
        un, vn, fn = u[near], v[near], fp[near]
        if is_round:
            cover = nz.box(np.hypot(un - x, vn - y), -1.0, half, fn)
        else:
            cover = nz.box(un, x - half, x + half, fn) * nz.box(vn, y - half, y + half, fn)
        lit[near] = np.maximum(lit[near], cover)
    emission = lit[:, None] * np.array([1.6, 1.55, 1.45], np.float32)
    albedo *= (1 - lit)[:, None]
    ao = _corner_ao(np.minimum(np.minimum(u, sx - u), np.minimum(v, sy - v)), 0.3)
    return albedo, emission, ao


def _shade_furniture(s: Surface, room: Room) -> tuple[np.ndarray, np.ndarray]:
    g0, _ = room.grids
    colours = np.stack(room.box_colours)
    albedo = colours[s.obj] * (1 + 0.07 * nz.fbm(s.u * 4, s.v * 4, g0, s.footprint * 4))[:, None]
    # Faces close to the floor are darker (occlusion by the floor).
    ao = _corner_ao(np.maximum(s.pz, 0), 0.3, 0.15)
    return albedo, ao
