"""A first run compiles numba's kernels and says so in one stderr line; a later run loads them
from numba's cache and says nothing. The cache is a real empty one: NUMBA_CACHE_DIR set to a
fresh folder for the subprocesses."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from clirun import run_cli
from paths import sample

from wearpost.terminal import COMPILING


@pytest.mark.slow
def test_an_empty_numba_cache_says_it_compiles_once(tmp_path):
    frd = sample("basis/basis.frd")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    cold = run_cli("run", frd, "-o", tmp_path / "cold", "-q", env=env, compile_notice=True)
    warm = run_cli("run", frd, "-o", tmp_path / "warm", "-q", env=env, compile_notice=True)
    assert cold.returncode == 0, cold.stderr
    assert warm.returncode == 0, warm.stderr
    assert any((tmp_path / "numba").iterdir())  # the kernels went to that cache
    assert COMPILING not in warm.stderr
    assert cold.stderr.splitlines() == [COMPILING, *warm.stderr.splitlines()]


#: in a fresh process: ``run_case`` of argv[1] into argv[2], then stdout the numba functions of
#: wearpost that hold a compiled or cached signature, with how many: {name: signatures}
_SIGNATURES = """import json, sys
from pathlib import Path
from numba.core.dispatcher import Dispatcher
from wearpost.case import run_case
run_case(Path(sys.argv[1]), Path(sys.argv[2]))
print(json.dumps({
    f"{v.py_func.__module__}.{v.__name__}": len(v.overloads)
    for m in list(sys.modules.values()) if m is not None and m.__name__.startswith("wearpost")
    for v in vars(m).values() if isinstance(v, Dispatcher) and v.overloads
}))
"""
#: helpers called with literal column numbers (their I5 and I10 fields): a signature per literal
_LITERAL_ARGUMENTS = {
    "wearpost.readers._frd_kernels._digit",
    "wearpost.readers._frd_kernels._field",
}


def test_a_run_compiles_each_kernel_for_one_signature(tmp_path):
    """Every array a run gives a numba function has one dtype, layout and writability, and no
    call passes a literal where another passes an int64: each function compiles once (a second
    signature costs a cold run its compile again, 0.1-1 s). Cold or warm cache alike: a warm
    run loads the signatures that a cold one compiles, of the functions called from Python."""
    proc = subprocess.run(
        [sys.executable, "-c", _SIGNATURES, str(sample("basis/basis.frd")), str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    counts = json.loads(proc.stdout.splitlines()[-1])
    assert "wearpost.kernel.accumulate" in counts
    assert {f: n for f, n in counts.items() if n != 1 and f not in _LITERAL_ARGUMENTS} == {}
