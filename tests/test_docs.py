"""The README and docs/: every relative link and picture exists, and the README's first two
code blocks are the two commands CI runs."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", REPO / "CONTRIBUTING.md", *sorted((REPO / "docs").rglob("*.md"))]
LINK = re.compile(r"\]\(([^)#\s]+)[^)]*\)|<img src=\"([^\"]+)\"")


def relative_links(page: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    found = [a or b for a, b in LINK.findall(text)]
    return [t for t in found if not re.match(r"[a-z]+:", t)]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_and_picture_exists(page):
    links = relative_links(page)
    missing = [t for t in links if not (page.parent / t).exists()]
    assert missing == []


def test_readme_opens_on_a_picture_and_its_first_code_blocks_are_the_two_commands():
    text = (REPO / "README.md").read_text()
    first = relative_links(REPO / "README.md")[0]
    assert first.startswith("docs/images/") and first.endswith(".png")
    assert re.findall(r"```[^\n]*\n(.*?)```", text, flags=re.S)[:2] == ["make run\n", "make test\n"]


def test_the_pictures_stay_small():
    sizes = [p.stat().st_size for p in (REPO / "docs" / "images").glob("*.png")]
    assert len(sizes) >= 8 and sum(sizes) < 1.5e6


def test_the_link_finder_sees_links_and_pictures(tmp_path):
    page = tmp_path / "p.md"
    page.write_text('[a](x.md) [b](https://e.org) [c](y.md#s) <img src="i.png" width="9">\n```\n[d](no.md)\n```\n')
    assert relative_links(page) == ["x.md", "y.md", "i.png"]
