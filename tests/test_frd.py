"""readers/frd.py on real CalculiX files: public ccx test files and decks run here by ccx.

Expected numbers come from the files themselves: counts from their block headers (a regex
over the bytes), values read off a cited line, binary records decoded with ``struct``.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import struct
import subprocess
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import SAMPLES as SAMPLE_OUTPUTS
from wearpost.readers import _frd_parser, _frd_rows, frd, reader_for
from wearpost.readers._contact import MAX_NODE_ID
from wearpost.readers._frd_kernels import (
    ascii_elements,
    ascii_frame,
    contact_frame,
    end_line,
    parse_rows,
)

from wearpost.errors import WearpostError

CCX = shutil.which("ccx")
needs_ccx = pytest.mark.skipif(CCX is None, reason="ccx is not installed")
needs_inp = pytest.mark.skipif(
    importlib.util.find_spec("wearpost.readers.inp") is None, reason="readers/inp.py not here yet"
)

SAMPLES = [
    "calculix-tests/fricloop.frd.ref",
    "calculix-tests/contact18.frd.ref",
    "calculix-tests/cubesmortar.frd.ref",
    "calculix-tests/beampdouble.frd.ref",
    "frd2vtu/contact2.frd",
    "frd2vtu/ball.frd",
]


def header_count(data: bytes, key: bytes) -> int:
    """The count in the first '2C' / '3C' block header of a file."""
    return int(re.search(rb"    " + key + rb" {18}([ \d]{12})", data).group(1))


def contact_blocks(data: bytes) -> int:
    return len(re.findall(rb"\n -4  CONTACT ", data))


def raises_naming(path: Path, match: str) -> WearpostError:
    """parse(path) raises a one-line WearpostError that names the file and matches."""
    with pytest.raises(WearpostError, match=match) as info:
        frd.parse(path)
    assert str(info.value).startswith(f"{path}: ")
    assert "\n" not in str(info.value)
    return info.value


def copy_edited(src: Path, dst: Path, line_no: int, old: bytes, new: bytes) -> Path:
    """Copy src to dst, replacing ``old`` by ``new`` (same length) on 1-based line line_no."""
    lines = src.read_bytes().split(b"\n")
    assert len(old) == len(new) and old in lines[line_no - 1]
    lines[line_no - 1] = lines[line_no - 1].replace(old, new, 1)
    dst.write_bytes(b"\n".join(lines))
    return dst


# ---------------------------------------------------------------- public sample files


@pytest.mark.parametrize("name", SAMPLES)
def test_samples_parse_with_the_counts_of_their_headers(shared_samples, name):
    path = shared_samples / name
    data = path.read_bytes()
    out = frd.parse(path)
    assert len(out.node_ids) == header_count(data, b"2C")
    assert len(np.unique(out.node_ids)) == len(out.node_ids)
    assert out.coordinates.shape == (len(out.node_ids), 3)
    assert sum(len(c) for c in out.elements.values()) == header_count(data, b"3C")
    assert len(out.frames) == contact_blocks(data)


def test_fricloop_frames_steps_and_values(shared_samples):
    out = frd.parse(shared_samples / "calculix-tests/fricloop.frd.ref")
    # 1PSTEP records before the CONTACT blocks: 6 increments in step 1, 11 in steps 2-4
    assert [f.step for f in out.frames] == [1] * 6 + [2] * 11 + [3] * 11 + [4] * 11
    assert [f.increment for f in out.frames[:7]] == [1, 2, 3, 4, 5, 6, 1]
    assert out.frames[0].time == 0.1  # line 88: 100CL  101 1.00000E-01
    last = out.frames[-1]  # lines 2975-2977: 1PSTEP 117 11 4, 100CL 139 5.000000000
    assert (last.time, last.step, last.increment) == (5.0, 4, 11)
    np.testing.assert_array_equal(last.node_ids, np.arange(1, 17))  # all 16 nodes
    # line 2993: node 10, COPEN CSLIP1 CSLIP2 CPRESS = -9.99824E-06 1.05267E-05 -1.44466E-04
    # 9.99824E+01
    assert last.slip1[9] == 1.05267e-05
    assert last.slip2[9] == -1.44466e-04
    assert last.pressure[9] == 99.9824
    assert last.pressure[10] == 0.0  # line 2994: node 11, zeros off contact
    # the two hexahedra of the 3C block, lines 33-35
    np.testing.assert_array_equal(out.elements["C3D8"], [np.arange(1, 9), np.arange(9, 17)])
    # line 14: node 1 at (1, 1, -1.49012E-08)
    np.testing.assert_array_equal(out.coordinates[0], [1.0, 1.0, -1.49012e-08])


def test_contact18_node_to_surface_rows_are_sparse_and_unsorted(shared_samples):
    out = frd.parse(shared_samples / "calculix-tests/contact18.frd.ref")
    first, second = out.frames
    np.testing.assert_array_equal(first.node_ids, [14, 13, 10, 9])  # lines 141-144
    assert first.time == 1e-20 and (first.step, first.increment) == (1, 1)
    np.testing.assert_array_equal(first.pressure, [99.9644] * 4)
    assert first.slip1[1] == -2.51832e-05  # line 142, node 13
    assert first.slip2[3] == 2.51832e-05  # line 144, node 9
    # lines 262-263: 1PSTEP 11 296 2, 100CL 102 2.00000E-06
    assert (second.time, second.step, second.increment) == (2e-06, 2, 296)
    np.testing.assert_array_equal(second.pressure, [71.6857, 192.335, 0.0, 71.6857])  # 271-274
    assert second.slip1[1] == 1.81306e-04  # line 272


def test_cubesmortar_new_component_headers_and_c3d20_order(shared_samples):
    """ccx >= 2.21 writes '-5  CPRESS  1  1  0  0'; the C3D20 nodes come back in .inp order."""
    folder = shared_samples / "calculix-tests"
    out = frd.parse(folder / "cubesmortar.frd.ref")
    (frame,) = out.frames
    np.testing.assert_array_equal(frame.node_ids, [37, 34, 33, 29, 26, 25, 22, 21])  # 170-177
    assert frame.pressure[0] == 103.930 and frame.slip1[0] == -7.58649e-07  # line 170
    assert frame.pressure[-1] == 115.721 and frame.slip2[-1] == 2.16095e-07  # line 177
    deck = (folder / "cubesmortar.inp").read_text()
    block = deck.split("*ELEMENT, TYPE=C3D20, ELSET=Eall\n")[1].split("*")[0]
    numbers = [int(v) for v in block.replace(",", " ").split()]
    inp = np.array(numbers).reshape(-1, 21)[:, 1:]
    np.testing.assert_array_equal(out.elements["C3D20"], inp)


def test_binary_node_and_element_blocks_format_3(shared_samples):
    path = shared_samples / "calculix-tests/beampdouble.frd.ref"
    data = path.read_bytes()
    out = frd.parse(path)
    nodes = data.index(b"\n", data.index(b"    2C")) + 1  # 2C flag 3: int32 + 3 float64
    first = struct.unpack_from("<i3d", data, nodes)
    last = struct.unpack_from("<i3d", data, nodes + 28 * 260)
    assert out.node_ids[0] == first[0] and out.node_ids[-1] == last[0] == 261
    np.testing.assert_array_equal(out.coordinates[[0, -1]], [first[1:], last[1:]])
    elements = data.index(b"\n", data.index(b"    3C")) + 1  # id, type 4 (he20), group, mat
    record = struct.unpack_from("<24i", data, elements)
    assert record[1] == 4
    frd_nodes = list(record[4:])
    assert list(out.elements["C3D20"][0]) == frd_nodes[:12] + frd_nodes[16:] + frd_nodes[12:16]
    assert out.frames == []


def test_binary_format_2_blocks_with_mixed_element_types(shared_samples):
    path = shared_samples / "frd2vtu/ball.frd"
    data = path.read_bytes()
    out = frd.parse(path)
    nodes = data.index(b"\n", re.search(rb"    2C {18}", data).start()) + 1  # not 1UMAT 2CONTACT
    first = struct.unpack_from("<i3d", data, nodes)
    assert out.node_ids[0] == first[0]
    np.testing.assert_array_equal(out.coordinates[0], first[1:])
    # 769 elements in 36,960 bytes: 768 he8 (12 words) and one he20 (24 words)
    assert len(out.elements["C3D8"]) == 768 and len(out.elements["C3D20"]) == 1
    elements = data.index(b"\n", data.index(b"    3C")) + 1
    record = struct.unpack_from("<12i", data, elements)
    assert record[1] == 1 and list(out.elements["C3D8"][0]) == list(record[4:])


# ---------------------------------------------------------------- ccx runs made here


def _block(first, origin, size, cells):
    """Nodes (id, x, y, z) and C3D8 connectivity of a structured hexahedral block."""
    ni, nj, nk = (c + 1 for c in cells)
    ids = first + np.arange(ni * nj * nk).reshape(nk, nj, ni)
    axes = (np.linspace(o, o + s, c + 1) for o, s, c in zip(origin, size, cells, strict=True))
    grid = np.meshgrid(*axes, indexing="ij")
    xyz = np.stack([g.transpose(2, 1, 0) for g in grid], axis=-1)  # (k, j, i, 3)
    c = ids[:-1, :-1, :-1]
    hexes = np.stack(
        [c, c + 1, c + 1 + ni, c + ni, *(c + ni * nj + d for d in (0, 1, 1 + ni, ni))], -1
    )
    return ids, xyz, hexes.reshape(-1, 8)


def sliding_deck(cards1: str, cards2: str, extra: str = "") -> str:
    """A slab pressed by a stiff block (step 1) that then slides in x and y (step 2)."""
    bid, bxyz, bhex = _block(1, (0, 0, 0), (2, 2, 1), (4, 4, 1))
    tid, txyz, thex = _block(1001, (0.5, 0.5, 1), (1, 1, 0.5), (2, 2, 1))
    nodes = [
        f"{i}, {x:.6g}, {y:.6g}, {z:.6g}"
        for ids, xyz in ((bid, bxyz), (tid, txyz))
        for i, (x, y, z) in zip(ids.ravel(), xyz.reshape(-1, 3), strict=True)
    ]

    def elements(name, first, hexes):
        rows = (f"{first + e}, " + ", ".join(map(str, h)) for e, h in enumerate(hexes))
        return f"*ELEMENT, TYPE=C3D8, ELSET={name}\n" + "\n".join(rows)

    def nset(name, ids):
        return f"*NSET, NSET={name}\n" + ",\n".join(map(str, ids.ravel()))

    def step(moves, cards):
        lines = "\n".join(f"LID, {d}, {d}, {v}" for d, v in moves)
        return f"*STEP, NLGEOM\n*STATIC\n0.25, 1.\n*BOUNDARY\n{lines}\n{cards}\n*END STEP"

    return "\n".join(
        [
            "*NODE",
            *nodes,
            elements("BOT", 1, bhex),
            elements("TOP", 1001, thex),
            nset("BASE", bid[0]),
            nset("LID", tid[-1]),
            "*SURFACE, NAME=SLAVE, TYPE=ELEMENT\nBOT, S2",
            "*SURFACE, NAME=MASTER, TYPE=ELEMENT\nTOP, S1",
            "*MATERIAL, NAME=PE\n*ELASTIC\n1000., 0.4",
            "*MATERIAL, NAME=CO\n*ELASTIC\n200000., 0.3",
            "*SOLID SECTION, ELSET=BOT, MATERIAL=PE",
            "*SOLID SECTION, ELSET=TOP, MATERIAL=CO",
            "*CONTACT PAIR, INTERACTION=I1, TYPE=SURFACE TO SURFACE\nSLAVE, MASTER",
            "*SURFACE INTERACTION, NAME=I1",
            "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n1e5",
            "*FRICTION\n0.2, 5e4",
            "*BOUNDARY\nBASE, 1, 3",
            step([(1, 0.0), (2, 0.0), (3, -0.01)], cards1 + extra),
            step([(1, 0.05), (2, 0.03), (3, -0.01)], cards2 + extra),
        ]
    )


ASCII = "*NODE FILE\nU\n*CONTACT FILE\nCDIS, CSTR"
BINARY = "*NODE OUTPUT\nU\n*CONTACT OUTPUT\nCDIS, CSTR"


def run_ccx(folder: Path, job: str, deck: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{job}.inp").write_text(deck + "\n")
    subprocess.run([CCX, "-i", job], cwd=folder, check=True, capture_output=True, timeout=120)
    return folder / f"{job}.frd"


@pytest.fixture(scope="module")
def ccx_runs(tmp_path_factory):
    """The same deck written ASCII, binary, and ASCII in step 1 + binary in step 2."""
    if CCX is None:
        pytest.skip("ccx is not installed")
    folder = tmp_path_factory.mktemp("ccx")
    decks = {
        "asc": sliding_deck(ASCII, ASCII),
        "bin": sliding_deck(BINARY, BINARY),
        "mix": sliding_deck(ASCII, BINARY),
    }
    return {job: run_ccx(folder, job, deck) for job, deck in decks.items()}


def assert_same_frames(a, b, rtol, noise=0.0):
    """Same frames to ``rtol``; ``noise`` (relative to each field's largest value in the frame)
    allows for round-off values that differ between two solver runs."""
    assert len(a) == len(b) > 0
    for fa, fb in zip(a, b, strict=True):
        assert (fa.time, fa.step, fa.increment) == (fb.time, fb.step, fb.increment)
        np.testing.assert_array_equal(fa.node_ids, fb.node_ids)
        for name in ("pressure", "slip1", "slip2"):
            x, y = getattr(fa, name), getattr(fb, name)
            atol = noise * np.abs(y).max(initial=0.0)
            np.testing.assert_allclose(x, y, rtol=rtol, atol=atol, err_msg=name)


@pytest.mark.ccx
def test_ascii_and_binary_of_one_deck_give_the_same_frames(ccx_runs):
    asc, bin_ = (frd.parse(ccx_runs[j]) for j in ("asc", "bin"))
    data = ccx_runs["bin"].read_bytes()
    assert b"CONTACT" in data and re.search(rb"  100CL.{67}2\n", data)  # float32 flag
    # E12.5 keeps 6 digits: ASCII and float32 differ by at most 5e-6 relative
    assert_same_frames(asc.frames, bin_.frames, rtol=5.1e-6)
    assert max(f.pressure.max() for f in bin_.frames) > 10  # there is contact
    assert max(np.abs(f.slip1).max() for f in bin_.frames) > 1e-3  # and sliding
    np.testing.assert_array_equal(asc.node_ids, bin_.node_ids)
    np.testing.assert_allclose(asc.coordinates, bin_.coordinates, rtol=5.1e-6)
    np.testing.assert_array_equal(asc.elements["C3D8"], bin_.elements["C3D8"])


def test_ascii_and_binary_blocks_mixed_in_one_file(ccx_runs):
    data = ccx_runs["mix"].read_bytes()
    flags = {m[-1:] for m in re.findall(rb"  100CL.{68}", data)}
    assert flags == {b"1", b"2"}
    mix, asc, bin_ = (frd.parse(ccx_runs[j]) for j in ("mix", "asc", "bin"))
    first = [f for f in mix.frames if f.step == 1]
    assert_same_frames(first, [f for f in asc.frames if f.step == 1], rtol=0)
    assert_same_frames(mix.frames[len(first) :], [f for f in bin_.frames if f.step == 2], rtol=0)


def test_truncated_binary_contact_block(ccx_runs, tmp_path):
    data = ccx_runs["bin"].read_bytes()
    cut = tmp_path / "cut.frd"
    cut.write_bytes(data[: data.rindex(b" -5  CSHEAR2") + 300])
    raises_naming(cut, "truncated: the binary CONTACT block .* shorter than its header promises")


@pytest.mark.ccx
def test_parse_keeps_only_contact_rows_in_memory(tmp_path):
    """Non-contact blocks are streamed past: peak memory stays far below the file size."""
    if CCX is None:
        pytest.skip("ccx is not installed")
    many = "\n*NODE FILE\nU, RF\n*EL FILE\nS, E, ENER"
    path = run_ccx(tmp_path, "many", sliding_deck(ASCII, ASCII, many))
    data = path.read_bytes()
    assert len(re.findall(rb"\n -4  ", data)) >= 5 * contact_blocks(data)
    frd.parse(path)  # first use imports numpy internals, which tracemalloc would count
    tracemalloc.start()
    out = frd.parse(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert len(out.frames) == contact_blocks(data)
    assert peak < 0.25 * len(data), (peak, len(data))


@pytest.mark.skipif(shutil.which("cgx") is None, reason="cgx is not installed")
@pytest.mark.ccx
def test_short_format_written_by_cgx(ccx_runs, tmp_path):
    """cgx writes I5 ids, lowercase exponents and 2C/3C headers without counts."""
    shutil.copy(ccx_runs["asc"], tmp_path / "asc.frd")
    (tmp_path / "w.fbd").write_text("read asc.frd\nsend all frd ds2\nquit\n")  # ds2: CONTACT
    cgx = [shutil.which("cgx"), "-bg", "w.fbd"]
    subprocess.run(cgx, cwd=tmp_path, check=True, capture_output=True, timeout=60)
    path = tmp_path / "all.frd"
    data = path.read_bytes()
    assert re.search(rb"\n    2C {67}0\n", data) and b"\n -1    1 0.00000e+00" in data
    short, long = frd.parse(path), frd.parse(ccx_runs["asc"])
    assert_same_frames(short.frames, long.frames[:1], rtol=0)
    np.testing.assert_array_equal(short.node_ids, long.node_ids)
    np.testing.assert_array_equal(short.coordinates, long.coordinates)
    np.testing.assert_array_equal(short.elements["C3D8"], long.elements["C3D8"])


def test_chunk_boundaries_anywhere_in_skipped_blocks(shared_samples, monkeypatch):
    """Skipped ASCII blocks read in 7-byte chunks: the -3 search across chunk edges."""
    path = shared_samples / "calculix-tests/fricloop.frd.ref"
    whole = frd.parse(path)
    monkeypatch.setattr(_frd_parser, "_CHUNK", 7)
    assert_same_frames(frd.parse(path).frames, whole.frames, rtol=0)


@needs_ccx
@pytest.mark.ccx
def test_c3d20_and_c3d15_come_back_in_inp_node_order(tmp_path):
    """ccx writes he20 as nodes 1-12, 17-20, 13-16 and pe15 as 1-9, 13-15, 10-12."""
    hexa = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    hexa += [(0.5, 0, 0), (1, 0.5, 0), (0.5, 1, 0), (0, 0.5, 0)]
    hexa += [(0.5, 0, 1), (1, 0.5, 1), (0.5, 1, 1), (0, 0.5, 1)]
    hexa += [(0, 0, 0.5), (1, 0, 0.5), (1, 1, 0.5), (0, 1, 0.5)]
    wedge = [(2, 0, 0), (3, 0, 0), (2, 1, 0), (2, 0, 1), (3, 0, 1), (2, 1, 1)]
    wedge += [(2.5, 0, 0), (2.5, 0.5, 0), (2, 0.5, 0), (2.5, 0, 1), (2.5, 0.5, 1), (2, 0.5, 1)]
    wedge += [(2, 0, 0.5), (3, 0, 0.5), (2, 1, 0.5)]
    hex_ids, wedge_ids = list(range(1, 21)), list(range(101, 116))
    points = zip(hex_ids + wedge_ids, hexa + wedge, strict=True)
    nodes = [f"{i}, {x}, {y}, {z}" for i, (x, y, z) in points]
    deck = "\n".join(
        [
            "*NODE",
            *nodes,
            "*ELEMENT, TYPE=C3D20, ELSET=E1",
            "1, " + ", ".join(map(str, hex_ids[:15])) + ",\n" + ", ".join(map(str, hex_ids[15:])),
            "*ELEMENT, TYPE=C3D15, ELSET=E2",
            "2, " + ", ".join(map(str, wedge_ids)),
            "*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3",
            "*SOLID SECTION, ELSET=E1, MATERIAL=M\n*SOLID SECTION, ELSET=E2, MATERIAL=M",
            "*BOUNDARY\n" + "\n".join(f"{n}, 1, 3" for n in (1, 2, 3, 4, 9, 10, 11, 12)),
            "\n".join(f"{n}, 1, 3" for n in (101, 102, 103, 107, 108, 109)),
            "*STEP\n*STATIC\n*CLOAD\n7, 3, 1.\n106, 3, 1.",
            "*NODE FILE\nU\n*END STEP",
        ]
    )
    path = run_ccx(tmp_path, "quad", deck)
    text = path.read_text().split("    3C")[1]  # the raw ccx element block
    assert " -2        11        12        17        18        19        20        13" in text
    assert "       109       113\n -2       114       115       110       111       112\n" in text
    out = frd.parse(path)
    np.testing.assert_array_equal(out.elements["C3D20"], [hex_ids])
    np.testing.assert_array_equal(out.elements["C3D15"], [wedge_ids])


@pytest.mark.parametrize(
    "name",
    [
        "sks/sks_eight.frd",
        "sks/sks_eight_bin.frd",
        "pop/pop_recip.frd",
        "hertz/hertz.frd",
        "retouch/retouch.frd",
        "basis/basis.frd",
    ],
)
def test_sample_outputs_parse_with_the_counts_of_their_headers(sample_outputs, name):
    path = sample_outputs / name
    if not path.exists():
        pytest.skip(f"sample_outputs/{name} not generated yet")
    data = path.read_bytes()
    out = frd.parse(path)
    assert len(out.node_ids) == header_count(data, b"2C")
    assert sum(len(c) for c in out.elements.values()) == header_count(data, b"3C")
    assert len(out.frames) == contact_blocks(data) > 0
    assert [f.time for f in out.frames] == sorted(f.time for f in out.frames)


def test_sks_ascii_and_binary_samples_agree(sample_outputs):
    paths = [sample_outputs / "sks" / n for n in ("sks_eight.frd", "sks_eight_bin.frd")]
    if not all(p.exists() for p in paths):
        pytest.skip("sample_outputs/sks not generated yet")
    asc, bin_ = (frd.parse(p) for p in paths)
    assert len(asc.frames) == contact_blocks(paths[0].read_bytes())
    # two ccx runs of one deck: values at round-off level (~1e-18 mm) differ between them
    assert_same_frames(asc.frames, bin_.frames, rtol=5.1e-6, noise=1e-9)


# ---------------------------------------------------------------- bad input


def test_truncated_ascii_file(shared_samples, tmp_path):
    data = (shared_samples / "calculix-tests/fricloop.frd.ref").read_bytes()
    in_contact = data.index(b" -1", data.index(b" -5  CSHEAR2", len(data) // 2)) + 500
    in_disp = data.index(b" -1", data.index(b" -5  ALL", len(data) // 2)) + 500
    cuts = {
        len(data) // 2: "truncated: the file ends inside the record at byte",
        in_contact: r"truncated: the CONTACT block at byte \d+ has no -3 end record",
        in_disp: r"truncated: the DISP block at byte \d+ has no -3 end record",
        data.rindex(b"\n", 0, -1) + 1: "truncated: the file ends without the 9999 end record",
    }
    for cut, match in cuts.items():
        path = tmp_path / f"cut{cut}.frd"
        path.write_bytes(data[:cut])
        raises_naming(path, match)


@pytest.mark.parametrize(
    ("cut", "match"),
    [
        (2000, "node block at byte 811"),  # 2C flag 3 at byte 811
        (9485, "element block at byte 8194"),  # half the file: in the 3C block, bytes 8194-11340
        (-100, "DISP block at byte 11412"),  # the last 100 bytes of the DISP block (skipped)
    ],
)
def test_truncated_binary_blocks(shared_samples, tmp_path, cut, match):
    data = (shared_samples / "calculix-tests/beampdouble.frd.ref").read_bytes()
    assert len(data) // 2 == 9485
    path = tmp_path / "cut.frd"
    path.write_bytes(data[:cut])
    raises_naming(path, f"truncated: the binary {match} is shorter than its header promises")


def test_empty_and_foreign_files(shared_samples, tmp_path):
    empty = tmp_path / "empty.frd"
    empty.write_bytes(b"")
    raises_naming(empty, "empty file")
    deck = tmp_path / "deck.frd"
    shutil.copy(shared_samples / "calculix-tests/fricloop.inp", deck)
    raises_naming(deck, r"not a CalculiX \.frd file \(no 1C/2C header\)")
    binary = tmp_path / "fil.frd"  # an Abaqus binary .fil
    shutil.copy(
        shared_samples / "abaqus-fil-translator/TensileBar_ModLeon_UELCPS4nonLocal.fil", binary
    )
    raises_naming(binary, "not a CalculiX .frd file")


@pytest.mark.parametrize("name", ["calculix-tests/beampdouble.frd.ref", "frd2vtu/contact2.frd"])
def test_file_without_contact_blocks(shared_samples, tmp_path, name):
    path = tmp_path / "nocontact.frd"
    shutil.copy(shared_samples / name, path)
    with pytest.raises(WearpostError) as info:
        frd.read(path)
    assert str(info.value) == (
        f"{path}: no CONTACT blocks: request them with *CONTACT FILE, CDIS, CSTR"
    )


def test_nan_in_a_contact_block(shared_samples, tmp_path):
    src = shared_samples / "calculix-tests/contact18.frd.ref"
    bad = copy_edited(src, tmp_path / "nan.frd", 142, b" 9.99644E+01", b"         NaN")
    raises_naming(bad, "NaN/inf in the CONTACT block .* CPRESS of node 13")


def test_contact_block_without_cpress(shared_samples, tmp_path):
    src = shared_samples / "calculix-tests/contact18.frd.ref"
    bad = copy_edited(src, tmp_path / "nop.frd", 138, b"CPRESS ", b"CPRES2 ")
    raises_naming(bad, "lacks CPRESS")


def test_nodes_missing_from_the_node_table(shared_samples, tmp_path):
    folder = shared_samples / "calculix-tests"
    row = copy_edited(folder / "contact18.frd.ref", tmp_path / "row.frd", 141, b"  14-", b"  99-")
    raises_naming(row, "CONTACT row .* node 99, which is not in the node table")
    elem = copy_edited(folder / "fricloop.frd.ref", tmp_path / "el.frd", 35, b"   16", b"   99")
    raises_naming(elem, "C3D8 element refers to node 99, which is not in the node table")


# ---------------------------------------------------------------- the registered reader


def test_registered_for_frd_files():
    reader = reader_for("case.frd")
    assert reader.name == "frd" and reader.read is frd.read


@needs_inp
def test_read_ascii_and_binary_histories_agree(ccx_runs):
    asc, bin_ = (frd.read(ccx_runs[j]) for j in ("asc", "bin"))
    np.testing.assert_array_equal(asc.surface.node_ids, bin_.surface.node_ids)
    assert asc.n_frames == bin_.n_frames == len(frd.parse(ccx_runs["asc"]).frames)
    np.testing.assert_allclose(asc.pressure, bin_.pressure, rtol=5.1e-6, atol=0)
    np.testing.assert_allclose(asc.slip, bin_.slip, rtol=1e-5, atol=1e-12)


@needs_inp
def test_read_builds_a_contact_history(shared_samples):
    history = frd.read(shared_samples / "calculix-tests/fricloop.frd.ref")
    frames = frd.parse(shared_samples / "calculix-tests/fricloop.frd.ref").frames
    assert history.n_frames == len(frames) == 39
    assert history.steps == [1, 2, 3, 4]
    np.testing.assert_array_equal(history.time, [f.time for f in frames])
    last = frames[-1]
    at = np.searchsorted(last.node_ids, history.surface.node_ids)
    np.testing.assert_array_equal(history.pressure[-1], last.pressure[at])


# ---------------------------------------------------------------- the numba row parser

ASCII_SAMPLES = sorted(
    p.relative_to(SAMPLE_OUTPUTS).as_posix()
    for p in SAMPLE_OUTPUTS.glob("*/*.frd")
    if b"\n -1" in p.read_bytes()[:100_000]
)


def data_row_runs(data: bytes) -> list[tuple[np.ndarray, int]]:
    """Every run of consecutive `` -1`` value rows of one length in ``data`` (node, result
    blocks), as (n, row bytes) uint8 arrays with their number of E12.5 values (I10 ids)."""
    runs = []
    for m in re.finditer(rb"(?:\n -1[^\n]*)+", data):
        lines = m.group().split(b"\n")[1:]
        for size in {len(line) for line in lines}:
            if size > 13 and (size - 13) % 12 == 0:  # -1, I10 id, E12.5 values
                rows = b"".join(line + b"\n" for line in lines if len(line) == size)
                runs.append(
                    (np.frombuffer(rows, np.uint8).reshape(-1, size + 1), (size - 13) // 12)
                )
    return runs


@pytest.mark.parametrize("name", ASCII_SAMPLES)
def test_numba_rows_equal_numpy_rows_on_sample_outputs(name):
    """The numba parser and numpy's decoding agree bit for bit on every data row of a real
    ccx file, and the numba one decodes nearly all of them itself."""
    runs = data_row_runs((SAMPLE_OUTPUTS / name).read_bytes())
    total = decoded = 0
    for rows, nval in runs:
        ids, vals, odd = parse_rows(rows, 10, nval)
        want_ids, want_vals = _frd_rows._text_rows(rows, 10)
        done = np.setdiff1d(np.arange(len(rows)), odd)
        np.testing.assert_array_equal(ids[done], want_ids[done])
        np.testing.assert_array_equal(vals[done].view(np.uint64), want_vals[done].view(np.uint64))
        got_ids, got_vals = _frd_rows._ascii_rows(rows.tobytes(), 10, nval)  # numba, numpy for odd
        np.testing.assert_array_equal(got_ids, want_ids)
        np.testing.assert_array_equal(got_vals.view(np.uint64), want_vals.view(np.uint64))
        total, decoded = total + len(rows), decoded + len(done)
    assert total > 1000 and decoded > 0.99 * total, (decoded, total)


#: E12.5 text: doubles with two-digit exponents formatted, or mantissa/exponent pairs in ccx's
#: form around the parser's exact range (|exponent - 5| <= 22)
E125 = st.one_of(
    st.floats(-9e99, 9e99).filter(lambda v: v == 0 or abs(v) >= 1e-99).map(lambda v: f"{v:12.5E}"),
    st.builds(
        lambda neg, mantissa, exp: (
            f"{'-' if neg else ' '}{mantissa // 100000}.{mantissa % 100000:05d}E{exp:+03d}"
        ),
        st.booleans(),
        st.integers(0, 999999),
        st.integers(-30, 30),
    ),  # fmt: skip
)


@settings(derandomize=True, max_examples=400, deadline=None)
@given(
    st.sampled_from([5, 10]),
    st.integers(1, 2**31 - 1),
    st.lists(st.one_of(E125, st.just(" 0.00000E+00")), min_size=1, max_size=6),
)
def test_row_parser_gives_python_float_of_e125_text(width, node, fields):
    """Node id (I5 or I10) and values of a row are int() and float() of its text, bit for bit
    (-0.0 included), whether the numba parser or numpy's fallback decodes them."""
    node %= 10**width
    row = f" -1{node:{width}d}{''.join(fields)}\n".encode()
    ids, vals = _frd_rows._ascii_rows(row * 2, width, len(fields))
    assert ids.tolist() == [node, node]
    want = np.array([float(f) for f in fields])
    np.testing.assert_array_equal(vals.view(np.uint64), np.tile(want.view(np.uint64), (2, 1)))


@settings(derandomize=True, max_examples=400, deadline=None)
@given(st.text(" 0123456789-+.(!", min_size=10, max_size=10), st.booleans())
def test_i10_id_field_is_int_of_its_text_or_left_to_numpy(field, zeros):
    """An I10 id field decoded at once (a word of 8 bytes and 2 bytes): ``int()`` of its text
    when it is blanks then digits, else the row is left to numpy (not decoded)."""
    values = " 0.00000E+00" if zeros else " 1.50000E-01"
    row = np.frombuffer(f" -1{field}{values}\n".encode(), np.uint8).reshape(1, -1)
    ids, vals, odd = parse_rows(row, 10, 1)
    digits = field.lstrip(" ")
    if digits and digits.isdigit():
        assert (ids[0], odd.size, vals[0, 0]) == (int(digits), 0, float(values))
    else:
        assert odd.tolist() == [0]


@pytest.mark.parametrize("name", ASCII_SAMPLES)
def test_ascii_frame_equals_decoded_rows_then_contact_frame(name):
    """The CONTACT rows of a real ccx file to a frame in one call (ASCII text decoded as it is
    compacted) give what the rows decoded first, then :func:`contact_frame`, give, bit for
    bit: a first block, one of the node list before (compact or not), and one of another; a
    piece with a row the numba parser leaves to numpy is left to the caller whole."""
    runs = [rows for rows, nval in data_row_runs((SAMPLE_OUTPUTS / name).read_bytes()) if nval == 6]
    if not runs:
        pytest.skip("no rows of six values")
    cols = np.array([3, 1, 2, 4, 5])  # COPEN CSLIP1 CSLIP2 CPRESS CSHEAR1 CSHEAR2
    for text in (run[i : i + 700] for run in runs for i in range(0, len(run), 700)):
        ids, vals = _frd_rows._ascii_rows(text.tobytes(), 10, 6)
        moving = (vals[:, 1] != 0) | (vals[:, 2] != 0)
        before = np.roll(moving, 1)  # rows that slid in the block before
        for before_ids, prior, compact in [
            (ids, np.zeros(len(ids), bool), True), (ids, before, True), (ids, before, False),
            (ids + 1, before, True), (ids[:0], before[:0], True),
        ]:  # fmt: skip
            want = contact_frame(
                ids, vals, np.zeros((0, 0), np.int32), cols, before_ids, prior, compact
            )
            got_ids = np.empty(len(text), np.int64)
            ok, got = ascii_frame(text, 10, 6, cols, got_ids, before_ids, prior, compact)
            assert ok == (not parse_rows(text, 10, 6)[2].size)  # no row left to numpy
            if not ok:
                continue
            np.testing.assert_array_equal(got_ids, ids)
            assert got[:3] == want[:3]
            for a, b in zip(got[3:], want[3:], strict=True):
                assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    bad = text.copy()
    bad[len(bad) // 2, 20] = ord("x")  # a value that is not a number: left to the caller
    assert not ascii_frame(bad, 10, 6, cols, np.empty(len(bad), np.int64), ids, before, True)[0]


def test_node_id_outside_int32_is_refused_by_the_lean_parse(tmp_path):
    """A node beyond int32 added to the node table (an I10 field holds up to 9,999,999,999;
    no element or CONTACT row refers to it): wearpost.read refuses it in one line naming the
    file, as the history's check words it."""
    src = SAMPLE_OUTPUTS / "retouch" / "retouch.frd"
    data = src.read_bytes()
    head = data.index(b"\n    2C") + 1
    n = header_count(data, b"2C")
    end = data.index(b"\n -3", head) + 1  # the node block's end line
    row = f" -1{MAX_NODE_ID + 1:10d}{0.0:12.5E}{0.0:12.5E}{0.0:12.5E}\n".encode()
    path = tmp_path / "beyond.frd"
    count = data[head : head + 36].replace(f"{n:12d}".encode(), f"{n + 1:12d}".encode())
    path.write_bytes(data[:head] + count + data[head + 36 : end] + row + data[end:])
    assert len(frd.parse(path).node_ids) == n + 1  # a whole parse keeps it
    with pytest.raises(WearpostError, match=rf"node id {MAX_NODE_ID + 1}, outside 1\.\.") as info:
        frd.read(path)
    assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value)


@settings(derandomize=True, max_examples=300, deadline=None)
@given(st.binary(max_size=40).map(lambda b: bytes(b"\n -3x"[c % 5] for c in b)))
def test_end_line_search_is_bytes_find(text):
    """The numba search for a block's end line finds what ``bytes.find`` finds."""
    assert end_line(np.frombuffer(text, np.uint8)) == text.find(b"\n -3")


def test_row_parser_leaves_malformed_rows_to_numpy_and_its_error():
    good = b" -1         7 1.00000E+00-2.50000E-03\n"
    for bad in (
        b" -1         7 1.00000E+00-2.5000xE-03\n",
        b" -2         7 1.00000E+00-2.50000E-03\n",
    ):
        assert parse_rows(np.frombuffer(good + bad, np.uint8).reshape(2, -1), 10, 2)[
            2
        ].tolist() == [1]
        with pytest.raises(ValueError):
            _frd_rows._ascii_rows(good + bad, 10, 2)


def test_skipped_block_with_a_wrong_row_count_is_searched(tmp_path, monkeypatch):
    """A DISP header whose row count is off: the seek past it finds no -3 line, so the block
    is searched for its end (in 7-byte chunks here) and the frames are the same."""
    src = SAMPLE_OUTPUTS / "pop" / "pop_recip.frd"
    data = src.read_bytes()
    at = data.index(b"\n -4  DISP")
    head = data.rindex(b"\n", 0, at) + 1  # the 100C line before it
    rows = data[head + 24 : head + 36]
    wrong = f"{int(rows) + 1:12d}".encode()
    edited = tmp_path / "edited.frd"
    edited.write_bytes(data[: head + 24] + wrong + data[head + 36 :])
    monkeypatch.setattr(_frd_parser, "_CHUNK", 7)
    assert_same_frames(frd.parse(edited).frames, frd.parse(src).frames, rtol=0)


def test_binary_element_of_unknown_type(sample_outputs, tmp_path):
    """The numba walk of a binary 3C block stops at a type code it does not know."""
    data = bytearray((sample_outputs / "sks" / "sks_eight_bin.frd").read_bytes())
    head = data.index(b"    3C")
    first = data.index(b"\n", head) + 1  # int32 id, type, group, material, node ids
    n = header_count(bytes(data), b"3C")
    per = 4 * (4 + 8)  # every element of this file is a C3D8 (type 1)
    assert struct.unpack_from("<i", data, first + 4 + per * (n // 2))[0] == 1
    struct.pack_into("<i", data, first + 4 + per * (n // 2), 99)
    path = tmp_path / "unknown.frd"
    path.write_bytes(bytes(data))
    raises_naming(path, f"malformed record at byte {head}: unknown element type code 99")


CONTACT_SAMPLES = ["sks/sks_eight.frd", "sks/sks_eight_bin.frd", "pop/pop_recip.frd"]
CONTACT_SAMPLES += ["retouch/retouch.frd", "basis/basis.frd", "knee/knee.frd", "hertz/hertz.frd"]


@pytest.mark.parametrize("name", CONTACT_SAMPLES)
def test_compact_frames_give_the_history_of_all_rows(sample_outputs, name):
    """read() keeps only the CONTACT rows that can change the history; the history is the
    one built from every row, exactly, and fewer rows are held."""
    from wearpost.readers._contact import contact_faces, history_from_frames

    path = sample_outputs / name
    full, compact = frd.parse(path), frd.parse(path, compact=True)
    faces = contact_faces(path, full.elements, full.frames)
    want = history_from_frames(path, full.node_ids, full.coordinates, faces, full.frames)
    got = frd.read(path)
    np.testing.assert_array_equal(got.surface.node_ids, want.surface.node_ids)
    for key in ("time", "step", "pressure", "slip", "shear"):
        np.testing.assert_array_equal(getattr(got, key), getattr(want, key), err_msg=key)
    rows = [sum(len(f.node_ids) for f in d.frames) for d in (compact, full)]
    assert rows[0] < rows[1]


@pytest.mark.parametrize(
    "name, deck",
    [("sks/sks_eight_bin.frd", "sks/sks_eight.inp"), ("sks/sks_eight.frd", "sks/sks_eight.inp"),
     ("retouch/retouch.frd", "retouch/retouch.inp")],
)  # fmt: skip
@pytest.mark.parametrize("piece", [256, 1 << 16])
def test_lean_read_in_pieces_gives_the_history_of_the_whole_mesh(
    sample_outputs, monkeypatch, name, deck, piece
):
    """read() never holds the whole mesh: node, element and CONTACT blocks are decoded in
    pieces (cut back to whole rows and elements), the elements near the contact are read
    again after the scan and only the surface's coordinates at the end. At any piece size the
    history, by the default surface and by a deck's *SURFACE, is the one built from the whole
    mesh, bit for bit, and the lean parse keeps fewer elements and no coordinates."""
    from wearpost.readers._contact import contact_faces, history_from_frames

    path, named = sample_outputs / name, f"{sample_outputs / deck}:BEARING"
    full = frd.parse(path)
    for name, size in (("_PIECE", piece), ("_ROWS", piece), ("_CHUNK", 4 * piece)):
        monkeypatch.setattr(_frd_parser, name, size)
    for surface in (None, named):
        faces = contact_faces(path, full.elements, full.frames, surface)
        want = history_from_frames(path, full.node_ids, full.coordinates, faces, full.frames)
        got = frd.read(path, surface=surface)
        for key in ("node_ids", "coordinates", "normals"):
            np.testing.assert_array_equal(getattr(got.surface, key), getattr(want.surface, key))
        assert got.surface.faces.keys() == want.surface.faces.keys()
        for ftype, conn in want.surface.faces.items():
            np.testing.assert_array_equal(got.surface.faces[ftype], conn)
        for key in ("time", "step", "pressure", "slip", "shear"):
            np.testing.assert_array_equal(getattr(got, key), getattr(want, key), err_msg=key)
    lean = frd.parse(path, compact=True, lean=True)
    np.testing.assert_array_equal(lean.node_ids, full.node_ids)
    assert lean.coordinates.shape == (0, 3) and list(lean.elements) == list(full.elements)
    assert sum(map(len, lean.elements.values())) < sum(map(len, full.elements.values()))


@pytest.mark.parametrize("name", ASCII_SAMPLES)
def test_numba_element_block_equals_line_by_line_decoding(name):
    data = (SAMPLE_OUTPUTS / name).read_bytes()
    start = data.index(b"\n", data.index(b"\n    3C") + 1) + 1  # after the 3C header
    body = data[start : data.index(b"\n -3", start) + 1]
    types, words, done = ascii_elements(np.frombuffer(body, np.uint8), 10, 10)
    assert done and len(types) == header_count(data, b"3C")
    want_types, want_words = _frd_rows._element_lines(body, 10, 10, len(types))
    np.testing.assert_array_equal(types, want_types)
    np.testing.assert_array_equal(words, want_words)


def test_element_block_in_another_form_is_decoded_line_by_line():
    """A type field with a blank after its digits is not ccx's form: the line-by-line decoding
    reads it as before (right-aligned with the blank as 0), and a stray line is an error."""
    head = b" -1         1    1    0    1\n"
    row = b" -2" + b"".join(f"{i:10d}".encode() for i in range(1, 9)) + b"\n"
    assert ascii_elements(np.frombuffer(head + row, np.uint8), 10, 10)[2]
    odd = head.replace(b"    1    0", b"   1     0")
    assert not ascii_elements(np.frombuffer(odd + row, np.uint8), 10, 10)[2]
    assert _frd_rows._element_lines(odd + row, 10, 10, 1)[0].tolist() == [10]
    with pytest.raises(ValueError, match="1 element records, the header says 1"):
        _frd_rows._element_lines(head + row + b" -3\n", 10, 10, 1)


def test_node_id_tests_by_table_and_by_search_agree():
    """_frd_rows._known tests node ids by a lookup table (dense ids) or a sorted search (sparse):
    the same answers, ids outside the table (negative, past its end) included."""
    used = np.array([[-1, 0, 3, 4], [5, 9, 10, 2**40]])
    want = [[False, False, True, False], [True, True, False, False]]
    for ids in (np.array([3, 5, 9]), np.array([3, 5, 9, 2**40 - 1])):  # dense, sparse
        assert _frd_rows._known(ids)(used).tolist() == want
    table = np.arange(1, 11)  # a dense node table holding the ids tested
    tested = np.array([[3, 4, 5], [9, 10, 1]])[:, :2]  # not contiguous
    assert _frd_rows._known(np.array([3, 5, 9]), table)(tested).tolist() == [[True, False]] * 2
    none = np.zeros(0, np.int64)  # no id, in a sparse table: nothing is known
    assert not _frd_rows._known(none, np.array([3, 2**40]))(used).any()


@pytest.mark.parametrize("size", [4, 8])
def test_contact_frame_of_unaligned_binary_records(size):
    """Binary CONTACT rows (int32 id, then float32 or float64 values: unaligned) in one call:
    the first non-finite value, the moving rows and the rows a compact frame keeps; float32
    rows also by their int32 words, all-zero rows undecoded, as the values give them."""
    dt = np.dtype([("id", "<i4"), ("v", f"<f{size}", 6)])  # COPEN CSLIP1 CSLIP2 CPRESS CSHEAR1/2
    rec = np.zeros(5, dt)
    rec["id"] = [10, 11, 12, 13, 14]
    rec["v"][0, 0] = -0.0  # a zero with a nonzero word
    rec["v"][1, 3] = 2.0  # pressed
    rec["v"][2, 1] = 1e-3  # sliding
    rec["v"][4, 5] = -1.0  # shear only
    cols = np.array([3, 1, 2, 4, 5])
    before = np.array([False, False, False, True, False])  # row 3 slid in the block before
    ids = rec["id"].astype(np.int64)

    def frame(compact, node_list=ids):
        data = b"x" + rec.tobytes()
        rows = np.frombuffer(data, dt, offset=1)
        assert not rows["v"].flags.aligned
        words = [np.zeros((0, 0), np.int32)]
        words += [np.frombuffer(data, "<i4", offset=1).reshape(5, 7)] if size == 4 else []
        out = [
            contact_frame(rows["id"], rows["v"], w, cols, node_list, before, compact) for w in words
        ]
        for other in out[1:]:  # the int32 words give what the values give
            np.testing.assert_equal(other, out[0])
        return out[0]

    same, first, count, moving, kept, p, s1, s2, shear = frame(True)
    assert same and (first, count) == (-1, 0)
    assert moving.tolist() == [False, False, True, False, False]
    assert kept.tolist() == [11, 12, 13, 14] and kept.dtype == np.int64
    assert p.tolist() == [2, 0, 0, 0] and shear.tolist() == [0, 0, 0, 1]
    assert s1.tolist() == [0, np.float64(rec["v"][2, 1]), 0, 0]
    assert frame(False)[4].tolist() == [10, 11, 12, 13, 14]
    other = frame(True, ids + 1)  # a new node list: every row
    assert not other[0] and other[4].tolist() == [10, 11, 12, 13, 14]
    rec["v"][3, 0] = np.inf
    rec["v"][4, 2] = np.nan
    assert frame(True)[1:3] == (3 * 6 + 0, 2)


@pytest.mark.parametrize("name", ["retouch/retouch.frd", "basis/basis.frd"])
def test_blank_node_and_element_counts_are_searched_in_small_chunks(tmp_path, monkeypatch, name):
    """2C/3C headers without a count (as cgx writes them): both blocks are read by 64-byte
    chunks up to their -3 line, wherever it falls, and give the same mesh and frames."""
    monkeypatch.setattr(_frd_parser, "_CHUNK", 7)  # the first chunk is 64 bytes, the others too
    src = SAMPLE_OUTPUTS / name
    data = src.read_bytes()
    for key in (b"\n    2C", b"\n    3C"):
        head = data.index(key) + 1
        data = data[: head + 24] + b" " * 12 + data[head + 36 :]
    blank = tmp_path / "blank.frd"
    blank.write_bytes(data)
    got, want = frd.parse(blank), frd.parse(src)
    np.testing.assert_array_equal(got.node_ids, want.node_ids)
    np.testing.assert_array_equal(got.coordinates, want.coordinates)
    np.testing.assert_array_equal(got.elements["C3D8"], want.elements["C3D8"])
    assert_same_frames(got.frames, want.frames, rtol=0)
