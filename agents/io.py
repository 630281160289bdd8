"""Atomic file writes: a temporary file in the target's folder, then ``os.replace``.

A reader never sees a partial file, and a job killed mid-write leaves no result behind.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def atomic_write(path: str | os.PathLike, write: Callable[[Any], None], mode: str = "w") -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then move it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(handle, 0o666 & ~_umask())  # mkstemp makes 0600; give what open() would
        with os.fdopen(handle, mode) as file:
            write(file)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _json_safe(value: Any) -> Any:
    """NaN and infinities as null (strict JSON), numpy scalars and arrays as Python values."""
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if hasattr(value, "tolist"):
        return _json_safe(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_text(data: Any) -> str:
    """``data`` as indented, sorted, strict JSON (NaN -> null), with a final newline."""
    return json.dumps(_json_safe(data), indent=2, sort_keys=True, allow_nan=False) + "\n"


def atomic_write_json(path: str | os.PathLike, data: Any) -> Path:
    """Write ``data`` as :func:`json_text`, atomically."""
    text = json_text(data)
    return atomic_write(path, lambda file: file.write(text))


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write(path, lambda file: file.write(text))


def write_if_changed(path: str | os.PathLike, content: str | bytes) -> bool:
    """Write ``content`` atomically unless ``path`` already holds exactly those bytes.

    Text is written as UTF-8. Returns whether the file was written; a file left alone keeps
    its modification time.
    """
    path = Path(path)
    data = content.encode() if isinstance(content, str) else bytes(content)
    try:
        if path.read_bytes() == data:
            return False
    except OSError:  # missing or unreadable: write it
        pass
    atomic_write(path, lambda file: file.write(data), mode="wb")
    return True


def check_writable(folder: str | os.PathLike) -> Path:
    """Create ``folder`` if needed and prove a file can be written in it; return its path.

    Raises ``OSError`` naming the folder, so a command can refuse before any work is done.
    """
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle, probe = tempfile.mkstemp(dir=folder, prefix=".write-check.", suffix=".tmp")
        os.close(handle)
        os.unlink(probe)
    except OSError as error:
        raise OSError(f"cannot write to {folder.resolve()}: {error.strerror or error}") from error
    return folder.resolve()
