"""Every code block of the documentation site's pages runs as printed (support.code_blocks), and every page is in the site."""

from __future__ import annotations

import pytest

from support import ROOT
from support.code_blocks import LANGUAGES, blocks, run_block

DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.md"))


@pytest.fixture
def registry_kept():
    """A page may register an estimator (docs/estimators.md does): the registry is put back as it was."""
    from rovo.observers import REGISTRY

    kept = dict(REGISTRY)
    yield
    REGISTRY.clear()
    REGISTRY.update(kept)


def test_every_page_is_in_the_sites_navigation():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    assert PAGES and all(f" {page.name}" in nav for page in PAGES), [p.name for p in PAGES if f" {p.name}" not in nav]


def test_the_pages_hold_only_blocks_that_run_or_are_shown():
    found = [(page.name, b.line, b.language) for page in PAGES for b in blocks(page.read_text(encoding="utf-8"))]
    assert sum(language != "text" for _, _, language in found) >= 8
    assert [f for f in found if f[2] not in LANGUAGES] == []


@pytest.mark.slow  # the pages' commands start rovo (the getting-started page: about 15 s)
@pytest.mark.parametrize("page", [p for p in PAGES if any(b.language != "text" for b in blocks(p.read_text(encoding="utf-8")))],
                         ids=lambda p: p.stem)
def test_the_code_blocks_of_a_page_run_as_printed(page, tmp_path, registry_kept):
    pytest.importorskip("rosbags")
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    for block in blocks(page.read_text(encoding="utf-8")):
        run_block(block, page, tmp_path)


def test_a_failing_block_is_reported_with_its_page_and_line(tmp_path):
    from support.code_blocks import Block

    with pytest.raises(AssertionError, match=r"page.md, line 7: exit code 3"):
        run_block(Block("bash", "exit 3\n", 7), DOCS / "page.md", tmp_path)
    with pytest.raises(AssertionError, match="page.md, line 2"):
        run_block(Block("python", ">>> 1 + 1\n3\n", 2), DOCS / "page.md", tmp_path)
