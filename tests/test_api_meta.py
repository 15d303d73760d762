"""Meta-tests: every public function is documented, and importing is cheap."""

from __future__ import annotations

import inspect
import subprocess
import sys

import pytest

import dynmanip

PUBLIC = [getattr(dynmanip, name) for name in dynmanip.__all__]


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: getattr(o, "__name__", str(o)))
def test_public_objects_have_docstrings(obj):
    assert inspect.getdoc(obj), f"{obj} has no docstring"


@pytest.mark.parametrize(
    "func",
    [f for f in PUBLIC if inspect.isfunction(f) and inspect.signature(f).parameters],
    ids=lambda f: f.__name__,
)
def test_every_parameter_is_documented(func):
    doc = inspect.getdoc(func) or ""
    if "Parameters" not in doc:
        pytest.fail(f"{func.__name__} has no Parameters section")
    section = doc.split("Parameters", 1)[1]
    for name in inspect.signature(func).parameters:
        assert name in section, f"{func.__name__}: parameter {name!r} is not documented"


def test_import_does_not_load_pinocchio_or_matplotlib():
    code = (
        "import sys, dynmanip; "
        "print('pinocchio' in sys.modules, 'matplotlib.pyplot' in sys.modules, "
        "'scipy.optimize' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "False"]


def test_unknown_keyword_raises_type_error(arm):
    with pytest.raises(TypeError):
        dynmanip.analyze(arm, [0, 0, 0], directon=[1, 0])


def test_only_the_adapter_imports_pinocchio():
    from pathlib import Path

    src = Path(dynmanip.__file__).parent

    def imports_pinocchio(path):
        lines = (ln.strip() for ln in path.read_text().splitlines())
        return any(ln.startswith(("import pinocchio", "from pinocchio")) for ln in lines)

    users = sorted(str(p.relative_to(src)) for p in src.rglob("*.py") if imports_pinocchio(p))
    assert users == ["robot/_models.py"]
