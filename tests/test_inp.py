"""The input deck reader: real ccx decks, a synthetic deck ccx also runs, and the errors."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from paths import SAMPLES, SHARED
from wearpost.readers.faces import boundary_faces, element_faces
from wearpost.readers.inp import (
    _node_rows,
    _numbers,
    blocks,
    node_lines,
    read_deck,
    split_surface,
    surface_faces,
)

from wearpost.errors import WearpostError
from wearpost.model import FACE_CORNERS, face_area_vectors

CCX_TESTS = SHARED / "calculix-tests"
SAMPLE_DECKS = sorted(SAMPLES.glob("*/*.inp"))
needs_ccx = pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX ccx is not installed")


def xyz(deck, ids):
    """Coordinates of node ids."""
    order = np.argsort(deck.node_ids)
    return deck.coordinates[order[np.searchsorted(deck.node_ids, ids, sorter=order)]]


def area_vectors(deck, faces):
    """{face type: (M, 3) area vectors} of faces given as node ids."""
    out = {}
    for ftype, conn in faces.items():
        local = {ftype: np.arange(conn.size).reshape(conn.shape)}
        (out[ftype],) = face_area_vectors(xyz(deck, conn.ravel()), local)
    return out


def owner_centroids(deck, faces):
    """{face type: (M, 3) centroid of the element that each face belongs to}."""
    owner = {}
    for etype, (_, conn) in deck.elements.items():
        centroid = xyz(deck, conn).mean(axis=1)
        for k in range(1, 7):
            try:
                ftype, nodes = element_faces(etype, conn, k)
            except WearpostError:
                break  # no face k on this element type
            for key, c in zip(map(frozenset, nodes.tolist()), centroid, strict=True):
                owner[key] = c
    return {
        ft: np.array([owner[frozenset(f)] for f in conn.tolist()]) for ft, conn in faces.items()
    }


def check_outward_boundary(deck, faces):
    """Every face is a boundary face of the deck's mesh and its normal leaves its element."""
    boundary = boundary_faces({t: conn for t, (_, conn) in deck.elements.items()})
    outer = {frozenset(f) for conn in boundary.values() for f in conn.tolist()}
    owners = owner_centroids(deck, faces)
    for ftype, conn in faces.items():
        assert {frozenset(f) for f in conn.tolist()} <= outer, "a face inside the mesh"
        centre = xyz(deck, conn[:, : FACE_CORNERS[ftype]]).mean(axis=1)
        avec = area_vectors(deck, {ftype: conn})[ftype]
        assert (np.einsum("ij,ij->i", avec, centre - owners[ftype]) > 0).all()


def contact_pairs(deck_path):
    """(slave, master) surface names of the deck's *CONTACT PAIR blocks."""
    pairs = []
    for block in blocks(deck_path):
        if block.keyword == "CONTACT PAIR":
            pairs += [tuple(v.strip().upper() for v in line.split(",")[:2]) for line in block.data]
    return pairs


def centroid_and_normal(deck, faces):
    """Area-weighted centroid and summed area vector of a set of faces."""
    avec = area_vectors(deck, faces)
    centre = {ft: xyz(deck, c[:, : FACE_CORNERS[ft]]).mean(axis=1) for ft, c in faces.items()}
    avec_all = np.concatenate(list(avec.values()))
    area = np.linalg.norm(avec_all, axis=1)
    where = np.concatenate(list(centre.values()))
    return (where * area[:, None]).sum(axis=0) / area.sum(), avec_all.sum(axis=0)


# ---- real decks ---------------------------------------------------------------------------

#: the face count of every *SURFACE, as the decks list them (one element each, or a set of one)
CCX_SURFACES = {
    "contact18.inp": ({"SMAST": 1, "SSLAV": 1}, "quad"),
    "cubesmortar.inp": ({"SMAST": 1, "SSLAV": 1}, "quad8"),
    "fricloop.inp": ({"SMAST": 1, "SSLAV": 1}, "quad"),
}


@pytest.mark.skipif(
    not CCX_TESTS.is_dir(),
    reason="the CalculiX test decks of the public solver samples (../shared/samples) are not "
    "here: README, 'Tests that need more than a clone'",
)
@pytest.mark.parametrize("name", sorted(CCX_SURFACES))
def test_ccx_test_decks(name):
    path = CCX_TESTS / name
    counts, ftype = CCX_SURFACES[name]
    deck = read_deck(path)
    assert sorted(deck.surfaces) == sorted(counts)
    faces = {s: surface_faces(path, s) for s in counts}
    for surface, count in counts.items():
        assert list(faces[surface]) == [ftype]
        assert len(faces[surface][ftype]) == count
        check_outward_boundary(deck, faces[surface])
    (pair,) = contact_pairs(path)
    for this, other in (pair, pair[::-1]):  # each face looks at the other body
        here, normal = centroid_and_normal(deck, faces[this])
        there = owner_centroids(deck, faces[other])[ftype].mean(axis=0)
        assert normal @ (there - here) > 0


@pytest.mark.skipif(not SAMPLE_DECKS, reason="no sample_outputs/*/*.inp yet")
@pytest.mark.parametrize("path", SAMPLE_DECKS, ids=lambda p: p.parent.name + "/" + p.name)
def test_sample_decks_bearing_faces_the_counterface(path):
    deck = read_deck(path)
    assert sum(len(c) for c in surface_faces(path, "BEARING").values()) > 0
    pairs = contact_pairs(path)  # BEARING, or one slave surface per compartment (the knee)
    assert pairs, "no *CONTACT PAIR"
    for slave, master in pairs:
        faces = surface_faces(path, slave)
        check_outward_boundary(deck, faces)
        _, normal = centroid_and_normal(deck, faces)
        _, master_normal = centroid_and_normal(deck, deck.surface_faces(master))
        # the two surfaces of a contact pair face each other (opposite mean outward normals)
        assert normal @ master_normal < 0, f"{slave} faces away from its counterface"
        unit = {
            ft: a / np.linalg.norm(a, axis=1, keepdims=True)
            for ft, a in area_vectors(deck, faces).items()
        }
        mean = normal / np.linalg.norm(normal)
        assert all((u @ mean > 0).all() for u in unit.values()), slave


# ---- a synthetic deck with the features the reader must handle ----------------------------

NX, NY = 3, 2  # C3D8 block cells, one layer, unit cells, z in [0, 1]


def nid(i, j, k):
    return 1 + i + (NX + 1) * (j + (NY + 1) * k)


#: a C3D20 unit cube at x in [4, 5], nodes 25..44 in ccx order
HEX20 = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
HEX20_EDGES = [(1, 2), (2, 3), (3, 4), (4, 1), (5, 6), (6, 7), (7, 8), (8, 5)]
HEX20_EDGES += [(1, 5), (2, 6), (3, 7), (4, 8)]
TOP_NODES_HEX20 = [29, 30, 31, 32, 37, 38, 39, 40]  # corners 5-8, mid-edges 13-16
MAIN = """\
** a synthetic deck: lower-case keywords, includes, generated sets
*heading
wearpost reader test

*node, nset=Nall
*include, input=mesh/nodes.txt
*include, input=mesh/elements.inp
*elset, elset=Top, generate
1, 6
*nset, nset=TopN, generate
13, 24, 1
*nset, nset=bottom, generate
1, 12
*nset, nset=bottom
25, 26, 27, 28,
33, 34, 35, 36
*surface, name=Bearing
TOP, S2
7, s2
*surface, name=Bearing Nodes, type=NODE
topn
{hex20_top}
*boundary
bottom, 1, 3
*material, name=PE
*elastic
1000., 0.3
*solid section, elset=Eall, material=PE
*step
*static
*dsload
bearing, P, 2.
*node print, nset=BOTTOM, totals=only
RF
*end step
"""


def write_deck(tmp_path: Path) -> Path:
    nodes = [
        f"{nid(i, j, k)}, {i:.1f}, {j:.1f}, {k:.1f}"
        for k in range(2)
        for j in range(NY + 1)
        for i in range(NX + 1)
    ]
    corners = np.array(HEX20, dtype=float)
    mids = [(corners[a - 1] + corners[b - 1]) / 2 for a, b in HEX20_EDGES]
    for n, (x, y, z) in enumerate(np.vstack([corners, mids]), start=25):
        nodes.append(f"{n}, {x + 4:.1f}, {y:.1f}, {z:.1f}")
    elements = ["** the block", "*element, type=C3D8, elset=Eall"]
    for e, (j, i) in enumerate(((j, i) for j in range(NY) for i in range(NX)), start=1):
        bottom = [nid(i, j, 0), nid(i + 1, j, 0), nid(i + 1, j + 1, 0), nid(i, j + 1, 0)]
        top = [nid(i, j, 1), nid(i + 1, j, 1), nid(i + 1, j + 1, 1), nid(i, j + 1, 1)]
        elements.append(", ".join(map(str, [e, *bottom, *top])))
    elements += ["*Element, Type=c3d20, ELSET=EALL"]  # 16 numbers, then the last 5 nodes
    elements += ["7, " + ", ".join(map(str, range(25, 40))) + ",", "   40, 41, 42, 43, 44"]
    (tmp_path / "mesh").mkdir()
    (tmp_path / "mesh" / "nodes.txt").write_text("\n".join(nodes) + "\n")
    (tmp_path / "mesh" / "elements.inp").write_text("\n".join(elements) + "\n")
    deck = tmp_path / "deck.inp"
    deck.write_text(MAIN.format(hex20_top="\n".join(map(str, TOP_NODES_HEX20))))
    return deck


def test_synthetic_deck(tmp_path):
    path = write_deck(tmp_path)
    deck = read_deck(path)
    assert len(deck.node_ids) == 24 + 20
    assert {t: c.shape for t, (_, c) in deck.elements.items()} == {
        "C3D8": (6, 8),
        "C3D20": (1, 20),
    }
    np.testing.assert_array_equal(deck.elements["C3D20"][1][0], np.arange(25, 45))
    np.testing.assert_array_equal(deck.elsets["TOP"], np.arange(1, 7))
    np.testing.assert_array_equal(deck.nsets["TOPN"], np.arange(13, 25))
    assert sorted(deck.nsets["BOTTOM"]) == [*range(1, 13), 25, 26, 27, 28, 33, 34, 35, 36]
    assert sorted(deck.surfaces) == ["BEARING", "BEARINGNODES"]

    faces = surface_faces(path, "bearing")
    expected = {
        frozenset([nid(i, j, 1), nid(i + 1, j, 1), nid(i + 1, j + 1, 1), nid(i, j + 1, 1)])
        for i in range(NX)
        for j in range(NY)
    }
    assert {frozenset(f) for f in faces["quad"].tolist()} == expected
    assert [set(f) for f in faces["quad8"].tolist()] == [set(TOP_NODES_HEX20)]
    for avec in area_vectors(deck, faces).values():
        np.testing.assert_allclose(avec, np.tile([0.0, 0.0, 1.0], (len(avec), 1)))
    quad8 = xyz(deck, faces["quad8"][0])
    np.testing.assert_allclose(quad8[4:], (quad8[:4] + np.roll(quad8[:4], -1, axis=0)) / 2)

    by_nodes = surface_faces(path, "BEARING NODES")
    assert {t: {frozenset(f) for f in c.tolist()} for t, c in by_nodes.items()} == {
        t: {frozenset(f) for f in c.tolist()} for t, c in faces.items()
    }
    for avec in area_vectors(deck, by_nodes).values():
        np.testing.assert_allclose(avec[:, 2], 1.0)


@needs_ccx
@pytest.mark.ccx
def test_ccx_runs_the_synthetic_deck_and_loads_the_same_faces(tmp_path):
    """The deck is valid ccx input, and ccx's *DSLOAD on BEARING is p * sum of area vectors."""
    path = write_deck(tmp_path)
    run = subprocess.run(
        ["ccx", "-i", "deck"], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0 and "ERROR" not in run.stdout, run.stdout[-2000:]
    dat = (tmp_path / "deck.dat").read_text()
    (total,) = re.findall(r"total force \(fx,fy,fz\) for set BOTTOM.*\n\s*\n(.*)", dat)
    deck = read_deck(path)
    _, normal = centroid_and_normal(deck, surface_faces(path, "BEARING"))
    # ccx reports the reactions at the fixed bottom nodes: they balance the load p * A * (-n)
    np.testing.assert_allclose(np.array(total.split(), dtype=float), 2.0 * normal, atol=1e-9)


def test_abaqus_keyword_continuation_lines(tmp_path):
    path = tmp_path / "abaqus.inp"
    path.write_text(
        "*NODE\n"
        + "".join(f"{i + 1}, {x}, {y}, {z}\n" for i, (x, y, z) in enumerate(HEX20))
        + "*ELEMENT, TYPE=C3D8,\n   ELSET=ONE\n1, 1, 2, 3, 4, 5, 6, 7, 8\n"
        + "*NSET, NSET=TOP\n5, 6, 7, 8\n*SURFACE, NAME=TOP,\nTYPE=NODE\nTOP\n"
        + "*SURFACE,\n NAME=SIDE\nONE, S3\n"
    )
    deck = read_deck(path)
    np.testing.assert_array_equal(deck.elsets["ONE"], [1])
    assert {frozenset(f) for f in deck.surface_faces("TOP")["quad"].tolist()} == {
        frozenset({5, 6, 7, 8})
    }
    (side,) = deck.surface_faces("side")["quad"].tolist()
    assert set(side) == {1, 2, 5, 6}  # S3 is the y = 0 face
    np.testing.assert_allclose(area_vectors(deck, {"quad": np.array([side])})["quad"], [[0, -1, 0]])


def test_blocks_tokenizer(tmp_path):
    path = tmp_path / "t.inp"
    path.write_text('** c\n*Solid  Section, ELSET=E, material="PE 1"\n\n1.,\n*Step,nlgeom\n')
    (section, step) = list(blocks(path))
    assert section.keyword == "SOLID SECTION"
    assert section.params == {"ELSET": "E", "MATERIAL": "PE 1"}
    assert section.data == ["1.,"] and section.line == 2 and section.source == path
    assert step.keyword == "STEP" and step.params == {"NLGEOM": ""}


def decimal_texts(rng: np.random.Generator, count: int) -> list[str]:
    """Decimal numbers as decks write them: signs, leading and trailing zeros, a point
    anywhere or none, E/e exponents, up to 19 digits."""
    texts = []
    for _ in range(count):
        digits = "".join(rng.choice(list("0123456789"), size=rng.integers(1, 20)))
        point = rng.integers(0, len(digits) + 2)
        text = digits if point > len(digits) else digits[:point] + "." + digits[point:]
        if rng.random() < 0.4:
            text += rng.choice(["E", "e"]) + rng.choice(["", "+", "-"]) + str(rng.integers(0, 40))
        texts.append(rng.choice(["", "-", "+"]) + text)
    return texts


def test_node_rows_give_the_doubles_of_float():
    """Every coordinate numpy's parser reads is float() of its text, bit for bit."""
    texts = decimal_texts(np.random.default_rng(12), 20000)
    lines = "".join(f"{i + 1}, {x}, 0, -0\n" for i, x in enumerate(texts))
    ids, xyz = _node_rows(lines)
    assert ids.tolist() == list(range(1, len(texts) + 1))
    want = np.array([float(text) for text in texts])
    assert xyz[:, 0].tobytes() == want.tobytes()
    assert np.signbit(xyz[:, 2]).all() and (xyz[:, 1] == 0).all()


@pytest.mark.parametrize(
    "text",
    ["1, 2, 3", "1, 2, 3, 4,", "1, 2 3, 4, 5", "1,, 2, 3", "1x, 2, 3, 4", "1.5, 2, 3, 4",
     "1, inf, 0, 0", "1, 1_0, 0, 0", "1, 2\u00e9, 0, 0", "1, 2, 3, 4"],
)  # fmt: skip
def test_node_rows_leave_other_text_to_the_fallback(text):
    assert (_node_rows(text + "\n") is None) == (text != "1, 2, 3, 4")


def test_numbers_read_integers_or_leave_them_to_the_fallback():
    assert _numbers(" 1,2\t,+3,-4, 5 ", np.int64).tolist() == [1, 2, 3, -4, 5]
    for bad in ["1.0", "2e3", "1_0", "x", "9" * 19, "-"]:
        assert _numbers(f"1, {bad}, 2", np.int64) is None, bad


def test_odd_layouts_read_as_the_plain_deck(tmp_path):
    """CRLF, tabs, blank and comment lines inside the data, trailing commas, missing and extra
    fields, an *INCLUDE in mid-block and numbers beyond the kernels' fast path (read line by
    line) give the deck that the plain layout gives."""
    plain = (
        "*NODE, NSET=ALL\n1, 0, 0, 0\n2, 1, 0, 0\n3, 1, 1, 0\n4, 0, 1, 0\n"
        "5, 0, 0, 1\n6, 1, 0, 1\n7, 1, 1, 1\n8, 0, 1, 1\n9, 2.5, 0, 0\n"
        "*ELEMENT, TYPE=C3D8, ELSET=E\n1, 1, 2, 3, 4, 5, 6, 7, 8\n"
        "*NSET, NSET=TOP\n5, 6, 7, 8\n*SURFACE, NAME=S\nE, S2\n1, S1\n"
    )
    (tmp_path / "more.inp").write_text("\t7, 1, 1, 1.\n8,0,1,1\n")
    odd = (
        "*NODE, NSET=ALL\r\n1, 0\r\n\r\n2, 1.0E0, 0, 0,\r\n** a comment\r\n"
        "3, 1, 1, 0, 99\r\n 4 , 0 , 1 , 0\r\n5, 0, 0, 1000000000000000000000E-21\r\n"
        "6, 1, 0, 1\r\n*INCLUDE, INPUT=more.inp\r\n9, 25000000000000000000000e-22\r\n"
        "*ELEMENT, TYPE=C3D8, ELSET=E\r\n1, 1, 2, 3, 4,\r\n5, 6, 7, 8\r\n"
        "*NSET, NSET=TOP\r\n5, 6,\r\n7, 8,\r\n*SURFACE, NAME=S\r\nE, S2\r\n 1 ,S1 \r\n"
    )
    (tmp_path / "plain.inp").write_text(plain)
    (tmp_path / "odd.inp").write_bytes(odd.encode())
    a, b = read_deck(tmp_path / "plain.inp"), read_deck(tmp_path / "odd.inp")
    for name in ("node_ids", "coordinates"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), strict=True)
    for mine, theirs in [(a.elsets, b.elsets), (a.nsets, b.nsets)]:
        assert list(mine) == list(theirs)
        for key in mine:
            np.testing.assert_array_equal(mine[key], theirs[key], strict=True)
    np.testing.assert_array_equal(a.elements["C3D8"][1], b.elements["C3D8"][1], strict=True)
    assert a.surfaces == b.surfaces
    assert node_lines(tmp_path / "odd.inp") == {
        tmp_path / "odd.inp": {2: 1, 4: 2, 6: 3, 7: 4, 8: 5, 9: 6, 11: 9},
        tmp_path / "more.inp": {1: 7, 2: 8},
    }


# ---- errors -------------------------------------------------------------------------------


SHELL = "*ELEMENT, TYPE=S4, ELSET=SH\n2, 5, 6, 7, 8\n"


def one_element_deck(tmp_path: Path, etype: str, surface: str, extra: str = "") -> Path:
    corners = HEX20 if etype == "C3D8" else [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    path = tmp_path / "one.inp"
    path.write_text(
        "*NODE\n"
        + "".join(f"{i + 1}, {x}, {y}, {z}\n" for i, (x, y, z) in enumerate(corners))
        + f"*ELEMENT, TYPE={etype}, ELSET=E\n1, "
        + ", ".join(str(i + 1) for i in range(len(corners)))
        + f"\n{extra}*SURFACE, NAME=BEARING\n{surface}\n*SURFACE, NAME=Other\nE, S1\n"
    )
    return path


def test_missing_deck(tmp_path):
    path = tmp_path / "nope.inp"
    with pytest.raises(WearpostError, match="no such deck") as err:
        surface_faces(path, "BEARING")
    assert err.value.source == str(path)


def test_unknown_surface_lists_the_deck_surfaces(tmp_path):
    path = one_element_deck(tmp_path, "C3D8", "E, S2")
    with pytest.raises(WearpostError, match=r"no \*SURFACE named 'bear' .*: BEARING, OTHER\)"):
        surface_faces(path, "bear")


@pytest.mark.parametrize(
    ("etype", "surface", "extra", "message"),
    [
        ("C3D8", "E, S7", "", "surface BEARING: face S7 does not exist on C3D8 elements"),
        ("C3D4", "1, S5", "", r"face S5 does not exist on C3D4 elements \(S1..S4\)"),
        ("C3D8", "99, S2", "", "element 99 is not a solid element of the deck"),
        ("C3D8", "TOPS, S2", "", "refers to element set 'TOPS', which the deck does not"),
        ("C3D8", "E, SPOS", "", "face label 'SPOS' of 'E' is not a solid element face"),
        ("C3D8", "E", "", r"face label '\(none\)'"),
        ("C3D8", "2, S1", SHELL, "element 2 is not a solid element of the deck"),
    ],
)
def test_surface_errors(tmp_path, etype, surface, extra, message):
    path = one_element_deck(tmp_path, etype, surface, extra)
    with pytest.raises(WearpostError, match=message) as err:
        surface_faces(path, "BEARING")
    assert err.value.source == str(path)


def test_a_face_listed_twice_is_one_face(tmp_path):
    # (ccx would load it twice: *DSLOAD on such a surface gives twice the force on that face)
    path = one_element_deck(tmp_path, "C3D8", "E, S2\n1, S2\nE, S4")
    faces = surface_faces(path, "BEARING")["quad"]
    assert sorted(map(sorted, faces.tolist())) == [[2, 3, 6, 7], [5, 6, 7, 8]]


def test_shell_elements_are_skipped(tmp_path):
    path = one_element_deck(tmp_path, "C3D8", "E, S2", SHELL)
    assert list(read_deck(path).elements) == ["C3D8"]
    assert len(surface_faces(path, "BEARING")["quad"]) == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("*INCLUDE, INPUT=missing.inp\n", "no such include file"),
        ("*NODE\n1, 0, 0, zero\n", r"bad number in the \*NODE block of line 1, at line 2"),
        ("*NODE\n1, 0, 0, 0\n,\n", r"\*NODE block of line 1, at line 3: no node id"),
        ("*NODE\n1, 0, 0, 0\n\n2" + "0" * 20 + "\n", r"\*NODE block .* at line 4: .* out of range"),
        ("*ELEMENT, TYPE=C3D4\n1, 1, 2,\n3, 4.0\n", r"\*ELEMENT block of line 1, at line 3"),
        ("*NSET, NSET=N, GENERATE\n1, 9, 0\n", r"\*NSET block of line 1, at line 2"),
        ("*ELEMENT, TYPE=C3D8\n1, 2, 3\n", "3 numbers do not make whole elements"),
        ("*ELEMENT, ELSET=E\n1, 2, 3\n", "without TYPE="),
        ("*ELSET, ELSET=A\nB\n", "includes the undefined set 'B'"),
        ("*NODE\n1, 0, 0, 0\n*SURFACE, NAME=N, TYPE=NODE\n1\n", "no boundary face"),
        ("*SURFACE, NAME=N\n", "surface N lists no elements or nodes"),
        ("*ELSET, ELSET=E\n*SURFACE, NAME=N\nE, S1\n", "the deck has no solid elements"),
        ("*SURFACE, NAME=N, TYPE=CUTTING\n1\n", "wearpost reads TYPE=ELEMENT or NODE"),
    ],
)
def test_deck_errors(tmp_path, text, message):
    path = tmp_path / "bad.inp"
    path.write_text(text)
    with pytest.raises(WearpostError, match=message):
        surface_faces(path, "N")


def test_include_cycle(tmp_path):
    path = tmp_path / "loop.inp"
    path.write_text("*INCLUDE, INPUT=loop.inp\n")
    with pytest.raises(WearpostError, match="nested too deeply"):
        read_deck(path)


@pytest.mark.parametrize(("text", "parts"), [
    ("runs/a/knee.inp:BEARING", ("runs/a/knee.inp", "BEARING")),
    (r"C:\runs\knee.inp:BEARING", (r"C:\runs\knee.inp", "BEARING")),  # the last colon
    ("ASSEMBLY_SLAVE", (None, "ASSEMBLY_SLAVE")),  # a .fil slave surface: no deck
    (":BEARING", ("", "BEARING")),
    ("knee.inp:", ("knee.inp", "")),
])  # fmt: skip
def test_split_surface(text, parts):
    assert split_surface(text) == parts
