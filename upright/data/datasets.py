"""Datasets of UPRIGHT panoramas with the (pitch, roll) each sample is to be tilted by.

Every item is a dict: ``upright`` (uint8 3×H×W), ``angles`` (float32 [pitch, roll] degrees), ``index`` and
``source`` (a path or a synthetic id). Tilting, cubemaps and LUTs happen later, batched, on the device
(:class:`upright.data.transforms.BatchTransform`). The precomputed split-list mode also yields the authors'
tilted image as ``erp`` and their LUT converted to ours as ``lut``.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch.utils.data import Dataset

from upright.data.io import (
    PanoramaError,
    check_fold,
    cross_validation_files,
    expand_roots,
    find_images,
    load_panorama,
    resize_panorama,
)
from upright.data.levels import level_key, levelled, read_levels
from upright.data.official import load_official_lut, official_lut_angles
from upright.data.tilts import TiltSampler
from upright.geometry import upright_lut

if TYPE_CHECKING:
    from upright.synthetic import TextureBank

log = logging.getLogger(__name__)
_REPORTED: set[str] = set()


def reset_reported() -> None:
    """Forget which skipped files were reported (each job of a multirun reports its own)."""
    _REPORTED.clear()


def _report_once(message: str, key: str) -> None:
    if key not in _REPORTED:
        _REPORTED.add(key)
        log.warning("skipping %s", message)


def _chw(image: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(image.transpose(2, 0, 1)))


class PanoramaDataset(Dataset):
    """Base: subclasses implement ``__len__``, ``load(index) -> uint8 H×W×3`` and ``source(index)``."""

    def __init__(self, height: int, tilts: TiltSampler | None = None) -> None:
        if height < 8:
            raise ValueError(f"height must be at least 8 pixels, got {height}")
        self.height = int(height)
        self.tilts = tilts or TiltSampler()

    def load(self, index: int) -> tuple[np.ndarray, int]:
        """The uint8 H×W×3 image of ``index`` and the index it actually came from (bad files are skipped)."""
        raise NotImplementedError

    def source(self, index: int) -> str:
        raise NotImplementedError

    def angles(self, index: int) -> tuple[float, float]:
        return self.tilts(index)

    def __getitem__(self, index: int) -> dict:
        image, used = self.load(index)
        return {
            "upright": _chw(image),
            "angles": torch.tensor(self.angles(index), dtype=torch.float32),
            "index": index,
            "source": self.source(used),
        }


# Real panoramas are read at this height to cut texture patches: 64 texels over 62° need ~0.7° per pixel.
_TEXTURE_SOURCE_HEIGHT = 256


class SyntheticPanoramas(PanoramaDataset):
    """Procedural panoramas of :func:`upright.synthetic.render`, deterministic from (seed, index).

    Args:
        length: number of distinct scenes.
        height: ERP height (width 2·height).
        seed: scene seed; use different seeds for train, val and test.
        kind: ``None`` (mixed), ``"indoor"``, ``"outdoor"`` or ``"sparse"``.
        tilts: tilt sampler (fresh per call for training, fixed for evaluation).
        cache: render every scene once, on first use, and keep the uint8 images in memory.
        texture_roots: folders (or files) of real UPRIGHT panoramas to cut surface textures from
            (:class:`upright.synthetic.TextureBank`, two wall and two ground patches per panorama); used only
            where ``texture_probability`` > 0.
        texture_probability: the chance that a scene's walls (facades) and, apart, its floor (ground) take one
            of those real patches instead of their procedural colours.
        clutter: extra objects per scene (:func:`upright.synthetic.render`): pictures and furniture indoors,
            street furniture and poles outdoors, about 3·clutter of each; 0 renders the plain scenes.
        lighting: the chance that a scene casts shadows (:func:`upright.synthetic.render`): the sun's outdoors;
            indoors the ceiling lights' under the furniture, and often sunlight through a window.
        texture_cv_folds, texture_cv_fold: cut the textures only from the training folds of each texture root
            (as :class:`FolderPanoramas` ``cv_folds``, ``cv_fold``), so that a held-out fold is not seen as
            texture either; 0 uses every panorama.
    """

    def __init__(
        self,
        length: int = 4000,
        height: int = 64,
        seed: int = 0,
        kind: str | None = None,
        tilts: TiltSampler | None = None,
        cache: bool = True,
        texture_roots: Sequence[str | Path] = (),
        texture_probability: float = 0.0,
        clutter: float = 0.0,
        lighting: float = 0.0,
        texture_cv_folds: int = 0,
        texture_cv_fold: int = 0,
    ) -> None:
        super().__init__(height, tilts)
        if length < 1:
            raise ValueError(f"length must be positive, got {length}")
        if not 0 <= texture_probability <= 1:
            raise ValueError(f"texture_probability must be in [0, 1], got {texture_probability}")
        if clutter < 0:
            raise ValueError(f"clutter must be >= 0, got {clutter}")
        if not 0 <= lighting <= 1:
            raise ValueError(f"lighting must be in [0, 1], got {lighting}")
        if texture_probability > 0 and not texture_roots:
            raise ValueError("texture_probability > 0 needs texture_roots: folders of real upright panoramas")
        self.length, self.seed, self.kind, self.cache = int(length), int(seed), kind, cache
        self.texture_roots = [Path(r).expanduser() for r in texture_roots] if texture_probability > 0 else []
        self.texture_probability, self.clutter = float(texture_probability), float(clutter)
        self.lighting = float(lighting)
        self.texture_cv = (int(texture_cv_folds), int(texture_cv_fold)) if texture_cv_folds else None
        if self.texture_cv:
            check_fold(*self.texture_cv)  # now, not at the first render
        self._textures: TextureBank | None = None
        self._images: torch.Tensor | None = None

    def __len__(self) -> int:
        return self.length

    def preload(self) -> None:
        """Render every scene now (call before forking loader workers so they share the memory)."""
        if self.cache and self._images is None:
            self._images = torch.stack([torch.from_numpy(self._render(i)) for i in range(self.length)])

    def texture_bank(self) -> TextureBank | None:
        """The bank of real patches (cut once, on first use), or None without texture roots."""
        if self._textures is None and self.texture_roots:
            from upright.synthetic import TextureBank

            images = []
            for root in self.texture_roots:
                files = find_images(root)
                if self.texture_cv:
                    files = cross_validation_files(files, *self.texture_cv, keep="train")
                for path in files:
                    try:
                        images.append(load_panorama(path, _TEXTURE_SOURCE_HEIGHT))
                    except PanoramaError as error:
                        _report_once(str(error), str(path))
            if not images:
                raise RuntimeError(f"texture_roots {[str(r) for r in self.texture_roots]}: no readable panorama")
            self._textures = TextureBank.from_panoramas(images, seed=self.seed)
        return self._textures

    def _render(self, index: int) -> np.ndarray:
        from upright.synthetic import render

        return render(
            index,
            seed=self.seed,
            height=self.height,
            kind=self.kind,
            textures=self.texture_bank(),
            texture_probability=self.texture_probability,
            clutter=self.clutter,
            lighting=self.lighting,
        )

    def load(self, index: int) -> tuple[np.ndarray, int]:
        if self.cache:
            self.preload()
            return self._images[index].numpy(), index
        return self._render(index), index

    def source(self, index: int) -> str:
        textured = f":textures{self.texture_probability:g}" if self.texture_roots else ""
        if textured and self.texture_cv:
            textured += f":without-fold{self.texture_cv[1]}of{self.texture_cv[0]}"
        cluttered = f":clutter{self.clutter:g}" if self.clutter else ""
        lit = f":lighting{self.lighting:g}" if self.lighting else ""
        return f"synthetic:{self.seed}:{index}{textured}{cluttered}{lit}"


def read_split(split_file: str | Path, split: str) -> list[str]:
    """Names listed under ``## <split>`` in a markdown split file (``- name`` lines), or every line of a
    plain text list when ``split`` is empty."""
    path = Path(split_file)
    lines = path.read_text().splitlines()
    if not split:
        return [line.strip() for line in lines if line.strip() and not line.startswith("#")]
    names, inside = [], False
    for line in lines:
        if line.startswith("#"):
            inside = line.lstrip("#").strip().lower() == split.lower()
        elif inside and line.strip().startswith("- "):
            names.append(line.strip()[2:].strip())
    if not names:
        raise ValueError(f"{path}: no '## {split}' section with '- name' lines")
    return names


class FolderPanoramas(PanoramaDataset):
    """Every image under a directory tree (optionally restricted to the names of one split).

    Unreadable, empty, too small or non-2:1 files are reported once, by path, and skipped: the item is
    replaced by the next good file, so an epoch never crashes on one bad file.

    Args:
        root: directory (searched recursively) or a single file; or several, comma-separated, each of which may
            be a glob pattern (:func:`upright.data.io.expand_roots`: ``…/real_panoramas_train*``).
        height: ERP height the images are resized to.
        tilts: tilt sampler.
        split_file: optional markdown/text file listing names (file stems or relative paths).
        split: the section of ``split_file`` to use (e.g. ``dev``).
        validate: read every file once now and drop the bad ones (reported once each), so that indices,
            tilts and the manifest name only usable files — use it for evaluation sets.
        cache: keep every decoded, resized image in memory after its first use (small sets, e.g. a few
            hundred panoramas, whose decoding would otherwise dominate a CPU training step).
        cv_folds, cv_fold: k-fold cross-validation over this folder (:func:`upright.data.io.cross_validation_folds`):
            with ``cv_folds`` ≥ 2, train without fold ``cv_fold``; 0 (the default) keeps every file. ``upright
            benchmark real --split fold:K/N`` scores the held-out fold.
        levels: a levels file (``upright level ROOT --out FILE``, :mod:`upright.data.levels`): each file it names
            is rotated once by its residual tilt as it is read (:func:`upright.data.levels.levelled`), so the
            labels are relative to the level scene rather than to the camera's own idea of level; files it
            does not name are used as they are.
    """

    def __init__(
        self,
        root: str | Path,
        height: int = 256,
        tilts: TiltSampler | None = None,
        split_file: str | Path | None = None,
        split: str = "",
        validate: bool = False,
        cache: bool = False,
        cv_folds: int = 0,
        cv_fold: int = 0,
        levels: str | Path | None = None,
    ) -> None:
        super().__init__(height, tilts)
        self.cache: dict[int, np.ndarray] | None = {} if cache else None
        self.roots = expand_roots(root)
        self.root = self.roots[0] if len(self.roots) == 1 else Path(str(root))
        files = []
        residuals = read_levels(levels) if levels else {}
        self.levels: dict[Path, tuple[float, float]] = {}
        for folder in self.roots:  # folds are dealt per folder, as `upright benchmark real --split fold:K/N` does
            found = find_images(folder)
            kept = cross_validation_files(found, int(cv_folds), int(cv_fold), keep="train") if cv_folds else found
            files += kept
            self.levels.update({p: residuals[k] for p in kept if (k := level_key(p, folder)) in residuals})
        if levels:
            log.info("%s: levelling %d of the %d files under %s", levels, len(self.levels), len(files), root)
        if split_file is not None:
            if len(self.roots) > 1:
                raise ValueError(f"{root}: a split file selects within one folder, not {len(self.roots)}")
            wanted = set(read_split(split_file, split))
            chosen = [f for f in files if f.stem in wanted or str(f.relative_to(self.root)) in wanted]
            found = {f.stem for f in chosen} | {str(f.relative_to(self.root)) for f in chosen}
            missing = sorted(wanted - found)
            if missing:
                raise FileNotFoundError(f"{self.root}: split '{split}' of {split_file} names missing {missing}")
            files = chosen
        self.files = files
        self._bad: set[int] = set()
        if validate:
            self.files = [f for f in files if self._readable(f)]
            if not self.files:
                raise RuntimeError(f"{self.root}: none of the {len(files)} images is a readable 2:1 panorama")

    @staticmethod
    def _readable(path: Path) -> bool:
        try:
            load_panorama(path)
            return True
        except PanoramaError as error:
            _report_once(str(error), str(path))
            return False

    def __len__(self) -> int:
        return len(self.files)

    def source(self, index: int) -> str:
        return str(self.files[index])

    def load(self, index: int) -> tuple[np.ndarray, int]:
        for offset in range(len(self.files)):
            candidate = (index + offset) % len(self.files)
            if candidate in self._bad:
                continue
            if self.cache is not None and candidate in self.cache:
                return self.cache[candidate], candidate
            try:
                path = self.files[candidate]
                if path in self.levels:
                    image = levelled(load_panorama(path), *self.levels[path], self.height)
                else:
                    image = load_panorama(path, self.height)
                if self.cache is not None:
                    self.cache[candidate] = image
                return image, candidate
            except PanoramaError as error:
                self._bad.add(candidate)
                _report_once(str(error), str(self.files[candidate]))
        raise RuntimeError(f"{self.root}: none of the {len(self.files)} images is a readable 2:1 panorama")


class MixedPanoramas(Dataset):
    """Several datasets of upright panoramas as one training set, each repeated to set its share.

    Item ``i`` walks through the parts in order, part ``k`` occupying ``len(part_k) · repeats[k]``
    consecutive indices (a shuffled loader then draws part ``k`` with that weight). Items keep their part's
    ``source``, so a prediction names its file.

    Args:
        parts: name → dataset factory (Hydra ``_partial_`` node) called with ``height=`` and ``tilts=``.
        height: ERP height passed to every part.
        tilts: tilt sampler passed to every part (fresh tilts for training).
        repeats: name → how many times that part is walked per epoch (default 1); 0 leaves it out.
    """

    def __init__(
        self,
        parts: Mapping[str, Callable[..., PanoramaDataset]],
        height: int = 64,
        tilts: TiltSampler | None = None,
        repeats: Mapping[str, int] | None = None,
    ) -> None:
        repeats = dict(repeats or {})
        unknown = sorted(set(repeats) - set(parts))
        if unknown:
            raise ValueError(f"MixedPanoramas.repeats names unknown parts {unknown}; parts are {sorted(parts)}")
        self.parts: list[tuple[str, PanoramaDataset, int]] = []
        for name, factory in parts.items():
            count = int(repeats.get(name, 1))
            if count < 0:
                raise ValueError(f"MixedPanoramas.repeats.{name} must be >= 0, got {count}")
            if count:
                self.parts.append((name, factory(height=height, tilts=tilts), count))
        if not self.parts:
            raise ValueError("MixedPanoramas: no part with a positive repeat count")
        self.height, self.tilts = int(height), tilts
        self._ends = np.cumsum([len(d) * count for _, d, count in self.parts])

    def __len__(self) -> int:
        return int(self._ends[-1])

    def locate(self, index: int) -> tuple[PanoramaDataset, int]:
        """(dataset, index inside it) of a mixed index."""
        if not 0 <= index < len(self):
            raise IndexError(f"index {index} out of range for {len(self)} mixed samples")
        k = int(np.searchsorted(self._ends, index, side="right"))
        start = int(self._ends[k - 1]) if k else 0
        dataset = self.parts[k][1]
        return dataset, (index - start) % len(dataset)

    def shares(self) -> dict[str, float]:
        """name → fraction of an epoch's samples drawn from that part."""
        total = float(len(self))
        return {name: len(d) * count / total for name, d, count in self.parts}

    def preload(self) -> None:
        for _, dataset, _ in self.parts:
            if hasattr(dataset, "preload"):
                dataset.preload()

    def source(self, index: int) -> str:
        dataset, inner = self.locate(index)
        return dataset.source(inner)

    def angles(self, index: int) -> tuple[float, float]:
        dataset, inner = self.locate(index)
        return dataset.angles(inner)

    def __getitem__(self, index: int) -> dict:
        dataset, inner = self.locate(index)
        item = dataset[inner]
        item["index"] = index
        return item


def _map_path(raw: str, root: Path, path_map: Mapping[str, str]) -> Path:
    text = raw.replace("\\", "/")
    for prefix, target in path_map.items():
        if text.lower().startswith(prefix.replace("\\", "/").lower()):
            text = target + text[len(prefix) :]
            break
    path = Path(text)
    if re.match(r"^[A-Za-z]:/", text):  # an unmapped Windows drive path: keep it relative to root
        path = Path(text[3:])
    return path if path.is_absolute() else root / path


class SplitListPanoramas(PanoramaDataset):
    """The authors' split lists: lines ``tilted_path lut_path pitch roll`` (integer degrees).

    Args:
        list_file: the label txt.
        height: ERP height.
        mode: ``regenerate`` — read the UPRIGHT image of each line (tilted path with ``upright_replace``
            applied) and tilt it on the fly by the listed angles; ``precomputed`` — read their tilted image and
            ``.mat`` LUT as well, converting the LUT to our frame (its rotation must match the labels).
        root: directory relative paths are resolved against (default: the list file's directory).
        path_map: prefix replacements for their absolute (Windows) paths, e.g. ``{"H:/SUN360/": "/data/"}``.
        upright_replace: (old, new) substring turning a tilted path into the upright one.
        limit: use only the first ``limit`` lines (their toy list is the first 1,000 test lines).
    """

    MODES = ("regenerate", "precomputed")

    def __init__(
        self,
        list_file: str | Path,
        height: int = 256,
        mode: str = "regenerate",
        root: str | Path | None = None,
        path_map: Mapping[str, str] | None = None,
        upright_replace: Sequence[str] = ("_R512", "_Up512"),
        limit: int | None = None,
        tilts: TiltSampler | None = None,
    ) -> None:
        super().__init__(height, tilts)
        if mode not in self.MODES:
            raise ValueError(f"SplitListPanoramas.mode must be one of {self.MODES}, got {mode!r}")
        self.list_file, self.mode = Path(list_file), mode
        root = Path(root) if root is not None else self.list_file.parent
        old, new = upright_replace
        self.entries: list[tuple[Path, Path, Path, float, float]] = []
        for number, line in enumerate(self.list_file.read_text().splitlines(), start=1):
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            fields = line.split()
            if len(fields) != 4:
                raise ValueError(
                    f"{self.list_file}:{number}: expected 'tilted_path lut_path pitch roll', got {len(fields)} fields"
                )
            try:
                pitch, roll = float(int(fields[2])), float(int(fields[3]))
            except ValueError as error:
                raise ValueError(f"{self.list_file}:{number}: pitch and roll must be integers: {line!r}") from error
            tilted = _map_path(fields[0], root, path_map or {})
            if old not in str(tilted):
                raise ValueError(f"{self.list_file}:{number}: tilted path {fields[0]} does not contain {old!r}")
            upright = Path(str(tilted).replace(old, new))
            self.entries.append((tilted, _map_path(fields[1], root, path_map or {}), upright, pitch, roll))
            if limit is not None and len(self.entries) >= limit:
                break
        if not self.entries:
            raise ValueError(f"{self.list_file}: no samples")

    def __len__(self) -> int:
        return len(self.entries)

    def source(self, index: int) -> str:
        return str(self.entries[index][2])

    def angles(self, index: int) -> tuple[float, float]:
        return self.entries[index][3], self.entries[index][4]

    def load(self, index: int) -> tuple[np.ndarray, int]:
        return load_panorama(self.entries[index][2], self.height), index

    def __getitem__(self, index: int) -> dict:
        item = super().__getitem__(index)
        if self.mode == "precomputed":
            tilted_path, lut_path, _, pitch, roll = self.entries[index]
            item["erp"] = _chw(load_panorama(tilted_path, self.height))
            p, r = official_lut_angles(load_official_lut(lut_path), source=str(lut_path))
            if abs(p - pitch) > 0.5 or abs(r - roll) > 0.5:
                raise PanoramaError(
                    f"{lut_path}: LUT encodes pitch {p:.2f}°, roll {r:.2f}° but {self.list_file} lists "
                    f"{pitch:g}°, {roll:g}°"
                )
            item["lut"] = upright_lut(p, r, self.height, 2 * self.height, dtype=torch.float32)[0]
        return item


__all__ = [
    "FolderPanoramas",
    "MixedPanoramas",
    "PanoramaDataset",
    "SplitListPanoramas",
    "SyntheticPanoramas",
    "read_split",
    "resize_panorama",
]
