"""The repository cites no file outside itself: its conventions are in docs/CONVENTIONS.md, and
every relative Markdown link in README.md and docs/ points at a file that exists in the repository."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _tracked_text_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [ROOT / p for p in out.split() if p.endswith((".py", ".md", ".toml", ".txt", ".cfg")) or p == "Makefile"]


def test_nothing_cites_the_design_note_outside_the_repository() -> None:
    this = Path(__file__).resolve()
    offenders = [
        str(p.relative_to(ROOT))
        for p in _tracked_text_files()
        if p.resolve() != this and p.is_file() and re.search(r"DESIGN\.md|\.\./shared/", p.read_text(encoding="utf-8", errors="replace"))
    ]
    assert not offenders, f"files citing a document outside the repository: {offenders}"


def test_markdown_links_point_inside_the_repository() -> None:
    broken = []
    for md in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#\s]+)\)", md.read_text(encoding="utf-8")):
            if "://" in target:
                continue
            path = (md.parent / target).resolve()
            if not path.exists() or ROOT not in path.parents:
                broken.append(f"{md.relative_to(ROOT)} -> {target}")
    assert not broken, broken
