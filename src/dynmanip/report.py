"""Writing what a study found: figures with their data, checks against the paper, Markdown.

A :class:`Check` records one claim of the paper: the paper's value, ours,
the tolerance and whether they agree.  Figures are always saved as PNG and
SVG with a CSV of the plotted data beside them, so every number in a figure
can be checked.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "Check",
    "StudyResult",
    "save_figure",
    "write_csv",
    "write_json",
    "checks_table",
    "to_jsonable",
    "markdown_links",
    "relink",
    "portable_command",
]


@dataclass
class Check:
    """One reproduced claim.

    Attributes
    ----------
    claim : str
        What the paper says, in a few words.
    paper : str
        The paper's value as printed (or its words).
    ours : str
        Our value, formatted.
    tolerance : str
        The agreement we require, e.g. "0.0005 (printed rounding)".
    passed : bool
        Whether ours agrees with the paper within the tolerance.
    note : str
        Why they differ, where they do.
    reason : str
        The same in one line, for the summary at the top of the report
        (set where ``passed`` is False).
    """

    claim: str
    paper: str
    ours: str
    tolerance: str
    passed: bool
    note: str = ""
    reason: str = ""


@dataclass
class StudyResult:
    """What one case study wrote and found."""

    name: str
    title: str
    out_dir: Path
    summary: dict[str, Any]
    report: str
    checks: list[Check] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def to_jsonable(obj: Any) -> Any:
    """Convert numpy types and arrays to JSON-compatible Python; NaN/inf become None."""
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, Check):
        return to_jsonable(asdict(obj))
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_json(path: Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON; returns the path."""
    path = Path(path)
    path.write_text(json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n")
    return path


def write_csv(path: Path, columns: Mapping[str, Sequence[float]]) -> Path:
    """Write equal-length columns to a CSV file with a header row; returns the path."""
    path = Path(path)
    names = list(columns)
    data = [np.asarray(columns[n]) for n in names]
    lengths = {len(d) for d in data}
    if len(lengths) > 1:
        raise ValueError(
            f"columns have different lengths: { {n: len(d) for n, d in zip(names, data)} }"
        )
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        for row in zip(*data):
            writer.writerow([_cell(v) for v in row])
    return path


def _cell(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v)) if math.isfinite(v) else ""
    return str(v)


def save_figure(fig, stem: Path) -> list[Path]:
    """Save ``fig`` as ``stem.png`` and ``stem.svg`` and close it; returns both paths."""
    import matplotlib.pyplot as plt

    stem = Path(stem)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    # No date in the SVG: the same run writes the same file.
    fig.savefig(paths[1], bbox_inches="tight", metadata={"Date": None})
    plt.close(fig)
    return paths


_LINK = re.compile(r"(!?\[[^\]]*\])\(([^)\s]+)\)")


def _is_relative(target: str) -> bool:
    return not (
        target.startswith(("/", "#", "\\")) or re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:", target)
    )


def markdown_links(text: str, *, images_only: bool = False) -> list[str]:
    """Targets of the Markdown links (``[..](target)``) and images (``![..](target)``)."""
    return [m.group(2) for m in _LINK.finditer(text) if not images_only or m.group(1)[0] == "!"]


def relink(text: str, prefix: str) -> str:
    """Markdown with ``prefix`` put before every relative link and image target.

    A case's section links its files relative to its own folder
    (``figure1.png``); the combined report one folder up needs
    ``case-a/figure1.png``.  Absolute paths, anchors and URLs are left alone.
    """

    def sub(m: re.Match) -> str:
        target = m.group(2)
        return f"{m.group(1)}({prefix}{target})" if _is_relative(target) else m.group(0)

    return _LINK.sub(sub, text)


def portable_command(command: str) -> str:
    """A recorded command line without the recording machine's folders.

    Absolute paths become their last component (``--out <absolute>/seed3`` ->
    ``--out seed3``): the report says what was run, not where.
    """
    return " ".join(
        Path(tok).name if tok.startswith(("/", "~")) and len(tok) > 1 else tok
        for tok in command.split()
    )


def _md(text: str) -> str:
    # A bare "|" (as in |x_vel|) would end a Markdown table cell.
    return str(text).replace("|", "\\|")


def checks_table(checks: Sequence[Check]) -> str:
    """A Markdown table of checks: claim, paper, ours, tolerance, agrees."""
    lines = [
        "| quantity / claim | paper | ours | tolerance | agrees |",
        "|---|---|---|---|---|",
    ]
    for c in checks:
        mark = "yes" if c.passed else "**no**"
        cells = [_md(c.claim), _md(c.paper), _md(c.ours), _md(c.tolerance), mark]
        lines.append("| " + " | ".join(cells) + " |")
    notes = [f"- *{c.claim}*: {c.note}" for c in checks if c.note]
    if notes:
        lines.append("")
        lines.extend(notes)
    return "\n".join(lines)
