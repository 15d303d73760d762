"""The paper's case studies, each one module with ``run(out_dir) -> StudyResult``.

``reproduce()`` runs the chosen cases into ``OUT/<case>/`` and writes
``OUT/report.md`` (all sections) and ``OUT/summary.json`` (all summaries).
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from pathlib import Path

from ..report import StudyResult, write_json

__all__ = ["CASES", "case_names", "reproduce"]

# case name -> module in this package; the order is the order of the report.
CASES = {
    "case-a": "case_a",
    "case-b": "case_b",
    "case-c": "case_c",
    "velocity-map": "velocity",  # beyond the paper; keep after the paper's cases
}


def case_names() -> list[str]:
    """Names of the reproducible cases."""
    return list(CASES)


def reproduce(
    cases: Sequence[str] | None = None, out: str | Path = "reproduction"
) -> list[StudyResult]:
    """Run case studies and write their outputs and a combined report.

    Parameters
    ----------
    cases : sequence of str, optional
        Case names (see :func:`case_names`); all by default.
    out : path-like
        Output folder, created if needed.

    Returns
    -------
    list of StudyResult
    """
    names = case_names() if not cases else list(cases)
    unknown = [c for c in names if c not in CASES]
    if unknown:
        raise ValueError(f"unknown case {unknown[0]!r}; known cases: {', '.join(CASES)}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for name in names:
        module = importlib.import_module(f"{__name__}.{CASES[name]}")
        case_dir = out / name
        case_dir.mkdir(parents=True, exist_ok=True)
        results.append(module.run(case_dir))
    sections = [
        '# dynmanip reproduction of Rosenstein & Grupen, "Velocity-Dependent Dynamic '
        'Manipulability"',
        "",
        "Each section lists the paper's printed values and claims beside ours, with the "
        "tolerance we require, and says where and why they differ.  Figures are in each "
        "case's folder with their data (CSV) beside them.",
        "",
    ]
    for res in results:
        sections.append(res.report.rstrip() + "\n")
    (out / "report.md").write_text("\n".join(sections))
    write_json(out / "summary.json", {r.name: r.summary for r in results})
    return results
