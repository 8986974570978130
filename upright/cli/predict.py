"""``upright predict INPUT... --out DIR``: correct tilted panoramas.

    upright predict tilted/ shots/*.jpg --out upright_out        # default: hybrid, shipped real-photo model
    upright predict pano.png --out out --method network          # the shipped network alone
    upright predict pano.png --out out --method vp               # training-free lines only (may decline)
    upright predict pano.png --out out --ckpt last.ckpt          # your own checkpoint (as the hybrid's prior)

The default method is ``hybrid``: the shipped network (rotation-ensembled over 8 exact copies and refined once)
gives a prior and its calibrated expected error, and the global line evidence of the full-resolution image
settles it; ``--ensemble 1 --refine-steps 0`` turn the two inference switches off.

INPUTs are files, folders (searched recursively) and glob patterns (quoted, ``**`` allowed). For every input
``<stem>_upright.<ext>`` is written under DIR (files found in a folder keep their sub-folder), and one JSON
line per input to ``DIR/predictions.jsonl``: ``{"file", "pitch", "roll", "rotation" (3×3), "up", "seconds"}`` or
``{"file", "error"}``; ``confidence`` is the calibrated probability that the answer is within 5° (see
README, "On real photographs"), ``source`` the evidence behind it (``network``, ``manhattan``, ``horizon``,
``prior``), ``sigma_deg`` its expected error.

- ``--mode angle`` (default): the network sees the image resized (area interpolation) to its input size; the
  ORIGINAL image is corrected by angle compensation at its full resolution. ``--mode lut``: the network's
  generated upright panorama at the network's resolution.
- The extension is kept (JPEG quality 95); formats OpenCV cannot write as 8-bit (``.exr``, ``.hdr``, ``.pfm``)
  are written as ``.png``. Grayscale, RGBA, CMYK and 16-bit inputs are converted to 8-bit RGB: the output is
  8-bit RGB. The photo's EXIF (orientation 1), RGB ICC profile and XMP are kept, its GPano pose set to 0
  (:mod:`upright.metadata`; what each format keeps: docs/predict.md).
- ``--write-pose``: no resampling; ``<stem>_pose.<ext>`` is the original file byte for byte except its XMP, which
  carries the estimate as GPano ``PosePitchDegrees`` / ``PoseRollDegrees`` (and ``upright:confidence``), so a
  360° viewer that honours GPano shows it level (JPEG and PNG; sign convention in docs/predict.md).
- Inputs are never written into or over: an ``--out`` that equals an input folder is refused; one inside an
  input folder is reported (its files are not read as inputs). A previous run is never replaced silently: an
  ``--out`` that holds one (``predictions.jsonl`` or result images) is refused unless ``--overwrite``.
- A bad file (unreadable, corrupt, empty, not 2:1, too small, declined by ``vp``) gets an error line naming the
  file and the problem; the others are still processed.

Exit code: 0 when every input succeeded, 1 when at least one failed (see predictions.jsonl), 2 for a usage
error (bad options, unknown device, missing checkpoint, refused --out): one line on stderr, no traceback.
"""

from __future__ import annotations

import argparse
import glob
import json
import re
import sys
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from upright.data.io import IMAGE_SUFFIXES, PanoramaError, check_panorama_shape, read_pixels, rgb_view
from upright.methods.names import DECLINED, READOUTS

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
# OpenCV writes these only as float images; the 8-bit upright result goes to PNG instead.
WRITE_AS = {".exr": ".png", ".hdr": ".png", ".pfm": ".png"}  # for 8-bit pixels (e.g. --mode lut)
WRITABLE = {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp"}
JPEG_QUALITY = 95


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``upright predict``'s options to ``parser``."""
    parser.add_argument("inputs", nargs="+", metavar="INPUT", help="image files, folders (recursive) or globs")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="output folder (created)")
    parser.add_argument(
        "--ckpt",
        type=Path,
        default=None,
        metavar="PATH",
        help="a train.py checkpoint or weights file (default: the shipped weights); confidence curves are read "
        "from <stem>.calibration.json beside it when present",
    )
    parser.add_argument(
        "--method",
        choices=("network", "vp", "hybrid"),
        default="hybrid",
        help="hybrid (default: the network settled by the global line evidence), network (alone) or vp "
        "(training-free lines; declines weak evidence)",
    )
    parser.add_argument("--ensemble", type=int, default=None, help="rotation-ensemble copies (default 8; 1 = off)")
    parser.add_argument("--refine-steps", type=int, default=None, help="iterative refinement steps (default 1)")
    parser.add_argument(
        "--early-ensemble",
        type=int,
        default=None,
        help="rotation copies in the refinement steps before the last (default: --ensemble); the last step keeps "
        "--ensemble copies, whose spread the confidence is read from",
    )
    parser.add_argument(
        "--readout",
        choices=READOUTS,
        default=None,
        help="where the network's up vector is read (default auto: its up-field head if any, else its angle head)",
    )
    parser.add_argument(
        "--refiner",
        default=None,
        metavar="self|PATH",
        help="network of the refinement steps (default: the shipped refiner with the shipped weights, else the "
        "network itself; self = the network itself; or a checkpoint)",
    )
    parser.add_argument(
        "--mode",
        choices=("angle", "lut"),
        default="angle",
        help="angle: correct the original at full resolution by the estimated angles (default); "
        "lut: the network's generated upright panorama at its resolution",
    )
    parser.add_argument("--device", default="auto", help="auto (cuda if available), cpu, cuda, cuda:1, ...")
    parser.add_argument("--batch-size", type=int, default=4, help="images per network forward (default 4)")
    parser.add_argument(
        "--max-radius-deg", type=float, default=None, help="hybrid: largest acceptance radius around the prior"
    )
    parser.add_argument("--no-images", action="store_true", help="only write predictions.jsonl")
    parser.add_argument(
        "--write-pose",
        action="store_true",
        help="no resampling: copy each JPEG/PNG unchanged except its XMP, which gets the estimated GPano pose",
    )
    parser.add_argument("--overwrite", action="store_true", help="replace the results of a previous run in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress bar or summary (errors still on stderr)")


def _is_glob(text: str) -> bool:
    return any(c in text for c in "*?[")


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def collect_inputs(
    inputs: list[str], out: Path, notes: list[str] | None = None
) -> tuple[list[tuple[Path, Path]], list[dict[str, Any]]]:
    """(file, relative output base) pairs and error records of INPUT arguments.

    Folders are searched recursively (files under ``out`` skipped, so re-runs do not pick up results, and a
    line saying so appended to ``notes``); the relative base keeps a file's sub-folder under a folder input.
    Refuses (ValueError) an ``out`` that is an input folder or an existing file.
    """
    out_resolved = out.expanduser().resolve()
    if out_resolved.is_file():
        raise ValueError(f"--out {out}: is an existing file, not a folder")
    files: list[tuple[Path, Path]] = []
    errors: list[dict[str, Any]] = []
    for text in inputs:
        path = Path(text).expanduser()
        if path.is_dir():
            if _same(path, out_resolved):
                message = f"--out {out}: is the input folder {text}; choose another (inputs are never written to)"
                raise ValueError(message)
            images = [p for p in path.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()]
            found = sorted(p for p in images if out_resolved not in p.resolve().parents)
            if notes is not None and out_resolved.is_relative_to(path.resolve()):
                notes.append(
                    f"--out {out} lies inside the input folder {text}: the {len(images) - len(found)} image(s) "
                    "under it are not read as inputs"
                )
            if not found:
                errors.append({"file": text, "error": f"{text}: folder holds no images ({', '.join(IMAGE_SUFFIXES)})"})
            files += [(p, p.relative_to(path).with_suffix("")) for p in found]
        elif path.exists():
            files.append((path, Path(path.stem)))
        elif _is_glob(text):
            matches = sorted(Path(p) for p in glob.glob(str(path), recursive=True) if Path(p).is_file())
            if not matches:
                errors.append({"file": text, "error": f"{text}: pattern matches no files"})
            files += [(p, Path(p.stem)) for p in matches]
        else:
            errors.append({"file": text, "error": f"{text}: no such file or folder"})
    # One entry per distinct file, in order.
    seen: set[Path] = set()
    unique = []
    for file, base in files:
        key = file.resolve()
        if key not in seen:
            seen.add(key)
            unique.append((file, base))
    return unique, errors


def output_path(
    out: Path, file: Path, base: Path, taken: set[Path], inputs: set[Path], tag: str = "upright", keep_suffix=False
) -> Path:
    """``out/<base>_<tag>.<ext>``, unique among ``taken`` and never one of the ``inputs``."""
    suffix = file.suffix.lower()
    if not keep_suffix:
        suffix = WRITE_AS.get(suffix, suffix if suffix in WRITABLE else ".png")
    stem = f"{base.name}_{tag}"
    parent = out / base.parent
    candidate = parent / f"{stem}{suffix}"
    k = 1
    while candidate.resolve() in taken or candidate.resolve() in inputs:
        candidate = parent / f"{stem}_{k}{suffix}"
        k += 1
    taken.add(candidate.resolve())
    return candidate


def previous_run(out: Path) -> list[Path]:
    """The files of an earlier ``upright predict`` run in ``out``: predictions.jsonl and result images."""
    if not out.is_dir():
        return []
    marks = [out / "predictions.jsonl"] if (out / "predictions.jsonl").is_file() else []
    return marks + sorted(p for p in out.rglob("*") if p.is_file() and re.search(r"_(upright|pose)(_\d+)?$", p.stem))


def write_image(path: Path, image: np.ndarray, source: Path | None = None) -> None:
    """Write the upright ``image`` (the input's pixel format: gray, RGB or RGBA, 8-bit, 16-bit or float) keeping
    the extension (JPEG quality 95); with ``source``, carry its EXIF, ICC profile and XMP as far as the format
    can (:func:`upright.metadata.for_corrected`, GPano pose 0; :func:`upright.metadata.save_image`)."""
    from upright.metadata import Metadata, for_corrected, read_metadata, save_image

    meta = Metadata()
    if source is not None:
        from PIL import Image, UnidentifiedImageError

        meta = read_metadata(source)
        try:
            with Image.open(source) as original:
                source_width = original.size[0]
        except (OSError, UnidentifiedImageError):
            source_width = None
        meta = for_corrected(meta, image.shape[1], image.shape[0], source_width)
    try:
        save_image(path, image, meta, quality=JPEG_QUALITY)
    except ValueError as error:
        raise PanoramaError(str(error)) from None


class _Progress:
    """A rich progress bar on stderr (nothing with ``quiet``)."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.bar = None
        if not quiet and total:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(
                TextColumn("predict"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeRemainingColumn(),
                TextColumn("{task.fields[name]}"),
                console=Console(stderr=True),
                transient=False,
            )
            self.task = self.bar.add_task("predict", total=total, name="")
            self.bar.start()

    def advance(self, name: str) -> None:
        if self.bar is not None:
            self.bar.update(self.task, advance=1, name=name)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _error(message: str) -> None:
    print(f"upright predict: {message}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Predict every input; write images and predictions.jsonl; return the exit code (0: all succeeded)."""
    from upright.api import Corrector

    method = args.method
    network_options = {
        "checkpoint": args.ckpt,
        "ensemble": args.ensemble,
        "refine_steps": args.refine_steps,
        "early_ensemble": args.early_ensemble,
        "readout": args.readout,
        "refiner": args.refiner,
    }
    if method == "vp" and any(v is not None for v in network_options.values()):
        _error(
            "--method vp is training-free: --ckpt, --ensemble, --refine-steps, --early-ensemble, --readout and "
            "--refiner do not apply"
        )
        return EXIT_USAGE
    if args.batch_size < 1:
        _error(f"--batch-size must be at least 1, got {args.batch_size}")
        return EXIT_USAGE
    if args.write_pose and (args.no_images or args.mode == "lut"):
        _error("--write-pose writes the pose into a copy of each input: --no-images and --mode lut do not apply")
        return EXIT_USAGE
    out: Path = args.out.expanduser()
    earlier = previous_run(out)
    if earlier and not args.overwrite:
        _error(
            f"--out {out} holds a previous run ({', '.join(p.name for p in earlier[:3])}"
            f"{', …' if len(earlier) > 3 else ''}); choose another folder or pass --overwrite to replace it"
        )
        return EXIT_USAGE
    notes: list[str] = []
    try:
        from upright.api import resolve_device

        resolve_device(args.device)  # an unknown device fails here, before any weights are read
        files, records = collect_inputs(args.inputs, out, notes)
        options = {k: v for k, v in network_options.items() if v is not None}
        if args.max_radius_deg is not None:
            options["max_radius_deg"] = args.max_radius_deg
        corrector = Corrector(method=method, mode=args.mode, device=args.device, **options)
    except (ValueError, FileNotFoundError) as error:
        _error(str(error))
        return EXIT_USAGE
    out.mkdir(parents=True, exist_ok=True)
    inputs = {file.resolve() for file, _ in files}
    taken: set[Path] = set()
    failed = len(records)
    for line in notes:
        _error(line)
    for record in records:
        _error(record["error"])
    progress = _Progress(len(files), args.quiet)
    with (out / "predictions.jsonl").open("w", encoding="utf-8") as jsonl:
        for record in records:
            jsonl.write(json.dumps(record, ensure_ascii=False) + "\n")
        try:
            for start in range(0, len(files), args.batch_size):
                chunk = files[start : start + args.batch_size]
                records_chunk = _predict_chunk(
                    corrector, chunk, out, taken, inputs, not args.no_images, write_pose=args.write_pose
                )
                for record in records_chunk:
                    jsonl.write(json.dumps(record, ensure_ascii=False) + "\n")
                    jsonl.flush()
                    if "error" in record:
                        failed += 1
                        _error(record["error"])
                    progress.advance(Path(record["file"]).name)
        finally:
            progress.close()
    total = len(files) + len(records)
    if not args.quiet:
        print(
            f"upright predict: {total - failed}/{total} succeeded ({method}, mode={args.mode}, {corrector.device}); "
            f"wrote {out / 'predictions.jsonl'}",
            file=sys.stderr,
        )
    return EXIT_OK if failed == 0 and total > 0 else EXIT_FAILED


def _predict_chunk(
    corrector: Any,
    chunk: list[tuple[Path, Path]],
    out: Path,
    taken: set[Path],
    inputs: set[Path],
    write: bool,
    write_pose: bool = False,
) -> list[dict[str, Any]]:
    """Records of one batch: read each file (errors per file), one network forward, correct and write each.

    A forward that fails for the batch is retried image by image, so one failing image fails alone."""
    records: list[dict[str, Any] | None] = [None] * len(chunk)
    images, where, seconds = [], [], []
    # the file's own pixels where they are not uint8 RGB (16-bit, float, gray, alpha) and an upright image is
    # resampled from them (not for --write-pose, nor --mode lut, whose image is the network's)
    own: dict[int, np.ndarray] = {}
    keep_own = write and not write_pose and corrector.mode != "lut"
    for k, (file, _) in enumerate(chunk):
        t0 = time.perf_counter()
        try:
            pixels = read_pixels(file)
            image = rgb_view(pixels, file)
            check_panorama_shape(file, image.shape[0], image.shape[1])
        except PanoramaError as error:
            records[k] = {"file": str(file), "error": str(error)}
            continue
        except (OSError, cv2.error, MemoryError) as error:
            records[k] = {"file": str(file), "error": f"{file}: cannot read ({type(error).__name__}: {error})"}
            continue
        images.append(image)
        where.append(k)
        seconds.append(time.perf_counter() - t0)
        if keep_own and image is not pixels:
            own[k] = pixels
    if images:
        t0 = time.perf_counter()
        estimates: list[Any] = []
        try:
            estimates = corrector.estimate(images)
        except (RuntimeError, ValueError):  # e.g. out of memory, or one image the method fails on: one by one
            estimates = []
            for k, image in zip(where, images, strict=True):
                try:
                    estimates += corrector.estimate([image])
                except (RuntimeError, ValueError) as failure:
                    message = f"{chunk[k][0]}: {type(failure).__name__}: {failure}"
                    records[k] = {"file": str(chunk[k][0]), "error": message}
                    estimates.append(None)
        shared = (time.perf_counter() - t0) / len(images)
        for image, k, read_s, estimate in zip(images, where, seconds, estimates, strict=True):
            file, base = chunk[k]
            if estimate is None:
                continue
            if not estimate.answered:
                records[k] = {"file": str(file), "error": f"{file}: {DECLINED}"}
                continue
            t1 = time.perf_counter()
            try:
                prediction = corrector.finish(image, estimate, return_image=write and not write_pose and k not in own)
                if k in own:
                    from upright.geometry import correct_array

                    prediction.image = correct_array(own[k], prediction.pitch, prediction.roll, device=corrector.device)
                record = prediction.to_json()
                if write_pose:
                    from upright.metadata import write_pose as copy_with_pose

                    target = output_path(out, file, base, taken, inputs, tag="pose", keep_suffix=True)
                    confidence = {} if prediction.confidence is None else {"confidence": f"{prediction.confidence:.4f}"}
                    copy_with_pose(file, target, prediction.pitch, prediction.roll, confidence)
                    record["output"] = str(target)
                elif write:
                    # float pixels (HDR) keep the input's format, which holds them; 8-bit output of one becomes PNG
                    floating = prediction.image.dtype.kind == "f"
                    target = output_path(out, file, base, taken, inputs, keep_suffix=floating)
                    write_image(target, prediction.image, file)
                    record["output"] = str(target)
            except (RuntimeError, ValueError, OSError, cv2.error) as failure:
                records[k] = {"file": str(file), "error": f"{file}: {type(failure).__name__}: {failure}"}
                continue
            record["file"] = str(file)
            record["seconds"] = round(read_s + shared + time.perf_counter() - t1, 4)
            records[k] = record
    return [r for r in records if r is not None]


def main(argv: list[str] | None = None) -> int:
    """``python -m upright.cli.predict``."""
    parser = argparse.ArgumentParser(
        prog="upright predict", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
