"""Every ```bash, ```console and ```python block of README.md and docs/*.md runs as written.

A user pastes them, so the suite does too: each block runs in a fresh
temporary folder that sees the repository's ``tests/``, ``examples/`` and
``benchmarks/`` folders, as a user at the repository root would.  The python
blocks of one file run in order in one interpreter (a later block may use
the names of an earlier one); each bash block runs with ``set -e -o
pipefail``; each ``$ `` command of a console block runs, and must print the
error line shown below it (with status 2) if one is shown.  A block the suite cannot run is
marked in the document itself, on the line before it, with the reason shown
to the reader::

    *Not run by the doc test: it installs packages (CI does that).*
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
NOT_RUN = re.compile(r"^\*Not run by the doc test: (?P<reason>.+)\*$")
FENCE = re.compile(r"^```(?P<lang>[A-Za-z]*)\s*$")
SHARED = ("tests", "examples", "benchmarks", "src")
TIMEOUT = 300  # s per block; the slowest documented command is a reproduction (~20 s)


@dataclass(frozen=True)
class Block:
    path: Path
    line: int  # of the opening fence, 1-based
    lang: str
    code: str
    skip: str | None  # the reason shown in the document, or None

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def blocks(path: Path) -> list[Block]:
    """The fenced blocks of a Markdown file (any language), with their not-run marks."""
    lines = path.read_text(encoding="utf-8").splitlines()
    found, i = [], 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if not match:
            i += 1
            continue
        start = i
        i += 1
        while i < len(lines) and not lines[i].startswith("```"):
            i += 1
        before = [ln for ln in lines[:start] if ln.strip()][-1:] or [""]
        mark = NOT_RUN.match(before[0].strip())
        code = "\n".join(lines[start + 1 : i]) + "\n"
        found.append(
            Block(path, start + 1, match["lang"].lower(), code, mark["reason"] if mark else None)
        )
        i += 1
    return found


ALL = [b for doc in DOCUMENTS for b in blocks(doc)]
RUNNABLE = [b for b in ALL if b.lang in ("bash", "console", "python")]


def console_commands(block: Block) -> list[tuple[str, str | None]]:
    """The ``$ `` commands of a console block, each with the error line shown after it (if any)."""
    commands: list[tuple[str, str | None]] = []
    continued = False
    for line in block.code.splitlines():
        if continued:  # the line after a trailing backslash belongs to the command
            commands[-1] = (commands[-1][0] + "\n" + line, None)
            continued = line.endswith("\\")
        elif line.startswith("$ "):
            commands.append((line[2:], None))
            continued = line.endswith("\\")
        elif commands and " error: " in line and commands[-1][1] is None:
            commands[-1] = (commands[-1][0], line.strip())
    return commands


def _workdir(tmp_path: Path) -> Path:
    for name in SHARED:
        if (ROOT / name).exists():
            (tmp_path / name).symlink_to(ROOT / name, target_is_directory=True)
    return tmp_path


def _run(args: list[str], cwd: Path, where: str, error: str | None = None) -> None:
    """Run a documented command; it must succeed, or fail with the one error line shown."""
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT / "src")}
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT)
    if error is not None:
        assert done.returncode == 2, (
            f"{where}: expected the error shown, got exit {done.returncode}"
        )
        assert done.stderr.strip() == error, f"{where}: the doc shows\n{error}\ngot\n{done.stderr}"
        return
    if done.returncode != 0:
        pytest.fail(
            f"{where} failed (exit {done.returncode}):\n{done.stdout[-3000:]}\n"
            f"{done.stderr[-3000:]}"
        )


@pytest.mark.parametrize(
    "block", [b for b in RUNNABLE if b.lang != "python"], ids=lambda b: b.where
)
def test_shell_block_runs(block, tmp_path):
    if block.skip:
        pytest.skip(block.skip)
    cwd = _workdir(tmp_path)
    if block.lang == "console":  # each command, and the error it is shown to print
        for command, error in console_commands(block):
            _run(["bash", "-o", "pipefail", "-c", command], cwd, f"{block.where}: {command}", error)
    else:
        _run(["bash", "-e", "-o", "pipefail", "-c", block.code], cwd, block.where)


@pytest.mark.parametrize("doc", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_python_blocks_run_in_order(doc, tmp_path):
    runnable = [b for b in blocks(doc) if b.lang == "python" and not b.skip]
    if not runnable:
        pytest.skip("no python block to run")
    # one script, each block announced so a failure names its line
    script = "".join(f"print({b.where!r}, flush=True)\n{b.code}" for b in runnable)
    _run([sys.executable, "-c", script], _workdir(tmp_path), f"python blocks of {doc.name}")


def test_every_block_says_what_it_is():
    # a block without a language is neither run nor checked: only output and trees may be
    for b in ALL:
        if b.lang == "":
            first = b.code.strip().splitlines()[:1] or [""]
            looks_like_code = re.match(r"^(\$ |dynmanip |python |import |from |pip )", first[0])
            assert not looks_like_code, f"{b.where}: a command block needs ```bash or ```python"


def test_a_broken_block_fails(tmp_path):
    broken = Block(ROOT / "README.md", 0, "bash", "dynmanip analyze --q 1,2\n", None)
    with pytest.raises(pytest.fail.Exception, match="exit 2"):
        _run(["bash", "-e", "-o", "pipefail", "-c", broken.code], _workdir(tmp_path), broken.where)


def test_marks_give_a_reason():
    for b in RUNNABLE:
        if b.skip is not None:
            assert len(b.skip) > 10, f"{b.where}: say why the block is not run"


LINK = re.compile(r"\]\((?P<target>[^)#\s]+)(?:#[^)]*)?\)")


@pytest.mark.parametrize("doc", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(doc):
    text = doc.read_text(encoding="utf-8")
    for match in LINK.finditer(text):
        target = match["target"]
        if re.match(r"^[a-z]+:", target):  # http:, https:, mailto:
            continue
        assert (doc.parent / target).exists(), f"{doc.relative_to(ROOT)}: broken link {target}"


MACHINE_PATH = re.compile(r"(?<![\w.])/(?:work|tmp|root|home|check|Users)/")


def test_nothing_that_ships_names_a_path_of_a_machine():
    shipped = [*DOCUMENTS, *(ROOT / "src" / "dynmanip" / "data").rglob("*")]
    shipped += [*(ROOT / "examples").rglob("*")] if (ROOT / "examples").exists() else []
    for path in shipped:
        if path.is_file() and path.suffix in (".md", ".json", ".csv", ".py", ".txt"):
            text = path.read_text(encoding="utf-8", errors="replace")
            found = MACHINE_PATH.search(text)
            assert not found, (
                f"{path.relative_to(ROOT)}: {text[found.start() : found.start() + 60]}"
            )
