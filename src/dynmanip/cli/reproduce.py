"""``dynmanip reproduce``: regenerate the paper's case studies."""

from __future__ import annotations

import argparse

from ._common import OutputDir, add_quiet_argument, progress_bar


def register(sub) -> None:
    from ..studies import case_names

    parser = sub.add_parser(
        "reproduce",
        help="reproduce the paper's case studies (figures, data, report)",
        description=(
            "Write each case study's figures (PNG and SVG, with their data as CSV or JSON beside "
            "them), summary.json and a Markdown report comparing with the paper into OUT/<case>/, "
            "and OUT/report.md and OUT/summary.json for every case in OUT: running cases one at a "
            "time into the same OUT accumulates them."
        ),
    )
    parser.add_argument(
        "cases",
        nargs="*",
        metavar="CASE",
        help=f"which cases to run (default: all): {', '.join(case_names())}",
    )
    parser.add_argument("--out", default="reproduction", help="output folder (./reproduction)")
    add_quiet_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..studies import case_names, present_cases, reproduce

    out = OutputDir(args.out)  # an unusable --out is refused before any case runs
    cases = list(dict.fromkeys(args.cases)) if args.cases else case_names()
    with out, progress_bar(args, total=len(cases), unit="case", desc="reproduce") as bar:
        started: list[str] = []

        def advance(name: str) -> None:  # a case starts: the one before it is done
            bar.update(len(started) > 0)
            started.append(name)
            bar.set_postfix_str(name)

        results = reproduce(args.cases or None, out.path, progress=advance)
        bar.update(1)
    for res in results:
        bad = [c for c in res.checks if not c.passed]
        print(
            f"{res.name}: {len(res.checks) - len(bad)}/{len(res.checks)} checks agree "
            f"with the paper -> {res.out_dir}"
        )
    print(f"report: {out.path / 'report.md'} (covers {', '.join(present_cases(out.path))})")
    return 0
