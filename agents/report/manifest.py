"""The figure record: digests of each figure's inputs, and drawing only where they changed.

``<out>/figures/.inputs.json`` records a digest of each figure's inputs (the report package's
code, the library versions and the data or policy files it shows) and of its PNG; a figure
whose inputs and file match the record is not drawn again. The record is local state (git
ignores ``results/figures/.inputs.json``): a checkout without it draws every figure once, and
the same inputs give the same bytes. The figures' data are rounded below what a pixel shows
(:func:`drawn_trajectories`, :func:`_round_relative`), so float noise is no changed input.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import math
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from agents.io import json_text, write_if_changed

#: Decimals (SI units) of the trajectory values the figures draw: 10 µm and 10 µm/s, far below
#: a pixel (about 0.5 mm of a path, 3 mm/s of a speed profile) and far above float noise.
TRAJECTORY_DECIMALS = {"t": 9, "pos": 5, "vel": 5, "target": 5}
#: The figure record in ``<out>/figures/``.
MANIFEST_NAME = ".inputs.json"


def drawn_trajectories(tr: dict[str, np.ndarray], episodes: slice) -> dict[str, np.ndarray]:
    """The arrays of ``tr`` that the figures draw, for ``episodes``, rounded to
    :data:`TRAJECTORY_DECIMALS` (NaN kept, no negative zeros)."""
    return {
        key: np.round(np.asarray(tr[key][episodes], dtype=float), decimals) + 0.0
        for key, decimals in TRAJECTORY_DECIMALS.items()
        if key in tr
    }


def _round_relative(values: Any, digits: int) -> np.ndarray:
    """``values`` rounded to ``digits`` decimals of their largest magnitude (the policies'
    figures: float32 noise of the evaluation stays below the rounding)."""
    values = np.asarray(values, dtype=float)
    finite = np.abs(values[np.isfinite(values)])
    if not finite.size or finite.max() == 0:
        return values + 0.0
    scale = 10.0 ** math.floor(math.log10(finite.max()))
    return np.round(values / scale, digits) * scale + 0.0


def _digest(*parts: Any) -> str:
    """A digest of ``parts``: bytes, text, numpy arrays, ``Path`` (the file's bytes, or its
    absence) and JSON-like nests of them."""
    digest = hashlib.sha256()

    def add(part: Any) -> None:
        if isinstance(part, bytes):
            digest.update(b"b%d:" % len(part) + part)
        elif isinstance(part, np.ndarray):
            digest.update(f"a{part.dtype.str}{part.shape}:".encode())
            digest.update(np.ascontiguousarray(part).tobytes())
        elif isinstance(part, Path):
            add(part.read_bytes() if part.is_file() else "missing file")
        elif isinstance(part, dict):
            digest.update(b"d%d:" % len(part))
            for key in sorted(part, key=str):
                add(str(key))
                add(part[key])
        elif isinstance(part, list | tuple):
            digest.update(b"l%d:" % len(part))
            for item in part:
                add(item)
        else:
            add(json.dumps(part).encode())

    for part in parts:
        add(part)
    return digest.hexdigest()[:16]


def _source_files(*packages: str) -> dict[str, Path]:
    """The ``.py`` files of ``packages``, by path relative to their package's parent."""
    files = {}
    for name in packages:
        spec = importlib.util.find_spec(name)
        for folder in spec.submodule_search_locations or () if spec else ():
            root = Path(folder)
            for path in sorted(root.rglob("*.py")):
                files[str(path.relative_to(root.parent))] = path
    return files


def _folder_files(folder: Path) -> dict[str, Path]:
    """The files under ``folder`` by relative path (empty when it does not exist)."""
    folder = Path(folder)
    if not folder.is_dir():
        return {}
    return {str(p.relative_to(folder)): p for p in sorted(folder.rglob("*")) if p.is_file()}


def _versions(*distributions: str) -> dict[str, str]:
    out = {}
    for name in distributions:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def _file_digest(path: Path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return None


class FigureRecord:
    """The figures of one output folder and the record of their inputs (``.inputs.json``).

    :meth:`make` draws a figure only when the digest of its inputs or the digest of its file
    differs from the record; :attr:`drawn` lists the figures drawn, :attr:`written` the files
    whose bytes changed.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.path = self.folder / MANIFEST_NAME
        try:
            self.entries: dict[str, dict[str, Any]] = json.loads(self.path.read_text())
        except (OSError, ValueError):
            self.entries = {}
        if not isinstance(self.entries, dict):
            self.entries = {}
        self.drawn: list[str] = []
        self.written: list[Path] = []
        # the drawing code: every module of this package
        self._common = [_source_files("agents.report"), _versions("matplotlib", "numpy")]

    def make(self, name: str, inputs: Sequence[Any], draw: Callable[[Path], Path | None]) -> None:
        """Draw ``name`` with ``draw(path)`` unless its inputs and file match the record.

        ``inputs``: everything the figure shows beyond the package's code (see :func:`_digest`);
        ``draw`` may return None (nothing to draw), which is recorded too.
        """
        path = self.folder / name
        digest = _digest(*self._common, *inputs)
        before = _file_digest(path)
        entry = self.entries.get(name) or {}
        if "png" in entry and entry.get("inputs") == digest and entry["png"] in (None, before):
            return  # drawn from these inputs (or nothing to draw), and the file is that drawing
        self.drawn.append(name)
        made = draw(path)
        after = _file_digest(path) if made is not None else None
        if made is not None and after != before:
            self.written.append(path)
        self.entries[name] = {"inputs": digest, "png": after}

    def save(self) -> bool:
        """Write the record where it changed; whether it did."""
        return write_if_changed(self.path, json_text(self.entries))
