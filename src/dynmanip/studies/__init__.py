"""The paper's case studies, each one module with ``run(out_dir) -> StudyResult``.

``reproduce()`` runs the chosen cases into ``OUT/<case>/`` -- each writes its
figures, their data, ``summary.json`` and its own ``report.md`` there -- and
then :func:`write_index` rebuilds ``OUT/report.md`` and ``OUT/summary.json``
from every case folder present in ``OUT``.  Running the cases one at a time
into the same folder therefore accumulates: the index covers all of them.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable, Sequence
from pathlib import Path

from ..report import StudyResult, relink, write_json

__all__ = ["CASES", "REPORT_TITLE", "case_names", "present_cases", "reproduce", "write_index"]

# case name -> module in this package; the order is the order of the report.
CASES = {
    "case-a": "case_a",
    "case-b": "case_b",
    "case-c": "case_c",
    "velocity-map": "velocity",  # beyond the paper; keep after the paper's cases
}

REPORT_TITLE = (
    '# dynmanip reproduction of Rosenstein & Grupen, "Velocity-Dependent Dynamic Manipulability"'
)


def case_names() -> list[str]:
    """Names of the reproducible cases."""
    return list(CASES)


def reproduce(
    cases: Sequence[str] | None = None,
    out: str | Path = "reproduction",
    *,
    progress: Callable[[str], object] | None = None,
) -> list[StudyResult]:
    """Run case studies and write their outputs and the combined report.

    Parameters
    ----------
    cases : sequence of str, optional
        Case names (see :func:`case_names`); all by default.
    out : path-like
        Output folder, created if needed.  Cases already in it from an
        earlier run stay, and the combined report covers them too.
    progress : callable, optional
        Called with each case's name when it starts (e.g. to advance a bar).

    Returns
    -------
    list of StudyResult
        The cases run now.
    """
    names = case_names() if not cases else list(dict.fromkeys(cases))
    unknown = [c for c in names if c not in CASES]
    if unknown:
        raise ValueError(f"unknown case {unknown[0]!r}; known cases: {', '.join(CASES)}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for name in names:
        if progress is not None:
            progress(name)
        module = importlib.import_module(f"{__name__}.{CASES[name]}")
        case_dir = out / name
        case_dir.mkdir(parents=True, exist_ok=True)
        results.append(module.run(case_dir))
    write_index(out)
    return results


def present_cases(out: str | Path) -> list[str]:
    """The cases whose outputs (``report.md`` and ``summary.json``) are in ``out``, in order."""
    out = Path(out)
    return [
        c
        for c in CASES
        if (out / c / "report.md").is_file() and (out / c / "summary.json").is_file()
    ]


def _title(section: str, name: str) -> str:
    for line in section.splitlines():
        if line.startswith("## "):
            return line[3:].strip()
    return name


def _cell(text) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _one_line(check: dict) -> str:
    """A disagreement's reason in one line: its ``reason``, else its note's first sentence."""
    if check.get("reason"):
        return check["reason"]
    note = " ".join(str(check.get("note", "")).split())
    return note.split(".  ")[0].rstrip(".") + "." if note else "no reason recorded."


def _summary(path: Path) -> dict:
    """A case's summary.json, written by an earlier run into the same folder; checked."""
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:  # JSONDecodeError is a ValueError
        raise ValueError(
            f"{path} is not a case summary (not JSON: {exc}); rerun that case"
        ) from None
    checks = summary.get("checks", []) if isinstance(summary, dict) else None
    if not isinstance(checks, list) or not all(isinstance(k, dict) for k in checks):
        raise ValueError(f"{path} is not a case summary (no list of checks); rerun that case")
    return summary


def write_index(out: str | Path) -> list[str]:
    """Write ``OUT/report.md`` and ``OUT/summary.json`` for every case present in ``OUT``.

    The report starts with the cases in the folder, a table of every check
    against the paper and the list of disagreements with a one-line reason
    each; the cases' own sections follow, their links rewritten to work from
    ``OUT``.  Only relative paths are written.

    Returns
    -------
    list of str
        The cases covered.
    """
    out = Path(out)
    present = present_cases(out)
    sections = {c: (out / c / "report.md").read_text() for c in present}
    summaries = {c: _summary(out / c / "summary.json") for c in present}
    lines = [
        REPORT_TITLE,
        "",
        "Each section below lists the paper's printed values and claims beside ours, with the "
        "tolerance we require, and says where and why they differ.  Every case has its own "
        "folder with its figures (PNG and SVG), the data of every figure (CSV or JSON) beside "
        "it, `summary.json` and its own `report.md`.  Running one case again "
        "(`dynmanip reproduce CASE --out DIR`) replaces that case and keeps the others; this "
        "page covers every case in the folder.",
        "",
        "## Contents",
        "",
        "| case | section | checks that agree with the paper | folder |",
        "|---|---|---|---|",
    ]
    rows, disagreements = [], []
    for c in present:
        checks = summaries[c].get("checks", [])
        agree = sum(bool(k.get("passed")) for k in checks)
        title = _title(sections[c], c)
        lines.append(
            f"| {c} | [{_cell(title)}]({c}/report.md) | {agree} of {len(checks)} | [`{c}/`]({c}/) |"
        )
        for k in checks:
            mark = "yes" if k.get("passed") else "**no**"
            rows.append(f"| {c} | {_cell(k.get('claim', ''))} | {mark} |")
            if not k.get("passed"):
                disagreements.append(f"- **{c}**, *{_cell(k.get('claim', ''))}*: {_one_line(k)}")
    missing = [c for c in CASES if c not in present]
    if missing:
        lines += [
            "",
            "Not in this folder: "
            + ", ".join(f"{c} (`dynmanip reproduce {c} --out DIR`)" for c in missing)
            + ".",
        ]
    total = len(rows)
    lines += [
        "",
        "## Summary of the checks",
        "",
        f"{total - len(disagreements)} of {total} checks agree with the paper.",
        "",
        "### Where we disagree with the paper",
        "",
        *(disagreements or ["- nowhere."]),
        "",
        "### Every check",
        "",
        "| case | quantity / claim | agrees |",
        "|---|---|---|",
        *rows,
        "",
    ]
    for c in present:
        lines += ["---", "", relink(sections[c].rstrip(), f"{c}/"), ""]
    (out / "report.md").write_text("\n".join(lines))
    write_json(out / "summary.json", summaries)
    return present
