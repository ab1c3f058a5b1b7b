"""Speed and memory of the .frd reader on large real ccx files, against baselines in the same run.

    python benchmarks/bench_frd.py [--runs N] [--solve-only] [--fine] [FILE.frd ...]

Files: the shipped figure-eight (sks_eight.frd) and knee samples, and a rigid block sliding on
a UHMWPE slab (25,722 nodes, 28 increments, DISP of every node and a CONTACT row for every node
each increment: 101 MB) solved once with ccx (one thread) into ~/.cache/wearpost-bench/, ASCII
and its binary twin (*NODE OUTPUT / *CONTACT OUTPUT, 33 MB), reused while its deck is
unchanged; the solve's wall time is stored beside it and printed (802 s and 536 s on a loaded
2-core VM). ``--fine``: the slab at 101,404 nodes and 12 increments instead (about 170 MB
ASCII; its solve takes about an hour a file on a shared 2-core machine). Extra .frd files may
be named.

For each file (median of N runs, warm: the numba parser compiled or loaded first):

- ``wearpost.read`` against pyvista-frd-reader (C++ core; ``pip install pyvista-frd-reader``)
  pulling every CONTACT array of the same file; the ratio is how many times faster wearpost is.
- ``frd.parse`` alone (compact and lean, as ``wearpost.read`` calls it): the reader without
  the bearing surface's search, its coordinates and the history's assembly.
- ``cat``: the file's bytes read 1 MiB at a time into one buffer, as ``cat`` reads them (the
  ceiling of any reader), and the ratios.
- peak RSS (VmHWM) of a child process that imports wearpost, reads an ASCII and a binary
  sample (every kernel's numba cache loaded), returns their freed heap (malloc_trim), resets
  its peak and then reads the file: the peak above its RSS before that read, against the bytes
  of the contact arrays (pressure, slip, shear) the history holds; and the bytes of the frames
  (the compact CONTACT rows) held while the history is built, with those of what the lean
  parse holds until then (node ids, the elements near the contact), against the same arrays.

Medians of 5, three runs, load average 1.3-2.1 on the 2-core VM (in brackets: the reader
before the CONTACT text was decoded in the frame kernel, the same three runs alternated with
these), wall: sks_eight 0.008-0.009 s, 7.1-8.1x faster than pyvista-frd-reader [0.016 s,
4.5-5.0x]; the knee, 19 MB of 216 CONTACT blocks of 900 rows, 0.032-0.033 s, 9.2-10.0x
[0.059-0.063 s, 5.1-5.4x]; the ASCII slab 0.045 s, 25-28x, 3.6-3.8x ``cat`` [0.075-0.082 s,
13-15x]; the binary slab 0.013 s, 18-23x, 3.6-3.7x ``cat``, frd.parse 2.7-2.8x [0.018-0.019
s, 4.8-5.0x, frd.parse 3.5-4.5x]. Profile (instrumented, load 1.3-1.6), knee: the frame kernel
9-10 ms (17 ns a row of zeros, about 120 ns a row of values), the rest of the 216 blocks'
reading and bookkeeping 7-10 ms, the element blocks 5-7 ms (read once, after the scan), the
surface and history 6-8 ms; the figure eight: kernel 2.2 ms, reading and bookkeeping 2 ms, elements
1 ms, surface and history 2.5 ms. What stops the binary slab short of 2x ``cat`` (2x is 7-8
ms): its CONTACT rows are 20 of its 33 MB and must be read (about 60% of ``cat``), the
kernel's scan of their 720,000 rows takes 2.1-2.4 ms and the element pass 2.2 ms (each about
0.6x ``cat``), the bearing surface and the history 2-3.5 ms (boundary faces 0.9 ms).

Peak RSS (3 runs each, the same runs): the binary slab 1.2 MB above the warm process (1.8x the
0.66 MB of contact arrays; was 1.3 MB, 2.0x), the ASCII slab 1.2 MB (1.9x; was 2.0x), the knee
4.8-4.9 MB (1.5x of 3.32 MB; was 5.1 MB), sks_eight 0.7 MB (1.6x). The pieces' buffer (256 kB,
reused) is freed before the element pass; earlier: 3.8 MB, 5.8x, and 4.6 MB, 7.0x, when the
reader held the whole mesh, read blocks whole and the history's value check took np.abs of
the whole slip array. What is left is the history's assembly, not the file: the frames (0.26
MB, 0.4x) and the contact arrays (1.0x), plus heap fragmentation (the arrays come from the brk
heap: the warm process has raised malloc's mmap threshold).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "sample_outputs"))

import regenerate as rg  # noqa: E402
from wearpost.readers import frd  # noqa: E402
from wearpost.readers._contact import ContactFrame  # noqa: E402

import wearpost  # noqa: E402

CACHE = Path(os.environ.get("WEARPOST_BENCH_CACHE", Path.home() / ".cache" / "wearpost-bench"))

#: the slab case (mm, N, MPa): a rigid 10 x 10 mm block pressed into a UHMWPE slab and slid
SLAB = dict(
    length=100.0,  # slab x extent (mm)
    width=40.0,  # slab y extent (mm)
    h=0.8,  # element edge in the plane (mm)
    layers=(-1.5, -1.0, -0.5, 0.0),  # node layers through the thickness (z, mm)
    block=10.0,  # rigid block edge (mm)
    start=-30.0,  # block centre x at t = 0 (mm)
    slide=20.0,  # slide along +x (mm)
    press=0.01,  # block pushed into the slab (mm)
    n_press=2,  # increments of the press step
    n_slide=26,  # increments of the slide step (one .frd frame each)
    mu=0.1,
    stick=1.0e4,
    k_pen=1.0e4,
)
#: the slab at about 1e5 nodes (h = 0.4 mm: 101,404 nodes), 12 increments (about 170 MB ASCII)
FINE = dict(SLAB, h=0.4, n_slide=10)


def slab_deck(binary: bool, p: dict = SLAB) -> str:
    """The slab deck: DISP of every node and CONTACT (a row for every node) every increment,
    ASCII (*NODE FILE / *CONTACT FILE) or binary (*NODE OUTPUT / *CONTACT OUTPUT)."""
    m = rg.Model()
    xs = rg.lines(-p["length"] / 2, p["length"] / 2, p["h"])
    ys = rg.lines(-p["width"] / 2, p["width"] / 2, p["h"])
    slab = m.hex_block(xs, ys, p["layers"], "PE")
    half, x0, x1 = p["block"] / 2, p["start"], p["start"] + p["slide"]
    bearing = rg.top_faces(
        slab, where=lambda x, y: x0 - half - 1 < x < x1 + half + 1 and abs(y) < half + 1
    )
    gb = np.linspace(-half, half, 3)
    block = m.hex_block(gb + x0, gb, [0.0, 1.0], "BLOCK", merge=False)  # own nodes
    faces = [(int(e), "S1") for e in block["eid"].ravel()]
    bottom = rg.block_nodes(slab, lambda x, y, z: abs(z - p["layers"][0]) < 1e-9)
    ref = m.node((x0, 0.0, 1.0), merge=False)
    rotn = m.node((x0, 0.0, 1.0), merge=False)
    out = rg.output_text(binary, node_u=True)
    steps = [
        (f"press {p['press']:g} mm", p["n_press"], 0.0),
        (f"slide +x {p['slide']:g} mm", p["n_slide"], p["slide"]),
    ]
    step_text = [
        "\n".join(
            [
                f"** ==== step {k}: {title}",
                "*STEP, INC=1000",
                "*STATIC",
                f"{1 / n:.10g}, 1., 1e-5, {1 / n:.10g}",
                "*BOUNDARY",
                f"BLOCK_REF, 1, 1, {dx:g}",
                "BLOCK_REF, 2, 2, 0.",
                f"BLOCK_REF, 3, 3, {-p['press']:g}",
                "BLOCK_ROT, 1, 3, 0.",
                out,
                "*END STEP",
            ]
        )
        for k, (title, n, dx) in enumerate(steps, 1)
    ]
    parts = [
        "** wearpost benchmark deck (benchmarks/bench_frd.py): a rigid block sliding on a slab",
        "*HEADING",
        "wearpost bench slab",
        m.nodes_text(),
        m.elements_text(),
        rg.id_list("*NSET, NSET=PE_BOTTOM", bottom),
        *rg.counterface_parts(
            "BLOCK",
            sorted(int(v) for v in block["nid"].ravel()),
            faces,
            ref,
            rotn,
            "PE",
            bearing,
            p,
        ),  # fmt: skip
        "*BOUNDARY\nPE_BOTTOM, 1, 3",
        *step_text,
    ]
    return rg.deck(parts)


def solved(job: str, text: str) -> tuple[Path, float]:
    """The .frd of ``text`` solved by ccx in CACHE/job (solved now unless the cached deck is
    the same text), and the solve's wall time [s]."""
    folder = CACHE / job
    inp, frd, meta = folder / f"{job}.inp", folder / f"{job}.frd", folder / f"{job}.json"
    if inp.exists() and frd.exists() and meta.exists() and inp.read_text() == text:
        return frd, json.loads(meta.read_text())["solve_s"]
    folder.mkdir(parents=True, exist_ok=True)
    frd.unlink(missing_ok=True)
    inp.write_text(text)
    print(f"solving {inp} with ccx (once; cached for later runs) ...", flush=True)
    env = dict(os.environ, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1"))
    start = time.perf_counter()
    with open(folder / f"{job}.log", "w") as log:
        subprocess.run(
            ["nice", "-n", "5", rg.CCX, "-i", job],
            cwd=folder, stdout=log, stderr=subprocess.STDOUT, env=env, check=True,
        )  # fmt: skip
    wall = time.perf_counter() - start
    if "Job finished" not in (folder / f"{job}.log").read_text(errors="replace"):
        raise SystemExit(f"ccx failed: see {folder / f'{job}.log'}")
    meta.write_text(json.dumps({"solve_s": wall, "threads": env["OMP_NUM_THREADS"]}))
    return frd, wall


#: the child of :func:`peak_rss`: import, warm the numba parser on small samples (ASCII and
#: binary: every kernel's cached code loaded), return their freed heap to the system, reset the
#: peak (VmHWM := VmRSS: /proc/self/clear_refs, Linux >= 4.0), then read: the peak is the read's.
_CHILD = """
import ctypes, sys, wearpost
def status(key):
    with open("/proc/self/status") as f:
        return next(int(x.split()[1]) * 1024 for x in f if x.startswith(key))
for warm in sys.argv[2:]:
    wearpost.read(warm)
ctypes.CDLL(None).malloc_trim(0)
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")
base = status("VmRSS:")
h = wearpost.read(sys.argv[1])
held = h.pressure.nbytes + h.slip.nbytes + (h.shear.nbytes if h.shear is not None else 0)
print(base, status("VmHWM:"), held)
"""


def median_times(fn, runs: int) -> np.ndarray:
    """The medians of ``runs`` calls of ``fn()``: wall time and this process's CPU time [s]
    (on a loaded machine the CPU time of single-threaded code is the steadier figure)."""
    times = []
    for _ in range(runs):
        wall, cpu = time.perf_counter(), time.process_time()
        fn()
        times.append((time.perf_counter() - wall, time.process_time() - cpu))
    return np.median(times, axis=0)


def cat(path: Path) -> None:
    """Read the file's bytes as ``cat`` does: 1 MiB at a time into one buffer, kept nowhere."""
    buffer = bytearray(1 << 20)
    with open(path, "rb", buffering=0) as f:
        while f.readinto(buffer):
            pass


def pyvista_frd_contact(path: Path) -> int:
    """pyvista-frd-reader's C++ core: open ``path`` and pull every CONTACT array of every
    step; the number of values pulled."""
    import pyvista_frd

    native = pyvista_frd.NativeFile(path)
    count = 0
    for step in range(native.n_steps):
        for index, (name, _, _) in enumerate(native.array_infos(step)):
            if name == "CONTACT":
                count += np.asarray(native.array(step, index)).size
    native.close()
    return count


def peak_rss(path: Path) -> tuple[int, int, int]:
    """(RSS before the read, peak RSS, bytes of the history's contact arrays) [bytes] of a
    child process that reads ``path`` with wearpost.read after warm-up reads of an ASCII and a
    binary sample (see _CHILD)."""
    warm = [
        ROOT / "sample_outputs" / name for name in ("retouch/retouch.frd", "sks/sks_eight_bin.frd")
    ]
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, str(path), *map(str, warm)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    base, peak, held = (int(v) for v in out.stdout.split())
    return base, peak, held


def measure(label: str, path: Path, runs: int) -> None:
    """Print the figures of one file (see the module docstring)."""
    mb = path.stat().st_size / 1e6
    wearpost.read(path)  # compile or load the numba parser; the file into the page cache
    read = median_times(lambda: wearpost.read(path), runs)
    parse = median_times(lambda: frd.parse(path, compact=True, lean=True), runs)
    plain = median_times(lambda: cat(path), runs)
    print(f"{label}: {path} ({mb:.0f} MB); wall / CPU seconds, medians of {runs}")

    def line(name: str, t: np.ndarray, note: str = "") -> None:
        print(f"  {name:24} {t[0]:7.3f} / {t[1]:7.3f} s  {mb / t[0]:6.0f} MB/s  {note}")

    line("wearpost.read", read)
    line("  of which frd.parse", parse, "(the rest: the surface, the history)")
    try:
        pv = median_times(lambda: pyvista_frd_contact(path), runs)
        line("pyvista-frd-reader", pv, "-> wearpost.read is {:.1f}x / {:.1f}x faster "
             "(target for ASCII: >= 10x)".format(*(pv / read)))  # fmt: skip
    except ImportError:
        print("  pyvista-frd-reader not installed (pip install pyvista-frd-reader)")
    line("cat (read the bytes)", plain, "-> wearpost.read {:.1f}x / {:.1f}x cat, frd.parse "
         "{:.1f}x / {:.1f}x (target for binary: <= 2x)".format(
             *(read / plain), *(parse / plain)))  # fmt: skip
    base, peak, held = peak_rss(path)
    print(f"  peak RSS {peak / 1e6:.0f} MB, {(peak - base) / 1e6:.1f} MB above the warm "
          f"process before the read; contact arrays held {held / 1e6:.2f} MB "
          f"-> {(peak - base) / held:.1f}x (target: <= 2x)")  # fmt: skip
    data = frd.parse(path, compact=True, lean=True)
    arrays = {id(a): a.nbytes for f in data.frames for a in _frame_arrays(f)}  # shared once
    frames = sum(arrays.values())
    mesh = data.node_ids.nbytes + sum(conn.nbytes for conn in data.elements.values())
    print(
        f"  held while the history is built: the frames {frames / 1e6:.2f} MB -> "
        f"{frames / held:.1f}x the contact arrays (and until then the node ids and the "
        f"elements near the contact, {mesh / 1e6:.2f} MB -> {mesh / held:.1f}x)"
    )


def _frame_arrays(frame: ContactFrame) -> list[np.ndarray]:
    """The arrays a ContactFrame holds."""
    arrays = [frame.node_ids, frame.pressure, frame.slip1, frame.slip2, frame.shear, frame.slip]
    return [a for a in arrays if a is not None]


def main() -> None:
    """Make or reuse the ccx files, then measure every file."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", type=Path, help="more .frd files to measure")
    ap.add_argument("--runs", type=int, default=5, help="runs per figure (median)")
    ap.add_argument("--solve-only", action="store_true", help="only make the cached ccx files")
    ap.add_argument("--fine", action="store_true", help="the 1e5-node slab (FINE) instead")
    args = ap.parse_args()
    job, params = ("slab_fine", FINE) if args.fine else ("slab", SLAB)
    cases = [solved(job, slab_deck(False, params)), solved(f"{job}_bin", slab_deck(True, params))]
    for result, wall in cases:
        mb = result.stat().st_size / 1e6
        print(f"{result}: {mb:.0f} MB, the ccx solve took {wall:.0f} s (one thread; cached)")
    if args.solve_only:
        return
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    samples = ROOT / "sample_outputs"
    named = [("figure eight (sks)", samples / "sks" / "sks_eight.frd")]
    named += [("knee", samples / "knee" / "knee.frd"), ("slab, ASCII", cases[0][0])]
    named += [("slab, binary twin", cases[1][0])] + [("named", path) for path in args.files]
    for label, path in named:
        measure(label, path, args.runs)


if __name__ == "__main__":
    main()
