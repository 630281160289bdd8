"""Every citation of a project page resolves: ``docs/<page>.md`` exists, and its ``#anchor``
names a heading of that page.

Citations are collected from the source, asset, configuration and documentation files of the
checkout (``docs/<page>.md#<anchor>`` written anywhere, and markdown links ``](#anchor)`` or
``](<page>.md#anchor)`` inside the markdown pages). Anchors are GitHub's: the heading's text
lowercased, punctuation other than ``-`` and ``_`` dropped, spaces turned into hyphens, and
``-1``, ``-2``, ... appended to repeats.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SUFFIXES = {".py", ".md", ".xml", ".yml", ".yaml", ".toml", ".cfg", ".txt", ".in"}
SKIP_DIRS = {".git", ".venv", "venv", "__pycache__", "build", "dist", "runs", "node_modules"}

CITATION = re.compile(r"\bdocs/([\w.-]+?\.md)(?:#([\w-]+))?")
MARKDOWN_LINK = re.compile(r"\]\(([^()\s]*?\.md)?#([^()\s]+)\)")
FENCE = re.compile(r"^\s*(```|~~~)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


def slug(heading: str) -> str:
    """GitHub's anchor of a heading's text."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link reads as its text
    text = re.sub(r"[^\w\- ]", "", text.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """The anchors of a markdown page's headings (fenced code blocks have none)."""
    found, seen, fenced = set(), {}, False
    for line in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        match = None if fenced else HEADING.match(line)
        if match:
            base = slug(match.group(2))
            count = seen.get(base, 0)
            seen[base] = count + 1
            found.add(base if count == 0 else f"{base}-{count}")
    return found


def project_files(root: Path = ROOT):
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.endswith(".egg-info"))
        for name in sorted(files):
            path = Path(folder) / name
            if path.suffix in SUFFIXES or name == "Makefile":
                yield path


def citations(root: Path = ROOT) -> list[tuple[str, Path, str | None]]:
    """(where, cited page, anchor or None) for every citation of a page in the checkout."""
    found = []
    for path in project_files(root):
        text = path.read_text(encoding="utf-8", errors="replace")
        where = str(path.relative_to(root))
        for number, line in enumerate(text.splitlines(), 1):
            for match in CITATION.finditer(line):
                found.append((f"{where}:{number}", root / "docs" / match.group(1), match.group(2)))
            if path.suffix == ".md":
                for match in MARKDOWN_LINK.finditer(line):
                    page = path if match.group(1) is None else path.parent / match.group(1)
                    found.append((f"{where}:{number}", page, match.group(2)))
    return found


def dead_links(root: Path = ROOT) -> list[str]:
    dead, cache = [], {}
    for where, page, anchor in citations(root):
        if not page.is_file():
            dead.append(f"{where}: {page.relative_to(root)} does not exist")
            continue
        if anchor is None:
            continue
        if page not in cache:
            cache[page] = anchors(page)
        if anchor not in cache[page]:
            dead.append(f"{where}: no heading of {page.relative_to(root)} has #{anchor}")
    return dead


@pytest.mark.parametrize(
    "heading, anchor",
    [
        ("The cost 720 A^2/D^5", "the-cost-720-a2d5"),
        ("J* is a lower bound", "j-is-a-lower-bound"),
        ("Hogan's example", "hogans-example"),
        ("The Hoff-Arbib feedback law", "the-hoff-arbib-feedback-law"),
        ("`ArmReach-v0` and its stage 1", "armreach-v0-and-its-stage-1"),
        ("Hyperparameters: `hyperparams/ppo.yml`", "hyperparameters-hyperparamsppoyml"),
        ("Arm: `ArmReach-v0` and the variants", "arm-armreach-v0-and-the-variants"),
    ],
)
def test_slug_is_githubs(heading, anchor):
    assert slug(heading) == anchor


def test_headings_in_code_blocks_and_repeats(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# Title\n\n## Rewards\n\n```\n# not a heading\n```\n\n## Rewards\n")
    assert anchors(page) == {"title", "rewards", "rewards-1"}


def test_a_dead_link_is_found(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "page.md").write_text("# Page\n\n## Known\n\nSee [known](#known).\n")
    ref = "docs" + "/"  # spelt in two parts so that this file cites no page itself
    (tmp_path / "module.py").write_text(
        f'"""{ref}page.md#known, {ref}page.md#unknown, {ref}other.md."""\n'
    )
    dead = dead_links(tmp_path)
    assert len(dead) == 2
    assert f"module.py:1: no heading of {ref}page.md has #unknown" in dead
    assert f"module.py:1: {ref}other.md does not exist" in dead


def test_every_cited_docs_heading_exists():
    assert citations(), "no citation of docs/ found: the scan is broken"
    assert dead_links() == []
