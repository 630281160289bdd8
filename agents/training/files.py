"""How a run folder's files are written and read: its JSON, its curve, atomic writes.

Every file goes through :func:`agents.io.atomic_write` (a temporary file beside it, then
``os.replace``), so a run stopped at any moment leaves only complete files. The run folder's
JSON files (``training.json``, ``evaluation.json``, ``imitation.json``) keep the keys in the
order they are built and write numpy values as Python numbers (:func:`json_text`), unlike
the benchmark's results (``agents.io.json_text``: sorted keys, strict JSON).
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from agents.io import atomic_write

#: The columns of ``curve.csv``: the periodic evaluation's medians (success, return: means).
CURVE_COLUMNS = (
    "steps",
    "jerk_ratio",
    "endpoint_error",
    "success",
    "return",
    "endpoint_error_rel",
    "terminal_speed_rel",
    "peak_speed_ratio",
    "wall_time",
)


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (its folder is created if needed)."""
    atomic_write(path, lambda file: file.write(data), mode="wb")


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` as UTF-8, atomically."""
    write_bytes(path, text.encode("utf-8"))


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def json_text(value: Any) -> str:
    """``value`` as a run folder's JSON: indented, keys in their order, numpy as numbers."""
    return json.dumps(value, indent=2, sort_keys=False, default=_jsonable) + "\n"


def write_json(path: str | os.PathLike, value: Any) -> None:
    """Write ``value`` as :func:`json_text`, atomically."""
    write_text(path, json_text(value))


def read_json(path: Path) -> dict[str, Any]:
    """A JSON object of the run folder; ``{}`` if the file is missing, ValueError if corrupt."""
    if not path.exists():
        return {}
    try:
        value = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise ValueError(f"corrupt {path}: {error}") from None
    if not isinstance(value, dict):
        raise ValueError(f"corrupt {path}: not a JSON object")
    return value


def read_curve(path: str | os.PathLike) -> list[dict[str, str]]:
    """The rows of a ``curve.csv`` (text values); ``[]`` if there is none."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def append_curve(path: Path, row: Mapping[str, Any]) -> None:
    """Add ``row`` to the curve at ``path``, dropping the rows at or after its step count
    (those of an interrupted process that a resumed run repeats); numbers to 6 digits."""
    rows = read_curve(path)
    rows = [r for r in rows if int(float(r["steps"])) < int(row["steps"])]
    rows.append({key: row.get(key, "") for key in CURVE_COLUMNS})
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CURVE_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow(
            {k: (f"{float(v):.6g}" if k != "steps" and v != "" else v) for k, v in r.items()}
        )
    write_text(path, buffer.getvalue())
