"""Start-up: what ``import ifmdh_tf`` and the ``ifmdh`` command load (issue 18).

The import graph is checked, not the clock: each case runs in a fresh interpreter and
reports ``sys.modules``.  ``import ifmdh_tf``, the parser and ``--help`` load none of
the heavy libraries; ``ifmdh steady`` runs the pre-generated code without sympy and
python-control; a name that needs python-control still works, and loads it then.
(benchmarks/bench_startup.py times the same commands.)
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import ifmdh_tf

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("sympy", "control", "scipy.signal", "matplotlib", "pandas")
STEADY = ["steady", "--params", "paper", "--f-s", "27.74", "--T-l", "200", "--json"]


_PROBE = """\
import contextlib, io, json, sys
buf = io.StringIO()
with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
    try:
{code}
    except SystemExit as exc:
        buf.write(f"exit {{exc.code}}")
print(json.dumps({{"heavy": [m for m in {heavy!r} if m in sys.modules], "out": buf.getvalue()}}))
"""


def _loaded(code: str) -> dict:
    """Run ``code`` in a fresh interpreter: which of HEAVY it left in ``sys.modules``
    (``heavy``) and what it printed (``out``, with ``exit N`` if it exited)."""
    probe = _PROBE.format(code=textwrap.indent(code, " " * 8), heavy=HEAVY)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=300, check=True)  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_probe_sees_a_heavy_import():
    assert _loaded("import sympy")["heavy"] == ["sympy"]


def test_import_ifmdh_tf_loads_no_heavy_library():
    assert _loaded("import ifmdh_tf")["heavy"] == []


@pytest.mark.parametrize(
    ("code", "out"),
    [
        ("import ifmdh_tf.cli\nifmdh_tf.cli.build_parser()", ""),
        ("import ifmdh_tf.cli\nifmdh_tf.cli.main(['--help'])", "usage: ifmdh"),
        ("import ifmdh_tf.cli\nifmdh_tf.cli.main(['steady', '--help'])", "usage: ifmdh steady"),
        ("import ifmdh_tf.cli\nifmdh_tf.cli.main(['steady', '--f-s', 'x'])", "exit 2"),
    ],
    ids=["build_parser", "help", "steady-help", "argument-error"],
)
def test_the_parser_loads_no_heavy_library(code, out):
    got = _loaded(code)
    assert got["heavy"] == []
    assert got["out"].startswith(out)


def test_ifmdh_steady_runs_without_sympy_and_control():
    got = _loaded(f"import ifmdh_tf.cli\nifmdh_tf.cli.main({STEADY!r})")
    assert not {"sympy", "control", "scipy.signal", "matplotlib"} & set(got["heavy"])
    doc = json.loads(got["out"])
    assert doc["T_l_Nm"] == 200.0 and doc["n_T_rpm"] > 0


def test_a_name_that_needs_control_loads_it_when_used():
    got = _loaded("import ifmdh_tf\nlin = ifmdh_tf.linearize\nprint(callable(lin))")
    assert "control" in got["heavy"]
    assert got["out"].strip() == "True"


@pytest.mark.parametrize("name", ifmdh_tf.__all__)
def test_every_public_name_resolves(name):
    assert getattr(ifmdh_tf, name) is not None


def test_every_public_name_imports_from_a_fresh_package():
    code = "".join(f"from ifmdh_tf import {n}\nprint({n} is not None)\n" for n in ifmdh_tf.__all__)
    assert _loaded(code)["out"].split() == ["True"] * len(ifmdh_tf.__all__)


def test_dir_lists_the_lazy_names_and_the_submodules():
    listed = dir(ifmdh_tf)
    assert set(ifmdh_tf.__all__) <= set(listed)
    where = {"presets": "parameters.presets", "synthetic": "diagnosis.synthetic",
             "simulation": "simulation", "blocks": "blocks", "numeric": "numeric"}  # fmt: skip
    for name, module in where.items():
        assert name in listed
        assert getattr(ifmdh_tf, name).__name__ == f"ifmdh_tf.{module}"
    assert set(ifmdh_tf._SUBPACKAGES) <= set(listed)


def test_a_missing_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_thing"):
        ifmdh_tf.no_such_thing  # noqa: B018
    assert not hasattr(ifmdh_tf, "__no_such_dunder__")


def test_the_sympy_free_namespace_is_the_one_lambdify_gives():
    """Pre-generated code runs in :func:`ifmdh_tf.numeric.runtime.namespace`; lambdify's own must
    hold the same names bound to the same objects (so the numbers are the same)."""
    from ifmdh_tf.numeric import codegen, runtime

    for vectorised in (False, True):
        ours = runtime.namespace(vectorised)
        theirs = dict(codegen._lambdify([], 0, vectorised).__globals__)
        theirs.pop("__builtins__", None)
        assert set(ours) == set(theirs)
        differ = [k for k, v in theirs.items() if ours[k] is not v and ours[k] != v]
        assert not differ
