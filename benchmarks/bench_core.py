"""Speed of the kernel and of ``wearpost run``, against named baselines and the issue's targets,
each a median over several runs in this one call.

    python benchmarks/bench_core.py [--runs N]

- kernel: node-increments/s of ``crossing_fields`` (numba, warm) on the cycle of the largest
  sample .frd tiled to 1e5 nodes (the scale of a real insert mesh), with the shear as
  ``analyze`` gives it and without; against the plain-numpy reference of tests/reference.py on
  the same history, and against the 2e8/s target.
- ``wearpost run`` of the small sample (basis) and of the largest one, as subprocesses: warm
  (the numba cache filled) against 0.5 s, in this environment and with Python's bytecode
  cached as an install has it (PYTHONDONTWRITEBYTECODE=1 makes an editable install compile
  wearpost's 50 modules from source in every process, 0.1 s); cold (NUMBA_CACHE_DIR an
  empty folder, median of 3, bytecode cached) against 3 s, with what numba compiles in the
  median cold run: per function its own compile time (the functions it compiles in turn not
  counted) and signatures (a function compiled twice, say for a literal and an int64
  argument or a read-only and a writable array, is a cost to cut), numba's own overloads
  (np.zeros, ...) summed.
- a warm run step by step, timed inside one process (bytecode cached): Python's start,
  numpy, numba, the scipy.linalg that numba's first cache load imports (its BLAS check), a
  first and a second one-line cached kernel (numba's own floor, and what a further kernel
  adds), the imports of wearpost.cli and of pyvista (the .vtu writer), the rest of the run,
  Python's finalizing after it; how many cached kernels it loads.
- where a warm run's time goes: ``python -X importtime`` of it, the modules that take longest.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import numpy as np  # noqa: E402
from reference import reference_fields  # noqa: E402

import wearpost  # noqa: E402
from wearpost.cycle import select_cycle  # noqa: E402
from wearpost.kernel import crossing_fields  # noqa: E402
from wearpost.terminal import COMPILING  # noqa: E402

TILE_NODES = 100_000
KERNEL_TARGET = 2e8  # node-increments/s on 2 cores
WARM_TARGET, COLD_TARGET = 0.5, 3.0  # s
SMALL = ROOT / "sample_outputs" / "basis" / "basis.frd"
#: a module of two one-line cached kernels: numba's own floor, before any of wearpost's code
TINY = """import numba


@numba.njit(cache=True)
def f(x):
    return x + 1.0


@numba.njit(cache=True)
def g(x):
    return x + 2.0
"""
#: the steps of a warm run, timed one after the other in one process (its caches filled):
#: numba's own floor (numpy, numba, the scipy.linalg its first cache load imports for its BLAS
#: check, that first load of a one-line kernel, a second one), wearpost's imports, the rest
FLOOR = {
    "import numpy": "import numpy",
    "import numba": "import numba, tiny",
    "import scipy.linalg (numba's BLAS check)": "import scipy.linalg",
    "a first cached kernel (numba's registries)": "tiny.f(1.0)",
    "a second cached kernel": "tiny.g(1.0)",
    "import wearpost.cli": "import wearpost.cli",
    "import pyvista (the .vtu writer)": "import pyvista",
}
#: runs each code of the JSON list argv[1]; its last stderr line: [[wall, CPU] [s], ...]
TIMER = """import json, sys, time
times = []
for code in json.loads(sys.argv[1]):
    t, c = time.perf_counter(), time.process_time()
    exec(code)
    times.append((time.perf_counter() - t, time.process_time() - c))
print(json.dumps(times), file=sys.stderr)
"""
COLD_RUNS = 3
#: runs ``wearpost`` with the arguments argv[1:] hearing numba's compile events; its last stderr
#: line: {function: [own compile time [s] (nested compiles not counted), signatures]}
COMPILES = """import json, sys, time
from numba.core import event
from wearpost.cli import main
own, open_ = {}, []
class Heard(event.Listener):
    def on_start(self, ev):
        open_.append([time.perf_counter(), 0.0])
    def on_end(self, ev):
        start, inner = open_.pop()
        t = time.perf_counter() - start
        if open_:
            open_[-1][1] += t
        f = ev.data["dispatcher"].py_func
        row = own.setdefault(f"{f.__module__}.{f.__qualname__}", [0.0, 0])
        row[0], row[1] = row[0] + t - inner, row[1] + 1
sys.argv = ["wearpost", *sys.argv[1:]]
try:
    with event.install_listener("numba:compile", Heard()):
        main()
finally:  # main exits
    print(json.dumps(own), file=sys.stderr)
"""


def median_times(fn, runs: int) -> tuple[float, float]:
    """Median wall time and median CPU time (all threads) of ``fn()`` over ``runs`` calls [s]."""
    wall, cpu = [], []
    for _ in range(runs):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return statistics.median(wall), statistics.median(cpu)


def timed_process(args: list[str], env: dict | None = None) -> tuple[float, str, float]:
    """Wall time [s], stderr and CPU time (user + system) [s] of one subprocess, which must
    succeed."""
    before = os.times()
    t = time.perf_counter()
    proc = subprocess.run(args, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(args)} failed (exit {proc.returncode}):\n{proc.stderr}")
    wall, after = time.perf_counter() - t, os.times()
    cpu = after.children_user - before.children_user
    return wall, proc.stderr, cpu + after.children_system - before.children_system


def bench_kernel(path: Path, runs: int) -> None:
    history = wearpost.read(path)
    cycle = select_cycle(history)
    p, s = cycle.stack(history)
    tau = None if history.shear is None else cycle.rows(history.shear)
    reps = max(1, TILE_NODES // p.shape[1])  # the same real history, repeated to 1e5 nodes
    pt, st = np.tile(p, (1, reps)), np.tile(s, (1, reps, 1))
    nt = np.tile(history.surface.normals, (reps, 1))
    taut = None if tau is None else np.tile(tau, (1, reps))
    work = (pt.shape[0] - 1) * pt.shape[1]
    active = ((pt[1:] > 0) & (pt[:-1] > 0)).mean()
    print(f"kernel: {path.name} cycle ({p.shape[0] - 1} increments x {p.shape[1]} nodes) tiled to "
          f"{pt.shape[1]} nodes = {work:.3g} node-increments, {100 * active:.0f}% in contact; "
          f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', os.cpu_count())}")  # fmt: skip
    crossing_fields(pt, st, nt, shear=taut)  # compile, or load from the cache
    rates = {}
    for label, shear in (("with shear (as analyze)", taut), ("without shear", None)):
        t, cpu = median_times(lambda: crossing_fields(pt, st, nt, shear=shear), runs)  # noqa: B023
        rates[label] = work / t
        print(f"  numba {label:24s} {t * 1e3:8.2f} ms  {work / t:10.3g} node-increments/s  "
              f"{work / t / KERNEL_TARGET:5.2f}x the 2e8/s target; CPU {cpu * 1e3:.1f} ms "
              f"({work / cpu:.3g} per CPU-second)")  # fmt: skip
    m = min(pt.shape[1], 300)  # the reference loops over nodes in Python: a slice of them
    tau_ref = None if taut is None else taut[:, :m]
    t_ref = median_times(lambda: reference_fields(pt[:, :m], st[:, :m], nt[:m], tau=tau_ref), 1)[0]
    rate_ref = (pt.shape[0] - 1) * m / t_ref
    best = rates["with shear (as analyze)"]
    print(f"  numpy reference (tests/reference.py, {m} nodes) {rate_ref:10.3g} node-increments/s"
          f" -> numba is {best / rate_ref:.0f}x the reference")  # fmt: skip


def run_kernels(path: Path) -> tuple[int, int]:
    """The numba functions (and their signatures) a run of ``path`` calls, counted in this
    process: a warm run loads each from numba's cache."""
    from numba.core.dispatcher import Dispatcher

    from wearpost.case import run_case

    with tempfile.TemporaryDirectory() as tmp:
        run_case(path, Path(tmp))
    used = {
        id(v): len(v.overloads) for m in list(sys.modules.values()) if m is not None
        for v in vars(m).values() if isinstance(v, Dispatcher) and v.overloads
    }  # fmt: skip
    return len(used), sum(used.values())


def bench_floor(runs: int) -> None:
    """The steps of :data:`FLOOR`, then the rest of a warm run of the small sample, in one
    process (``runs`` of them, medians; bytecode cached), after Python's start."""
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "tiny.py").write_text(TINY)
        env = {**installed(tmp), "PYTHONPATH": tmp}
        run = ["run", str(SMALL), "-q", "-o", str(Path(tmp) / "out")]
        rest = f"wearpost.cli.main({run!r}, standalone_mode=False)"
        args = [sys.executable, "-c", TIMER, json.dumps([*FLOOR.values(), rest])]
        timed_process(args, env)  # the caches filled
        start = [timed_process([sys.executable, "-c", "pass"], env) for _ in range(runs)]
        processes = [timed_process(args, env) for _ in range(runs)]
    steps = [json.loads(err.splitlines()[-1]) for _, err, _ in processes]
    print(f"a warm run step by step, in one process (bytecode cached; medians of {runs}):")
    total = statistics.median(t for t, _, _ in start)
    print(f"  {'python -c pass':44s} {total:6.3f} s")
    for i, label in enumerate([*FLOOR, f"the rest of a run of {SMALL.name}"]):
        t = statistics.median(run[i][0] for run in steps)
        cpu = statistics.median(run[i][1] for run in steps)
        total += t
        print(f"  + {label:42s} {t:6.3f} s  CPU {cpu:6.3f} s  (sum {total:6.3f} s)")
    ends = [
        wall - sum(t for t, _ in run) for (wall, _, _), run in zip(processes, steps, strict=True)
    ]
    t = statistics.median(ends) - statistics.median(t for t, _, _ in start)
    print(f"  + {'Python finalizing':42s} {t:6.3f} s")
    functions, signatures = run_kernels(SMALL)
    print(f"  (a run of {SMALL.name} loads {signatures} cached kernels of {functions} functions)")


def installed(tmp: str) -> dict:
    """The environment of a run as installed: Python's bytecode cached (in ``tmp``), which
    PYTHONDONTWRITEBYTECODE=1 prevents (an editable install then compiles every module of
    wearpost from its source in every process)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return {**env, "PYTHONPYCACHEPREFIX": str(Path(tmp) / "pyc")}


def bench_run(path: Path, runs: int) -> None:
    command = [sys.executable, "-m", "wearpost.cli", "run", str(path), "-q"]
    warm: dict[str, list] = {"this environment": [], "bytecode cached": []}
    with tempfile.TemporaryDirectory() as tmp:
        command += ["-o", str(Path(tmp) / "out")]
        envs = {"this environment": None, "bytecode cached": installed(tmp)}
        timed_process(command, envs["bytecode cached"])  # fill numba's cache and the bytecode
        for _ in range(runs):  # interleaved: the same load for both
            for label, env in envs.items():
                warm[label].append(timed_process(command, env))
        cold_runs = []
        for i in range(COLD_RUNS):
            env = {**envs["bytecode cached"], "NUMBA_CACHE_DIR": str(Path(tmp) / f"numba{i}")}
            t, err, _ = timed_process([sys.executable, "-c", COMPILES, *command[3:]], env)
            cold_runs.append((t, COMPILING in err, json.loads(err.splitlines()[-1])))
    cold, _, compiled = sorted(cold_runs, key=lambda run: run[0])[COLD_RUNS // 2]
    said = [s for _, s, _ in cold_runs]
    print(f"wearpost run {path.name} ({path.stat().st_size / 1e6:.1f} MB):")
    for label, times in warm.items():
        t = statistics.median(wall for wall, _, _ in times)
        cpu = statistics.median(c for _, _, c in times)
        print(f"  warm, {label:18s}{t:6.2f} s  {t / WARM_TARGET:5.2f}x the 0.5 s target; "
              f"CPU {cpu:.2f} s")  # fmt: skip
    print(f"  cold (empty numba cache){cold:6.2f} s  {cold / COLD_TARGET:5.2f}x the 3 s target;"
          f" says it compiles: {sum(said)}/{len(said)}; compiled in the median run:")  # fmt: skip
    ours = sorted((t, n, f) for f, (t, n) in compiled.items() if f.startswith("wearpost."))
    for t, n, f in reversed(ours):
        print(f"    {t:6.2f} s  {n} signature{'s' * (n > 1)}  {f.removeprefix('wearpost.')}")
    rest = [(t, n) for f, (t, n) in compiled.items() if not f.startswith("wearpost.")]
    total = sum(t for t, _ in compiled.values())
    print(f"    {sum(t for t, _ in rest):6.2f} s  {sum(n for _, n in rest)} signatures of numba's "
          f"own overloads; all {total:.2f} s")  # fmt: skip


def warm_run_profile(path: Path) -> None:
    """The top-level imports of a warm run over 20 ms (cumulative), each with its own imports
    over 20 ms, longest first."""
    with tempfile.TemporaryDirectory() as tmp:
        args = [sys.executable, "-X", "importtime", "-m", "wearpost.cli", "run", str(path), "-q",
                "-o", str(Path(tmp) / "out")]  # fmt: skip
        timed_process(args[:1] + args[3:], installed(tmp))  # the caches filled
        t, err, _ = timed_process(args, installed(tmp))
    tops, children = [], []  # -X importtime lists a module after the modules it imports
    for line in err.splitlines():
        if line.startswith("import time:") and "cumulative" not in line:
            _, cumulative, name = line[len("import time:") :].split("|")
            depth = (len(name) - len(name.lstrip())) // 2
            seconds = int(cumulative) / 1e6
            if depth == 1 and seconds >= 0.02:
                children.append((seconds, name.strip()))
            elif depth == 0:
                tops.append((seconds, name.strip(), sorted(children, reverse=True)))
                children = []
    print(f"warm run of {path.name} under -X importtime: {t:.2f} s; imports over 20 ms:")
    for seconds, name, inner in sorted(tops, reverse=True):
        if seconds >= 0.02:
            print(f"  {name:38s} {seconds:6.3f} s")
            for sec, child in inner:
                print(f"    {child:36s} {sec:6.3f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per median (default 5)")
    runs = parser.parse_args().runs
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"{os.cpu_count()} cores, load average {load} (1, 5, 15 min) at the start")
    largest = max((ROOT / "sample_outputs").rglob("*.frd"), key=lambda p: p.stat().st_size)
    bench_kernel(largest, runs)
    bench_floor(runs)
    for path in (SMALL, largest):
        bench_run(path, runs)
    warm_run_profile(SMALL)
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"load average {load} at the end")


if __name__ == "__main__":
    main()
