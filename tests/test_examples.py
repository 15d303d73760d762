"""The gallery's scripts: each runs, writes one small PNG, and the gallery shows it."""

from __future__ import annotations

import re
import runpy
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
GALLERY = ROOT / "docs" / "gallery.md"
MAX_BYTES = 160_000


def test_there_are_examples():
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_writes_one_small_png(script, tmp_path, monkeypatch):
    from PIL import Image

    out = tmp_path / f"{script.stem}.png"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [str(script), str(out)])
    runpy.run_path(str(script), run_name="__main__")
    plt.close("all")
    assert [p.name for p in tmp_path.iterdir()] == [out.name]
    assert out.stat().st_size <= MAX_BYTES
    with Image.open(out) as im:
        assert 500 <= im.width <= 1200  # readable at a 1,000 px page width


def test_gallery_shows_every_example_with_its_command_and_image():
    text = GALLERY.read_text()
    for script in EXAMPLES:
        assert f"`python examples/{script.name}`" in text, script.name
        assert f"](images/{script.stem}.png)" in text, script.name
    for target in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        image = GALLERY.parent / target
        assert image.is_file() and image.stat().st_size <= MAX_BYTES, target
