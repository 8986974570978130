"""``upright predict`` keeps the photo's metadata, writes the pose losslessly (GPano) and never loses a run."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from PIL import Image, ImageCms

from upright.cli.main import main
from upright.geometry import correct, tilt
from upright.metadata import (
    GPANO,
    UPRIGHT_NS,
    angles_from_gpano,
    gpano_pose,
    read_metadata,
    read_pose,
    write_pose,
    xmp_properties,
)
from upright.synthetic import render

PITCH, ROLL = 12.0, -7.0
XMP = (
    '<?xpacket begin="\ufeff" id="W5M0MpCehiHzreSzNTczkc9d"?>'
    '<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">'
    '<rdf:Description rdf:about="" xmlns:GPano="http://ns.google.com/photos/1.0/panorama/" '
    'xmlns:dc="http://purl.org/dc/elements/1.1/" GPano:ProjectionType="equirectangular" '
    'GPano:UsePanoramaViewer="True" GPano:FullPanoWidthPixels="512" GPano:PosePitchDegrees="3.5" '
    'GPano:PoseRollDegrees="-2"><dc:creator><rdf:Seq><rdf:li>someone</rdf:li></rdf:Seq></dc:creator>'
    '</rdf:Description></rdf:RDF></x:xmpmeta><?xpacket end="w"?>'
)


def _upright(height: int = 256) -> torch.Tensor:
    return torch.from_numpy(render(4, height=height, kind="indoor")).permute(2, 0, 1)[None].float() / 255.0


def _uint8(image: torch.Tensor) -> np.ndarray:
    return (image[0].clamp(0, 1).permute(1, 2, 0).numpy() * 255 + 0.5).astype(np.uint8)


def _photo(path: Path, rgb: np.ndarray, fmt: str = "JPEG") -> Path:
    """A 360° camera's file: EXIF (make, orientation 6, pixel size), an sRGB ICC profile and GPano XMP."""
    exif = Image.Exif()
    exif[0x010F], exif[0x0112] = "Ricoh", 6
    exif.get_ifd(0x8769)[0xA002], exif.get_ifd(0x8769)[0xA003] = rgb.shape[1], rgb.shape[0]
    icc = ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes()
    options = {"exif": exif, "icc_profile": icc}
    if fmt == "JPEG":
        options.update(quality=95, xmp=XMP.encode())
    else:
        from PIL import PngImagePlugin

        info = PngImagePlugin.PngInfo()
        info.add_itxt("XML:com.adobe.xmp", XMP)
        options["pnginfo"] = info
    Image.fromarray(rgb).save(path, fmt, **options)
    return path


def _records(out: Path) -> dict[str, dict]:
    return {Path(r["file"]).name: r for r in map(json.loads, (out / "predictions.jsonl").read_text().splitlines())}


def _without_xmp(data: bytes) -> bytes:
    """A JPEG's bytes with its XMP APP1 segment cut out."""
    at = data.index(b"http://ns.adobe.com/xap/1.0/\x00") - 4
    length = int.from_bytes(data[at + 2 : at + 4], "big")
    return data[:at] + data[at + 2 + length :]


# -- the GPano convention -------------------------------------------------------------------------------------------
def _horizon_rows(pose_pitch: float, pose_roll: float, height: int = 90) -> np.ndarray:
    """Per column, the row where a world-level horizon (white sky over black ground) appears in a camera of
    that GPano pose."""
    sky = torch.zeros(1, 1, height, 2 * height)
    sky[:, :, : height // 2] = 1.0
    tilted = tilt(sky, *angles_from_gpano(pose_pitch, pose_roll))
    return (tilted[0, 0] > 0.5).sum(0).numpy()  # rows of sky above the horizon, per column


def test_gpano_pose_follows_the_specification() -> None:
    height = 90  # 2° per row; the image centre is column 90 (longitude 0), longitude ±45° at columns 45 and 135
    # PosePitchDegrees: the centre of the image looks 10° above the horizon → the horizon lies 10° below the middle
    rows = _horizon_rows(10.0, 0.0, height)
    assert abs(rows[height] - (height / 2 + 5)) <= 1
    # PoseRollDegrees: as roll increases the horizon rotates counter-clockwise: it rises to the right of centre
    rows = _horizon_rows(0.0, 10.0, height)
    assert rows[135] < height / 2 - 2 < height / 2 + 2 < rows[45]
    # the conversion is a bijection that agrees with ours for small tilts
    for pitch, roll in [(0.0, 0.0), (30.0, 40.0), (-50.0, 70.0), (80.0, -20.0)]:
        assert np.allclose(angles_from_gpano(*gpano_pose(pitch, roll)), (pitch, roll), atol=1e-9)
    assert np.allclose(gpano_pose(0.5, -0.3), (0.5, -0.3), atol=1e-3)


# -- corrected outputs keep the metadata ---------------------------------------------------------------------------
@pytest.mark.parametrize("fmt", ["JPEG", "PNG"])
def test_predict_keeps_exif_icc_and_xmp_with_a_level_pose(tmp_path: Path, fmt: str) -> None:
    suffix = ".jpg" if fmt == "JPEG" else ".png"
    source = _photo(tmp_path / f"pano{suffix}", _uint8(tilt(_upright(), PITCH, ROLL)), fmt)
    before = read_metadata(source)
    out = tmp_path / "out"
    assert main(["predict", str(source), "--out", str(out), "--method", "vp", "--quiet"]) == 0
    written = Path(_records(out)[source.name]["output"])
    assert written.suffix == suffix
    after = read_metadata(written)
    assert after.icc_profile == before.icc_profile
    with Image.open(written) as image:
        exif = image.getexif()
        assert exif[0x010F] == "Ricoh" and exif[0x0112] == 1  # kept, orientation normalised
        assert exif.get_ifd(0x8769)[0xA002] == image.size[0]
    gpano = after.gpano
    assert gpano["ProjectionType"] == "equirectangular" and gpano["FullPanoWidthPixels"] == "512"
    assert float(gpano["PosePitchDegrees"]) == 0.0 and float(gpano["PoseRollDegrees"]) == 0.0
    assert b"someone" in after.xmp  # the rest of the XMP is kept


def test_predict_keeps_16_bits_alpha_and_gray_with_the_metadata(tmp_path: Path) -> None:
    import cv2

    from upright.data.io import read_pixels, to_rgb_uint8
    from upright.geometry import correct_uint8
    from upright.metadata import _png_with_metadata_of

    tilted = tilt(_upright(128), PITCH, ROLL)[0].permute(1, 2, 0).numpy()  # 128×256×3 in [0, 1]
    noise = np.random.default_rng(0).integers(0, 256, tilted.shape)  # below the 8-bit step
    deep = np.clip(tilted * 65535 + noise - 128, 0, 65535).astype(np.uint16)
    # a 16-bit PNG carrying EXIF, ICC and GPano XMP: OpenCV's pixels, the metadata chunks of a Pillow-written photo
    donor = _photo(tmp_path / "donor.png", _uint8(tilt(_upright(128), PITCH, ROLL)), "PNG").read_bytes()
    encoded = cv2.imencode(".png", cv2.cvtColor(deep, cv2.COLOR_RGB2BGR))[1].tobytes()
    inputs = tmp_path / "in"
    inputs.mkdir()
    (inputs / "deep.png").write_bytes(_png_with_metadata_of(encoded, donor))
    before = read_metadata(inputs / "deep.png")
    assert before.icc_profile and before.exif and b"GPano" in before.xmp  # Pillow reads what the file carries
    rgba = np.concatenate([_uint8(tilt(_upright(128), PITCH, ROLL)), np.full((128, 256, 1), 200, np.uint8)], axis=2)
    rgba[:, :40, 3] = 0  # a transparent band
    Image.fromarray(rgba).save(inputs / "alpha.png")
    Image.fromarray(_uint8(tilt(_upright(128), PITCH, ROLL))).convert("L").save(inputs / "gray.jpg", quality=95)
    out = tmp_path / "out"
    assert main(["predict", str(inputs), "--out", str(out), "--method", "vp", "--quiet"]) == 0
    records = _records(out)
    written = read_pixels(records["deep.png"]["output"])
    assert written.dtype == np.uint16 and written.shape == deep.shape
    pitch, roll = records["deep.png"]["pitch"], records["deep.png"]["roll"]
    eight_bit = correct_uint8(to_rgb_uint8(deep, "deep"), pitch, roll)
    assert np.abs(written / 257.0 - eight_bit).max() <= 1.5  # the same correction, at 16 bits
    assert (written % 257 != 0).mean() > 0.9
    after = read_metadata(records["deep.png"]["output"])
    assert after.icc_profile == before.icc_profile and b"someone" in after.xmp
    assert float(after.gpano["PosePitchDegrees"]) == 0.0 and float(after.gpano["PoseRollDegrees"]) == 0.0
    with Image.open(records["deep.png"]["output"]) as image:
        assert image.getexif()[0x010F] == "Ricoh" and image.getexif()[0x0112] == 1
    alpha = read_pixels(records["alpha.png"]["output"])
    assert alpha.shape == (128, 256, 4) and alpha[..., 3].min() == 0 and alpha[..., 3].max() == 200
    gray = read_pixels(records["gray.jpg"]["output"])
    assert gray.shape == (128, 256) and gray.dtype == np.uint8


def test_an_hdr_panorama_is_read_exposed_and_written_as_radiance(tmp_path: Path) -> None:
    import cv2

    from upright.data.io import read_pixels, to_rgb_uint8

    srgb = _uint8(tilt(_upright(128), PITCH, ROLL)).astype(np.float32) / 255.0
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    inputs = tmp_path / "in"
    inputs.mkdir()
    Image.fromarray(_uint8(tilt(_upright(128), PITCH, ROLL))).save(inputs / "camera.png")
    cv2.imwrite(str(inputs / "scene.hdr"), cv2.cvtColor(linear * 30.0, cv2.COLOR_RGB2BGR))  # radiance up to 30
    pixels = read_pixels(inputs / "scene.hdr")
    assert to_rgb_uint8(pixels, "clipped").mean() > 200  # clipped as display values, the scene is nearly white
    view = to_rgb_uint8(pixels, "scene.hdr", linear=True)
    assert np.corrcoef(view.ravel(), (srgb * 255).ravel())[0, 1] > 0.95  # exposed and encoded, it is the photo
    out = tmp_path / "out"
    assert main(["predict", str(inputs), "--out", str(out), "--method", "vp", "--quiet"]) == 0
    records = _records(out)
    camera, scene = records["camera.png"], records["scene.hdr"]
    assert abs(scene["pitch"] - camera["pitch"]) < 1.0 and abs(scene["roll"] - camera["roll"]) < 1.0
    written = read_pixels(scene["output"])
    assert scene["output"].endswith(".hdr") and written.dtype == np.float32 and written.max() > 5.0


# -- --write-pose: the original bytes, the pose in the XMP ---------------------------------------------------------
def test_write_pose_round_trip_levels_the_panorama_with_upright_geometry(tmp_path: Path) -> None:
    upright = _upright(128)
    source = _photo(tmp_path / "pano.jpg", _uint8(tilt(upright, PITCH, ROLL)))
    target = write_pose(source, tmp_path / "posed.jpg", PITCH, ROLL, {"confidence": "0.8"})
    data, original = target.read_bytes(), source.read_bytes()
    assert _without_xmp(data) == _without_xmp(original)  # nothing but the XMP changed: no resampling
    pose = read_pose(target)
    assert pose is not None and pose != (3.5, -2.0)
    assert xmp_properties(read_metadata(target).xmp, UPRIGHT_NS)["confidence"] == "0.8"
    assert xmp_properties(read_metadata(target).xmp, GPANO)["ProjectionType"] == "equirectangular"
    # apply the written pose with upright.geometry: the upright original comes back
    tilted = torch.from_numpy(np.array(Image.open(target).convert("RGB"))).permute(2, 0, 1)[None].float() / 255
    levelled = correct(tilted, *angles_from_gpano(*pose))
    band = slice(16, -16)  # the poles are stretched by any resampling
    assert (levelled - upright)[..., band, :].abs().mean() < 0.03
    wrong = correct(tilted, *angles_from_gpano(-pose[0], -pose[1]))  # the opposite sign does not level it
    assert (wrong - upright)[..., band, :].abs().mean() > 0.06


def test_predict_write_pose_copies_the_file_except_its_xmp(tmp_path: Path) -> None:
    upright = _upright(256)
    source = _photo(tmp_path / "room.jpg", _uint8(tilt(upright, PITCH, ROLL)))
    png = _photo(tmp_path / "room.png", _uint8(tilt(upright, PITCH, ROLL)), "PNG")
    out = tmp_path / "out"
    code = main(["predict", str(source), str(png), "--out", str(out), "--method", "vp", "--write-pose", "--quiet"])
    assert code == 0
    records = _records(out)
    for name in ("room.jpg", "room.png"):
        record = records[name]
        target = Path(record["output"])
        assert target.name == name.replace("room", "room_pose")
        pose = read_pose(target)
        assert np.allclose(angles_from_gpano(*pose), (record["pitch"], record["roll"]), atol=1e-3)
        assert abs(angles_from_gpano(*pose)[0] - PITCH) < 3 and abs(angles_from_gpano(*pose)[1] - ROLL) < 3
    assert _without_xmp(Path(records["room.jpg"]["output"]).read_bytes()) == _without_xmp(source.read_bytes())
    pixels = np.asarray(Image.open(records["room.png"]["output"]))
    assert np.array_equal(pixels, np.asarray(Image.open(png)))


# -- never lose a run ----------------------------------------------------------------------------------------------
def test_a_second_run_refuses_unless_overwrite(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    source = tmp_path / "in" / "room.jpg"
    source.parent.mkdir()
    _photo(source, _uint8(tilt(_upright(), 5.0, 5.0)))
    out = tmp_path / "out"
    args = ["predict", str(source), "--out", str(out), "--method", "vp", "--quiet"]
    assert main(args) == 0
    first = (out / "predictions.jsonl").read_bytes()
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "previous run" in err and "--overwrite" in err and err.count("\n") == 1
    assert (out / "predictions.jsonl").read_bytes() == first
    assert main([*args, "--overwrite"]) == 0
    assert len((out / "predictions.jsonl").read_text().splitlines()) == 1


def test_out_inside_an_input_folder_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    folder = tmp_path / "in"
    folder.mkdir()
    _photo(folder / "room.jpg", _uint8(tilt(_upright(), 5.0, 5.0)))
    assert main(["predict", str(folder), "--out", str(folder / "res"), "--method", "vp", "--quiet"]) == 0
    assert "lies inside the input folder" in capsys.readouterr().err


@pytest.mark.parametrize(
    "bad", [["--device", "bogus"], ["--batch-size", "0"], ["--ensemble", "0"], ["--device", "cuda:x"]]
)
def test_bad_options_are_one_line_usage_errors(tmp_path: Path, capsys: pytest.CaptureFixture, bad) -> None:
    (tmp_path / "a.jpg").write_bytes(b"")
    assert main(["predict", str(tmp_path / "a.jpg"), "--out", str(tmp_path / "o"), *bad]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err


def test_one_failing_image_never_fails_its_chunk(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A method that fails on a black image (as a corrupt decode would): the rest of its batch succeeds."""
    from upright.api import Corrector

    estimate = Corrector.estimate

    def fragile(self, images):
        if any(int(image.max()) == 0 for image in images):
            raise ValueError("cannot handle a black image")
        return estimate(self, images)

    monkeypatch.setattr(Corrector, "estimate", fragile)
    room = _uint8(tilt(_upright(), 5.0, 5.0))
    paths = []
    for name, image in (("a", room), ("black", np.zeros_like(room)), ("c", room)):
        paths.append(str(tmp_path / f"{name}.png"))
        Image.fromarray(image).save(paths[-1])
    out = tmp_path / "out"
    code = main(["predict", *paths, "--out", str(out), "--method", "vp", "--batch-size", "3", "--quiet"])
    records = _records(out)
    assert code == 1 and "cannot handle a black image" in records["black.png"]["error"]
    assert "error" not in records["a.png"] and "error" not in records["c.png"]


def test_write_pose_refuses_other_formats(tmp_path: Path) -> None:
    Image.fromarray(np.zeros((8, 16, 3), np.uint8)).save(tmp_path / "a.bmp")
    with pytest.raises(ValueError, match="a.bmp.*JPEG and PNG"):
        write_pose(tmp_path / "a.bmp", tmp_path / "b.bmp", 1.0, 2.0)
    buffer = io.BytesIO()
    Image.fromarray(np.zeros((8, 16, 3), np.uint8)).save(buffer, "JPEG")
    (tmp_path / "plain.jpg").write_bytes(buffer.getvalue())  # no XMP yet: one is added
    write_pose(tmp_path / "plain.jpg", tmp_path / "posed.jpg", 1.0, 2.0)
    assert np.allclose(read_pose(tmp_path / "posed.jpg"), gpano_pose(1.0, 2.0), atol=1e-3)
