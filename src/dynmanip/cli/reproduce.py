"""``dynmanip reproduce``: regenerate the paper's case studies."""

from __future__ import annotations

import argparse

from ._common import OutputDir


def register(sub) -> None:
    from ..studies import case_names

    parser = sub.add_parser(
        "reproduce",
        help="reproduce the paper's case studies (figures, data, report)",
        description=(
            "Write each case study's figures (PNG and SVG, with their data as CSV beside them), "
            "summary.json and a Markdown report comparing with the paper into OUT/<case>/, and "
            "OUT/report.md for all cases run."
        ),
    )
    parser.add_argument(
        "cases",
        nargs="*",
        metavar="CASE",
        help=f"which cases to run (default: all): {', '.join(case_names())}",
    )
    parser.add_argument("--out", default="reproduction", help="output folder (./reproduction)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..studies import reproduce

    out = OutputDir(args.out)  # an unusable --out is refused before any case runs
    with out:  # a failed run removes the folders it made
        results = reproduce(args.cases or None, out.path)
    failed = 0
    for res in results:
        bad = [c for c in res.checks if not c.passed]
        failed += len(bad)
        print(
            f"{res.name}: {len(res.checks) - len(bad)}/{len(res.checks)} checks agree "
            f"with the paper -> {res.out_dir}"
        )
    print(f"report: {results[0].out_dir.parent / 'report.md'}" if results else "nothing run")
    return 0
