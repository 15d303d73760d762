"""Checks of written reports shared by the tests: links resolve, no machine paths."""

from __future__ import annotations

from pathlib import Path

from dynmanip.report import markdown_links

TEXT_SUFFIXES = {".md", ".json", ".csv", ".svg", ".txt"}


def assert_links_resolve(markdown: Path, root: Path) -> int:
    """Every relative link of ``markdown`` names a file or folder under ``root``;
    every image a file.  Returns the number of images."""
    text = markdown.read_text()
    images = markdown_links(text, images_only=True)
    for target in markdown_links(text):
        assert not target.startswith("/"), (markdown, target)
        if "://" in target or target.startswith("#"):
            continue
        path = (markdown.parent / target).resolve()
        assert path.exists(), (markdown, target)
        assert path.is_relative_to(root.resolve()), (markdown, target)
    for target in images:
        assert (markdown.parent / target).is_file(), (markdown, target)
    return len(images)


def assert_no_machine_paths(folder: Path, *paths: Path) -> None:
    needles = {str(p) for p in paths} | {str(Path.home())}
    needles |= {str(p.resolve()) for p in paths}
    for f in folder.rglob("*"):
        if f.suffix in TEXT_SUFFIXES:
            text = f.read_text(errors="replace")
            for needle in needles:
                assert needle not in text, (f, needle)
