"""A photo's metadata through ``upright predict``: EXIF, ICC profile, XMP and the GPano pose of 360° viewers.

:func:`read_metadata` takes what a file carries (with Pillow, no pixel decode); :func:`for_corrected` adapts it
to the upright image (EXIF orientation 1 and the new pixel size, GPano ``PosePitchDegrees`` /
``PoseRollDegrees`` 0, GPano pixel sizes scaled when the size changed); :func:`save_image` writes the pixels with
it (Pillow). :func:`write_pose` is the lossless alternative: the original file byte for byte, only its XMP
replaced by one that carries the estimated pose, so a viewer that honours GPano shows the photo level without
resampling it. What each format keeps: docs/predict.md.

**The GPano pose and ours.** GPano (Google's Photo Sphere XMP, namespace ``http://ns.google.com/photos/1.0/panorama/``)
gives the pose of the camera as heading, then pitch, then roll (yaw–pitch–roll, each about the axes the
previous ones left): ``PosePitchDegrees`` θ is the elevation of the image centre above the horizon,
``PoseRollDegrees`` φ turns the horizon counter-clockwise in the image as it increases; a viewer applies the
inverse to show the scene level. In the axes of docs/conventions.md §1 (x: the image centre, y: longitude +90°,
z: up) that camera-to-world rotation is Ry(−θ)·Rx(−φ) = ``rotation_matrix(−θ, −φ)``, while ours maps the world
to the camera: x′ = R(p, r)·x. Both leave the heading free, so a GPano pose and our (p, r) describe the same
tilt when the camera sees the world's up at the same direction::

    up_vector(p, r) = R(p, r)·ẑ = rotation_matrix(−θ, −φ)ᵀ·ẑ

:func:`gpano_pose` and :func:`angles_from_gpano` convert with :mod:`upright.geometry` (no maths of their own). For
small tilts θ ≈ p and φ ≈ r; in general θ = asin(sin p·cos r) (the centre's elevation), and they differ.
"""

from __future__ import annotations

import io
import math
import re
import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import torch

from upright.geometry import rotation_matrix, up_vector, up_vector_to_angles

__all__ = [
    "GPANO",
    "UPRIGHT_NS",
    "Metadata",
    "angles_from_gpano",
    "for_corrected",
    "gpano_pose",
    "read_metadata",
    "read_pose",
    "save_image",
    "set_xmp_properties",
    "write_pose",
    "xmp_properties",
]

GPANO = "http://ns.google.com/photos/1.0/panorama/"
UPRIGHT_NS = "https://github.com/upright-panorama/upright/ns/1.0/"
RDF = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
XMPMETA = "adobe:ns:meta/"
PREFIXES = {"GPano": GPANO, "upright": UPRIGHT_NS, "rdf": RDF, "x": XMPMETA}
XMP_JPEG_HEADER = b"http://ns.adobe.com/xap/1.0/\x00"
XMP_PNG_KEY = b"XML:com.adobe.xmp"
#: the largest standard XMP packet of one JPEG APP1 segment (bytes)
XMP_JPEG_LIMIT = 65502
ORIENTATION, EXIF_IFD, PIXEL_X, PIXEL_Y = 0x0112, 0x8769, 0xA002, 0xA003
JPEG_QUALITY = 95


def _f64(value: float) -> torch.Tensor:
    return torch.tensor(float(value), dtype=torch.float64)


# -- the pose ------------------------------------------------------------------------------------------------------
def gpano_pose(pitch: float, roll: float) -> tuple[float, float]:
    """GPano (``PosePitchDegrees``, ``PoseRollDegrees``) of a camera tilted by our (pitch, roll), degrees."""
    # rotation_matrix(−θ, −φ)ᵀ·ẑ = (sin θ, −cos θ·sin φ, cos θ·cos φ) must be the up vector the camera sees
    ux, uy, uz = up_vector(_f64(pitch), _f64(roll)).tolist()
    return math.degrees(math.asin(max(-1.0, min(1.0, ux)))), math.degrees(math.atan2(-uy, uz))


def angles_from_gpano(pose_pitch: float, pose_roll: float) -> tuple[float, float]:
    """Our (pitch, roll) of a GPano pose (degrees): ``upright.geometry.correct(tilted, pitch, roll)`` levels it."""
    up = rotation_matrix(-_f64(pose_pitch), -_f64(pose_roll))[2]  # rotation_matrix(−θ, −φ)ᵀ·ẑ
    pitch, roll = up_vector_to_angles(up).tolist()
    return float(pitch), float(roll)


# -- XMP -----------------------------------------------------------------------------------------------------------
def _text(xmp: bytes | str | None) -> str | None:
    if xmp is None:
        return None
    return xmp.decode("utf-8", "replace") if isinstance(xmp, bytes) else xmp


def _namespaces(text: str) -> dict[str, str]:
    found: dict[str, str] = {}
    for _, (prefix, uri) in ET.iterparse(io.StringIO(text), events=("start-ns",)):
        found.setdefault(prefix, uri)
    return found


def _parse(text: str) -> ET.Element:
    start = text.find("<x:xmpmeta")
    start = start if start >= 0 else text.find("<rdf:RDF")
    body = text[start:] if start >= 0 else text
    body = re.sub(r"<\?xpacket[^>]*\?>", "", body).strip().rstrip("\x00")
    for prefix, uri in _namespaces(body).items():
        if prefix and not re.fullmatch(r"ns\d+", prefix):
            ET.register_namespace(prefix, uri)
    return ET.fromstring(body)


def _descriptions(root: ET.Element) -> list[ET.Element]:
    return list(root.iter(f"{{{RDF}}}Description"))


def xmp_properties(xmp: bytes | str | None, namespace: str = GPANO) -> dict[str, str]:
    """The simple properties of one namespace in an XMP packet (attributes or elements of rdf:Description)."""
    text = _text(xmp)
    if not text or not text.strip():
        return {}
    try:
        root = _parse(text)
    except ET.ParseError:
        return {}
    out: dict[str, str] = {}
    prefix = f"{{{namespace}}}"
    for description in _descriptions(root):
        for key, value in description.attrib.items():
            if key.startswith(prefix):
                out[key[len(prefix) :]] = value
        for child in description:
            if child.tag.startswith(prefix) and len(child) == 0:
                out[child.tag[len(prefix) :]] = (child.text or "").strip()
    return out


def set_xmp_properties(xmp: bytes | str | None, properties: Mapping[tuple[str, str], str]) -> bytes:
    """An XMP packet with ``{(namespace, name): value}`` set (added where absent), everything else kept.

    A property already present (as an attribute or a simple element of an ``rdf:Description``) is changed where
    it is; a new one becomes an attribute of the description that already uses its namespace, else of the first.
    """
    for prefix, uri in PREFIXES.items():
        ET.register_namespace(prefix, uri)
    text = _text(xmp)
    if text and text.strip():
        try:
            root = _parse(text)
        except ET.ParseError as error:
            raise ValueError(f"the file's XMP is not well-formed XML ({error})") from error
    else:
        root = ET.Element(f"{{{XMPMETA}}}xmpmeta")
    rdf = root if root.tag == f"{{{RDF}}}RDF" else root.find(f"{{{RDF}}}RDF")
    if rdf is None:
        rdf = ET.SubElement(root, f"{{{RDF}}}RDF")
    descriptions = _descriptions(root) or [ET.SubElement(rdf, f"{{{RDF}}}Description", {f"{{{RDF}}}about": ""})]
    for (namespace, name), value in properties.items():
        key = f"{{{namespace}}}{name}"
        done = False
        for description in descriptions:
            if key in description.attrib:
                description.set(key, value)
                done = True
            for child in description.findall(key):
                child.text = value
                done = True
        if not done:
            uses = [d for d in descriptions if any(k.startswith(f"{{{namespace}}}") for k in d.attrib)]
            (uses or descriptions)[0].set(key, value)
    body = ET.tostring(root, encoding="unicode")
    packet = f'<?xpacket begin="\ufeff" id="W5M0MpCehiHzreSzNTczkc9d"?>\n{body}\n<?xpacket end="w"?>'
    return packet.encode("utf-8")


def _pose_xmp(xmp: bytes | str | None, pose_pitch: float, pose_roll: float, extra: Mapping | None = None) -> bytes:
    props = {(GPANO, "PosePitchDegrees"): f"{pose_pitch:.4f}", (GPANO, "PoseRollDegrees"): f"{pose_roll:.4f}"}
    for name, value in (extra or {}).items():
        props[(UPRIGHT_NS, name)] = str(value)
    return set_xmp_properties(xmp, props)


# -- reading and writing pixels with their metadata ----------------------------------------------------------------
@dataclass(frozen=True)
class Metadata:
    """What a file carries beside its pixels: raw EXIF (``Exif\\0\\0`` + TIFF), ICC profile, XMP packet."""

    exif: bytes | None = None
    icc_profile: bytes | None = None
    xmp: bytes | None = None

    @property
    def gpano(self) -> dict[str, str]:
        return xmp_properties(self.xmp)


def read_metadata(path: str | Path) -> Metadata:
    """The EXIF, ICC profile and XMP of an image file (empty :class:`Metadata` where Pillow cannot open it)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            info = image.info
            exif = info.get("exif")
            if exif is None and len(image.getexif()):  # TIFF: EXIF is the file's own IFD
                exif = image.getexif().tobytes()
            xmp = info.get("xmp")
            icc = info.get("icc_profile")
    except (OSError, UnidentifiedImageError, ValueError, SyntaxError):
        return Metadata()
    if isinstance(exif, bytes) and exif and not exif.startswith(b"Exif\x00\x00"):
        exif = b"Exif\x00\x00" + exif
    if isinstance(xmp, str):
        xmp = xmp.encode("utf-8")
    return Metadata(exif or None, icc or None, xmp or None)


def _profile_for(icc: bytes | None, channels: int) -> bytes | None:
    """The ICC profile when its colour space fits pixels of ``channels`` (RGB for 3 or 4, GRAY for 1): a CMYK
    JPEG is decoded to RGB, so its profile no longer describes the pixels."""
    if icc is None or len(icc) < 20:
        return None
    return icc if icc[16:20] == (b"GRAY" if channels == 1 else b"RGB ") else None


def for_corrected(meta: Metadata, width: int, height: int, source_width: int | None = None) -> Metadata:
    """The metadata of the upright image (``width × height``) of a photo that carried ``meta``.

    EXIF: orientation 1 (the pixels are written as they were stored: ``upright predict`` ignores the EXIF
    orientation of a panorama) and the new pixel size; the raw bytes are kept untouched when nothing changes.
    XMP: GPano ``PosePitchDegrees`` / ``PoseRollDegrees`` 0 where the photo has GPano fields, and its
    ``…Pixels`` fields scaled by ``width / source_width`` when the size changed (``--mode lut``).
    ICC: kept (:func:`save_image` drops it where its colour space does not fit the pixels written).
    """
    exif = meta.exif
    if exif:
        from PIL import Image

        parsed = Image.Exif()
        parsed.load(exif)
        ifd = parsed.get_ifd(EXIF_IFD)
        changed = parsed.get(ORIENTATION, 1) != 1 or any(
            k in ifd and ifd[k] != v for k, v in ((PIXEL_X, width), (PIXEL_Y, height))
        )
        if changed:
            if ORIENTATION in parsed:
                parsed[ORIENTATION] = 1
            for key, value in ((PIXEL_X, width), (PIXEL_Y, height)):
                if key in ifd:
                    ifd[key] = value
            exif = parsed.tobytes()
    xmp = meta.xmp
    gpano = meta.gpano
    if gpano:
        props: dict[tuple[str, str], str] = {(GPANO, "PosePitchDegrees"): "0", (GPANO, "PoseRollDegrees"): "0"}
        if source_width and source_width != width:
            scale = width / source_width
            for name, value in gpano.items():
                if name.endswith("Pixels"):
                    try:
                        props[(GPANO, name)] = str(int(round(float(value) * scale)))
                    except ValueError:
                        continue
        xmp = set_xmp_properties(xmp, props)
    return replace(meta, exif=exif, xmp=xmp)


#: what Pillow writes here; 16-bit and float pixels (and other suffixes) go through OpenCV
PILLOW_SUFFIXES = (".jpg", ".jpeg", ".png", ".webp", ".tif", ".tiff", ".bmp")
_CHANNELS = (1, 3, 4)  # gray, RGB, RGBA


def save_image(path: str | Path, pixels: np.ndarray, meta: Metadata | None = None, quality: int = JPEG_QUALITY) -> Path:
    """Write H×W (gray), H×W×3 (RGB) or H×W×4 (RGBA) pixels in their own format, carrying ``meta`` as far as the
    format can (docs/predict.md).

    uint8 goes through Pillow: JPEG, WebP and TIFF keep EXIF, ICC and XMP; PNG keeps EXIF (eXIf), ICC (iCCP)
    and XMP (iTXt); BMP none. 16-bit and float pixels (which Pillow cannot write in colour) and OpenCV's other
    formats (EXR, HDR, PFM) go through OpenCV: a PNG then gets the metadata chunks Pillow writes for the same
    metadata; the other formats keep the pixels only.
    """
    path = Path(path)
    meta = meta or Metadata()
    suffix = path.suffix.lower()
    channels = 1 if pixels.ndim == 2 else pixels.shape[2]
    if channels not in _CHANNELS:
        raise ValueError(f"{path}: cannot write {channels}-channel images (gray, RGB or RGBA)")
    meta = replace(meta, icc_profile=None if suffix == ".bmp" else _profile_for(meta.icc_profile, channels))
    if pixels.dtype != np.uint8 or suffix not in PILLOW_SUFFIXES:
        data = _opencv_encoded(path, pixels)
        if suffix == ".png" and (meta.exif or meta.icc_profile or meta.xmp):
            data = _png_with_metadata_of(data, _pillow_png(meta, channels))
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        return path
    from PIL import Image

    # Pillow reads the mode off the array: L (H×W), RGB (H×W×3), RGBA (H×W×4)
    image = Image.fromarray(np.ascontiguousarray(pixels if channels > 1 else pixels.reshape(pixels.shape[:2])))
    path.parent.mkdir(parents=True, exist_ok=True)
    image.save(path, **_pillow_options(path, meta, quality))
    return path


def _pillow_options(path: Path, meta: Metadata, quality: int) -> dict:
    """Pillow's ``save`` options that carry ``meta`` into the format of ``path``."""
    from PIL import PngImagePlugin

    suffix = path.suffix.lower()
    options: dict = {}
    if meta.icc_profile and suffix != ".bmp":
        options["icc_profile"] = meta.icc_profile
    if meta.exif and suffix != ".bmp":
        options["exif"] = meta.exif
    if suffix in (".jpg", ".jpeg"):
        options.update(format="JPEG", quality=quality)
        if meta.xmp:
            if len(meta.xmp) > XMP_JPEG_LIMIT:
                raise ValueError(f"{path}: its XMP ({len(meta.xmp)} bytes) exceeds one JPEG segment")
            options["xmp"] = meta.xmp
    elif suffix == ".png":
        options["format"] = "PNG"
        if meta.xmp:
            info = PngImagePlugin.PngInfo()
            info.add_itxt(XMP_PNG_KEY.decode(), meta.xmp.decode("utf-8", "replace"))
            options["pnginfo"] = info
    elif suffix == ".webp":
        options.update(format="WEBP", quality=quality)
        if meta.xmp:
            options["xmp"] = meta.xmp
    elif suffix in (".tif", ".tiff"):
        options["format"] = "TIFF"
        if meta.xmp:
            options["tiffinfo"] = {700: meta.xmp}
    elif suffix == ".bmp":
        options["format"] = "BMP"
    else:
        raise ValueError(f"{path}: cannot write {suffix} images (JPEG, PNG, WebP, TIFF, BMP)")
    return options


def _opencv_encoded(path: Path, pixels: np.ndarray) -> bytes:
    """OpenCV's encoding of RGB(A) or gray ``pixels`` in the format of ``path``'s suffix."""
    import cv2

    if pixels.ndim == 3:
        pixels = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR if pixels.shape[2] == 3 else cv2.COLOR_RGBA2BGRA)
    try:
        ok, data = cv2.imencode(path.suffix, pixels)
    except cv2.error as error:
        raise ValueError(f"{path}: OpenCV cannot write {pixels.dtype} {path.suffix} images ({error.err})") from None
    if not ok:
        raise ValueError(f"{path}: OpenCV cannot write {pixels.dtype} {path.suffix} images")
    return data.tobytes()


def _pillow_png(meta: Metadata, channels: int) -> bytes:
    """A 1×1 PNG that Pillow writes with ``meta`` for pixels of ``channels`` (its ICC profile already fits them:
    :func:`_profile_for`): the source of the metadata chunks of a 16-bit PNG."""
    from PIL import Image

    buffer = io.BytesIO()
    options = _pillow_options(Path("meta.png"), meta, JPEG_QUALITY)
    Image.new("L" if channels == 1 else "RGB", (1, 1)).save(buffer, **options)
    return buffer.getvalue()


_PNG_METADATA_CHUNKS = (b"iCCP", b"eXIf", b"iTXt", b"tEXt", b"zTXt")


def _png_with_metadata_of(data: bytes, donor: bytes) -> bytes:
    """PNG ``data`` with the metadata chunks (ICC, EXIF, text/XMP) of the PNG ``donor`` put before its first IDAT
    (where iCCP must be), replacing any of the same kinds it had."""
    moved = b"".join(donor[start:end] for kind, start, end in _png_chunks(donor) if kind in _PNG_METADATA_CHUNKS)
    kept = [(kind, start, end) for kind, start, end in _png_chunks(data) if kind not in _PNG_METADATA_CHUNKS]
    out = bytearray(data[:8])
    for kind, start, end in kept:
        if kind == b"IDAT" and moved:
            out += moved
            moved = b""
        out += data[start:end]
    return bytes(out)


# -- the lossless pose: the original bytes, a new XMP --------------------------------------------------------------
def _jpeg_segments(data: bytes) -> tuple[list[tuple[int, int, int]], int]:
    """(marker, start, end) of the header segments before the scan, and where the scan starts."""
    if data[:2] != b"\xff\xd8":
        raise ValueError("not a JPEG file (no SOI marker)")
    segments, pos = [], 2
    while pos + 4 <= len(data):
        if data[pos] != 0xFF:
            raise ValueError(f"broken JPEG header at byte {pos}")
        marker = data[pos + 1]
        if marker == 0xFF:  # fill byte
            pos += 1
            continue
        if marker == 0xDA or 0xD0 <= marker <= 0xD9:  # start of scan (or a stand-alone marker): header ends
            return segments, pos
        (length,) = struct.unpack(">H", data[pos + 2 : pos + 4])
        segments.append((marker, pos, pos + 2 + length))
        pos += 2 + length
    raise ValueError("truncated JPEG header (no start of scan)")


def _jpeg_with_xmp(data: bytes, xmp: bytes) -> bytes:
    if len(xmp) > XMP_JPEG_LIMIT:
        raise ValueError(f"the new XMP ({len(xmp)} bytes) exceeds one JPEG segment")
    segments, _ = _jpeg_segments(data)
    new = b"\xff\xe1" + struct.pack(">H", 2 + len(XMP_JPEG_HEADER) + len(xmp)) + XMP_JPEG_HEADER + xmp
    for marker, start, end in segments:
        if marker == 0xE1 and data[start + 4 : start + 4 + len(XMP_JPEG_HEADER)] == XMP_JPEG_HEADER:
            return data[:start] + new + data[end:]
    # no XMP yet: after the leading JFIF (APP0) and EXIF (APP1) segments
    at = 2
    for marker, _, end in segments:
        if marker not in (0xE0, 0xE1):
            break
        at = end
    return data[:at] + new + data[at:]


def _jpeg_xmp(data: bytes) -> bytes | None:
    segments, _ = _jpeg_segments(data)
    for marker, start, end in segments:
        body = data[start + 4 : end]
        if marker == 0xE1 and body.startswith(XMP_JPEG_HEADER):
            return body[len(XMP_JPEG_HEADER) :]
    return None


def _png_chunks(data: bytes) -> list[tuple[bytes, int, int]]:
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG file")
    chunks, pos = [], 8
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        chunks.append((kind, pos, pos + 12 + length))
        pos += 12 + length
        if kind == b"IEND":
            break
    return chunks


def _png_is_xmp(data: bytes, start: int) -> bool:
    return data[start + 4 : start + 8] == b"iTXt" and data[start + 8 :].startswith(XMP_PNG_KEY + b"\x00")


def _png_xmp(data: bytes) -> bytes | None:
    for _, start, end in _png_chunks(data):
        if _png_is_xmp(data, start):
            body = data[start + 8 : end - 4][len(XMP_PNG_KEY) + 1 :]
            compressed, _method = body[0], body[1]
            rest = body[2:]
            rest = rest[rest.index(b"\x00") + 1 :]  # language tag
            rest = rest[rest.index(b"\x00") + 1 :]  # translated keyword
            return zlib.decompress(rest) if compressed else rest
    return None


def _png_with_xmp(data: bytes, xmp: bytes) -> bytes:
    body = b"iTXt" + XMP_PNG_KEY + b"\x00\x00\x00\x00\x00" + xmp
    chunk = struct.pack(">I", len(body) - 4) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)
    chunks = _png_chunks(data)
    for _, start, end in chunks:
        if _png_is_xmp(data, start):
            return data[:start] + chunk + data[end:]
    at = next(start for kind, start, _ in chunks if kind == b"IDAT")
    return data[:at] + chunk + data[at:]


def _file_xmp(data: bytes, name: str) -> bytes | None:
    if data[:2] == b"\xff\xd8":
        return _jpeg_xmp(data)
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return _png_xmp(data)
    raise ValueError(f"{name}: --write-pose writes XMP into JPEG and PNG files only")


def write_pose(
    source: str | Path, target: str | Path, pitch: float, roll: float, extra: Mapping[str, object] | None = None
) -> Path:
    """Copy ``source`` to ``target`` unchanged except for its XMP, which gets the GPano pose of our
    (pitch, roll) (:func:`gpano_pose`) and ``extra`` (e.g. ``confidence``) in the ``upright:`` namespace.

    JPEG and PNG; every other byte (pixels, EXIF, ICC, other segments or chunks) is the source's. Raises
    ``ValueError`` naming the file for other formats or a broken header.
    """
    source, target = Path(source), Path(target)
    data = source.read_bytes()
    try:
        old = _file_xmp(data, str(source))
        pose_pitch, pose_roll = gpano_pose(pitch, roll)
        xmp = _pose_xmp(old, pose_pitch, pose_roll, extra)
        out = _jpeg_with_xmp(data, xmp) if data[:2] == b"\xff\xd8" else _png_with_xmp(data, xmp)
    except (ValueError, IndexError, struct.error, zlib.error) as error:
        raise ValueError(f"{source}: {error}") from error
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(out)
    return target


def read_pose(path: str | Path) -> tuple[float, float] | None:
    """The GPano (``PosePitchDegrees``, ``PoseRollDegrees``) of a file, or None where it has none (0 if one is
    missing)."""
    gpano = xmp_properties(_file_xmp(Path(path).read_bytes(), str(path)))
    if "PosePitchDegrees" not in gpano and "PoseRollDegrees" not in gpano:
        return None
    return float(gpano.get("PosePitchDegrees", 0)), float(gpano.get("PoseRollDegrees", 0))
