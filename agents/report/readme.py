"""The README's results block: the summary table between :data:`README_MARKERS`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from agents.io import write_if_changed

#: The markers of the README's results block.
README_MARKERS = ("<!-- results:start -->", "<!-- results:end -->")


def update_readme(readme: Path, lines: Sequence[str]) -> bool:
    """Put ``lines`` between the results markers of ``readme``; whether the file changed.

    A file that is missing or lacks either marker is left alone.
    """
    try:
        text = Path(readme).read_text(encoding="utf-8")
    except OSError:
        return False
    start, end = README_MARKERS
    head, found, rest = text.partition(start + "\n")
    _, found_end, tail = rest.partition(end)
    if not found or not found_end:
        return False
    new = head + start + "\n" + "\n".join(lines) + "\n" + end + tail
    return write_if_changed(readme, new)
