"""The combined reproduction report: it accumulates cases, its links work, it names no machine.

``dynmanip reproduce CASE --out DIR`` run case by case must leave one ``DIR/report.md``
covering every case in DIR, whose every image and link resolves inside DIR, with a
summary of every check and of the disagreements at the top, and no absolute path of
the machine that wrote it in any text file.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from _links import assert_links_resolve, assert_no_machine_paths
from dynmanip.cli import main
from dynmanip.report import Check, portable_command, relink, write_json
from dynmanip.studies import REPORT_TITLE, case_names, present_cases, write_index


def _fake_case(out: Path, name: str, checks: list[Check], body: str = "") -> None:
    d = out / name
    d.mkdir(parents=True)
    (d / "figure.png").write_bytes(b"\x89PNG")
    (d / "report.md").write_text(f"## Section of {name}\n\n![a figure](figure.png)\n{body}")
    write_json(d / "summary.json", {"value": 1.5, "checks": checks})


def test_index_lists_every_case_present_and_summarises_checks(tmp_path):
    _fake_case(
        tmp_path,
        "case-a",
        [
            Check("M", "1", "1", "0", True),
            Check("G", "2", "3", "0", False, note="Long.  Very long.", reason="g is 9.82"),
        ],
    )
    _fake_case(tmp_path, "velocity-map", [Check("beta", "1.28", "1.2832", "0.005", True)])
    (tmp_path / "case-b").mkdir()  # a folder without outputs is not a case present
    assert present_cases(tmp_path) == ["case-a", "velocity-map"]
    assert write_index(tmp_path) == ["case-a", "velocity-map"]
    text = (tmp_path / "report.md").read_text()
    assert text.startswith(REPORT_TITLE)
    contents, rest = text.split("## Summary of the checks")
    assert "[Section of case-a](case-a/report.md)" in contents and "1 of 2" in contents
    assert "[Section of velocity-map](velocity-map/report.md)" in contents
    assert "Not in this folder: case-b" in contents and "case-c" in contents
    head = rest.split("\n---\n")[0]
    assert "2 of 3 checks agree" in head
    assert "- **case-a**, *G*: g is 9.82" in head  # the one-line reason, not the note
    assert head.count("| **no** |") == 1 and head.count("| yes |") == 2
    assert "![a figure](case-a/figure.png)" in text
    assert assert_links_resolve(tmp_path / "report.md", tmp_path) == 2
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary) == ["case-a", "velocity-map"] and summary["case-a"]["value"] == 1.5


def test_a_disagreement_without_reason_falls_back_to_its_notes_first_sentence(tmp_path):
    _fake_case(tmp_path, "case-c", [Check("kick", "up", "diagonal", "30 deg", False,
                                          note="It is diagonal.  More detail here.")])  # fmt: skip
    write_index(tmp_path)
    assert "- **case-c**, *kick*: It is diagonal." in (tmp_path / "report.md").read_text()


def test_relink_prefixes_relative_targets_only():
    text = "![f](fig.png) [r](report.md) [w](https://x.org/a.png) [h](#top) ![abs](/x.png)"
    assert relink(text, "case-a/") == (
        "![f](case-a/fig.png) [r](case-a/report.md) [w](https://x.org/a.png) [h](#top) "
        "![abs](/x.png)"
    )


def test_portable_command_drops_the_machines_folders():
    cmd = "dynmanip lift --payload 6.5 --seed 3 --out /work/scratch/seed3 --budget 4000"
    assert portable_command(cmd) == "dynmanip lift --payload 6.5 --seed 3 --out seed3 --budget 4000"


@pytest.fixture(scope="module")
def accumulated(tmp_path_factory):
    """``dynmanip reproduce case-a --out R && dynmanip reproduce case-b --out R``."""
    out = tmp_path_factory.mktemp("reproduction") / "R"
    assert main(["reproduce", "case-a", "--out", str(out)]) == 0
    first = (out / "report.md").read_text()
    assert main(["reproduce", "case-b", "--out", str(out)]) == 0
    return out, first


def test_running_cases_one_at_a_time_accumulates(accumulated):
    out, first = accumulated
    assert "Case study A" in first and "Case study B" not in first
    text = (out / "report.md").read_text()
    assert "Case study A" in text and "Case study B" in text
    assert text.index("## Case study A") < text.index("## Case study B")
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == ["case-a", "case-b"]
    own = json.loads((out / "case-a" / "summary.json").read_text())
    assert summary["case-a"] == own  # the same numbers, read back
    assert {"case-c", "velocity-map"} <= set(case_names())
    assert "Not in this folder: case-c" in text


def test_summary_at_the_top_lists_every_check_and_the_disagreements(accumulated):
    out, _ = accumulated
    text = (out / "report.md").read_text()
    top = text.split("\n---\n")[0]
    summary = json.loads((out / "summary.json").read_text())
    checks = [(c, k) for c in summary for k in summary[c]["checks"]]
    for case, k in checks:
        assert f"| {case} | {k['claim'].replace('|', chr(92) + '|')} |" in top, k["claim"]
    failed = [(c, k) for c, k in checks if not k["passed"]]
    assert {k["claim"] for _, k in failed} == {"G", "x_grav"}
    disagreements = top.split("### Where we disagree with the paper")[1].split("###")[0]
    bullets = [ln for ln in disagreements.splitlines() if ln.startswith("- ")]
    assert len(bullets) == len(failed)
    assert all("9.8" in b and len(b) < 240 for b in bullets)


def test_every_figure_is_embedded_and_every_link_resolves(accumulated):
    out, _ = accumulated
    images = assert_links_resolve(out / "report.md", out)
    assert images == 4  # figures 1-4
    for case in ("case-a", "case-b"):
        assert assert_links_resolve(out / case / "report.md", out) == 2
        for png in (out / case).glob("*.png"):
            assert f"]({case}/{png.name})" in (out / "report.md").read_text(), png


def test_nothing_written_names_the_machine(accumulated):
    out, _ = accumulated
    assert_no_machine_paths(out, out, out.parent)
