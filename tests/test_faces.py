"""Face topology of CalculiX solid elements: orientation, closure, boundary, and ccx itself."""

from __future__ import annotations

import re
import shutil
import subprocess
from itertools import permutations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from wearpost.readers.faces import (
    boundary_faces,
    boundary_faces_on,
    element_faces,
    element_set_faces,
)

from wearpost.errors import WearpostError

# Reference elements in CalculiX node order (ccx manual, element pages): corners, then the
# mid-edge nodes of these corner pairs (1-based), in the manual's numbering.
CORNERS = {
    "hex": [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)],
    "tet": [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)],
    "wedge": [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (0, 1, 1)],
}
EDGES = {
    "hex": [(1, 2), (2, 3), (3, 4), (4, 1), (5, 6), (6, 7), (7, 8), (8, 5)]
    + [(1, 5), (2, 6), (3, 7), (4, 8)],
    "tet": [(1, 2), (2, 3), (3, 1), (1, 4), (2, 4), (3, 4)],
    "wedge": [(1, 2), (2, 3), (3, 1), (4, 5), (5, 6), (6, 4), (1, 4), (2, 5), (3, 6)],
}
#: type -> (family, quadratic, number of faces, total face area, volume) of the unit element
TYPES = {
    "C3D8": ("hex", False, 6, 6.0, 1.0),
    "C3D8R": ("hex", False, 6, 6.0, 1.0),
    "C3D8I": ("hex", False, 6, 6.0, 1.0),
    "C3D20": ("hex", True, 6, 6.0, 1.0),
    "C3D20R": ("hex", True, 6, 6.0, 1.0),
    "C3D4": ("tet", False, 4, 1.5 + np.sqrt(3) / 2, 1 / 6),
    "C3D10": ("tet", True, 4, 1.5 + np.sqrt(3) / 2, 1 / 6),
    "C3D6": ("wedge", False, 5, 3 + np.sqrt(2), 0.5),
    "C3D15": ("wedge", True, 5, 3 + np.sqrt(2), 0.5),
}
NODES_PER_FACE = {"triangle": 3, "triangle6": 6, "quad": 4, "quad8": 8}


def reference(family: str, quadratic: bool) -> np.ndarray:
    """Node coordinates of the unit element, row i = ccx node i + 1."""
    xyz = np.array(CORNERS[family], dtype=float)
    if quadratic:
        mids = [(xyz[a - 1] + xyz[b - 1]) / 2 for a, b in EDGES[family]]
        xyz = np.vstack([xyz, mids])
    return xyz


def area_vectors(xyz: np.ndarray, ftype: str, faces: np.ndarray) -> np.ndarray:
    """Area vectors of the faces' corner polygons (right-hand rule)."""
    corners = xyz[faces[:, : 3 if ftype.startswith("triangle") else 4]]
    return 0.5 * np.cross(corners, np.roll(corners, -1, axis=1)).sum(axis=1)


def corner_centroids(xyz: np.ndarray, ftype: str, faces: np.ndarray) -> np.ndarray:
    return xyz[faces[:, : 3 if ftype.startswith("triangle") else 4]].mean(axis=1)


def all_faces(etype: str, conn: np.ndarray) -> list[tuple[str, np.ndarray]]:
    return [element_faces(etype, conn, k) for k in range(1, TYPES[etype][2] + 1)]


@pytest.mark.parametrize("etype", list(TYPES))
def test_faces_of_the_reference_element(etype):
    family, quadratic, n_faces, area, volume = TYPES[etype]
    xyz = reference(family, quadratic)
    conn = np.arange(1, len(xyz) + 1)[None, :]  # node ids are 1-based labels
    x = np.vstack([np.full(3, np.nan), xyz])  # x[id]
    centroid = xyz[: len(CORNERS[family])].mean(axis=0)
    total_area = div_volume = 0.0
    closure = np.zeros(3)
    seen = set()
    for ftype, face in all_faces(etype, conn):
        assert face.shape == (1, NODES_PER_FACE[ftype])
        assert ftype in (("triangle6", "quad8") if quadratic else ("triangle", "quad"))
        avec = area_vectors(x, ftype, face)[0]
        fc = corner_centroids(x, ftype, face)[0]
        assert avec @ (fc - centroid) > 0, "normal points into the element"
        nc = 3 if ftype.startswith("triangle") else 4
        corners = x[face[0, :nc]]
        for j, mid in enumerate(face[0, nc:]):  # mid-edge node of corners j, j+1 (meshio)
            np.testing.assert_allclose(x[mid], (corners[j] + corners[(j + 1) % nc]) / 2)
        total_area += np.linalg.norm(avec)
        div_volume += fc[0] * avec[0]
        closure += avec
        seen.add(frozenset(face[0].tolist()))
    assert len(seen) == n_faces
    assert set().union(*seen) == set(range(1, len(xyz) + 1))  # every node is on some face
    assert total_area == pytest.approx(area)
    assert div_volume == pytest.approx(volume)
    np.testing.assert_allclose(closure, 0, atol=1e-12)


@settings(deadline=None)
@given(
    etype=st.sampled_from(sorted(TYPES)),
    matrix=st.lists(st.floats(-1, 1), min_size=9, max_size=9),
    shift=st.lists(st.floats(-10, 10), min_size=3, max_size=3),
)
def test_faces_stay_outward_under_affine_maps(etype, matrix, shift):
    family, quadratic, _, _, volume = TYPES[etype]
    a = np.eye(3) * 2 + np.reshape(matrix, (3, 3))
    det = np.linalg.det(a)
    if det < 0:
        a[:, 0] *= -1  # keep the element right-handed, as ccx requires
        det = -det
    assume(det > 0.1)
    x = np.vstack([np.full(3, np.nan), reference(family, quadratic) @ a.T + shift])
    conn = np.arange(1, len(x))[None, :]
    centroid = x[1 : len(CORNERS[family]) + 1].mean(axis=0)
    div_volume = 0.0
    for ftype, face in all_faces(etype, conn):
        avec = area_vectors(x, ftype, face)[0]
        fc = corner_centroids(x, ftype, face)[0]
        assert avec @ (fc - centroid) > 0
        div_volume += fc[1] * avec[1]
    assert div_volume == pytest.approx(det * volume)


def test_type_names_are_case_insensitive_and_variants_share_topology():
    conn = np.arange(1, 9)[None, :] + 100 * np.arange(3)[:, None]
    for k in range(1, 7):
        ftype, ref = element_faces("C3D8", conn, k)
        for name in ("c3d8r", "C3D8I", " c3d8 "):
            other_type, other = element_faces(name, conn, k)
            assert other_type == ftype
            np.testing.assert_array_equal(other, ref)
        assert ref.shape == (3, 4)
        np.testing.assert_array_equal(ref[1] - ref[0], 100)  # row per element


@pytest.mark.parametrize(
    ("etype", "nodes", "face", "message"),
    [
        ("C3D8", 8, 0, "face S0 does not exist"),
        ("C3D8", 8, 7, "face S7 does not exist on C3D8"),
        ("C3D4", 4, 5, "S1..S4"),
        ("C3D6", 6, 6, "S1..S5"),
        ("C3D20", 8, 1, "C3D20 elements have 20 nodes"),
        ("S4", 4, 1, "has no solid faces"),
    ],
)
def test_element_faces_errors(etype, nodes, face, message):
    with pytest.raises(WearpostError, match=message):
        element_faces(etype, np.arange(1, nodes + 1)[None, :], face)


# ---- structured blocks --------------------------------------------------------------------

#: hex corners of a unit cell in ccx order, as grid offsets
CELL = np.array(CORNERS["hex"], dtype=int)


def kuhn_tets() -> list[list[int]]:
    """The 6 tets (local hex corner indices, right-handed) along the cell diagonal 1-7."""
    index = {tuple(c): i for i, c in enumerate(CELL)}
    tets = []
    for axes in permutations(range(3)):
        path = [np.zeros(3, dtype=int)]
        for a in axes:
            path.append(path[-1] + np.eye(3, dtype=int)[a])
        tet = [index[tuple(p)] for p in path]
        p = CELL[tet]
        if np.linalg.det(p[1:] - p[0]) < 0:
            tet[1], tet[2] = tet[2], tet[1]
        tets.append(tet)
    return tets


#: local hex corners of the two wedges of a cell (split along the bottom diagonal 1-3)
WEDGES = [[0, 1, 2, 4, 5, 6], [0, 2, 3, 4, 6, 7]]
LINEAR = {"hex": "C3D8", "tet": "C3D4", "wedge": "C3D6"}
QUADRATIC = {"hex": "C3D20", "tet": "C3D10", "wedge": "C3D15"}


def block(shape, spacing, families, quadratic=False):
    """A structured block: node coordinates (row = id) and {ccx type: connectivity}.

    ``families`` gives each (i, j) column of cells its element family.
    """
    nx, ny, nz = shape
    grid = np.stack(np.meshgrid(*(np.arange(n + 1) for n in shape), indexing="ij"), axis=-1)
    coords = grid.reshape(-1, 3) * np.asarray(spacing)
    node = np.arange(coords.shape[0]).reshape(nx + 1, ny + 1, nz + 1) + 1
    cells = {"hex": [], "tet": [], "wedge": []}
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                corners = [node[i + a, j + b, k + c] for a, b, c in CELL]
                family = families[i][j]
                parts = {"hex": [list(range(8))], "tet": kuhn_tets(), "wedge": WEDGES}[family]
                cells[family] += [[corners[p] for p in part] for part in parts]
    xyz = np.vstack([np.full(3, np.nan), coords])
    elements = {}
    for family, conn in cells.items():
        if not conn:
            continue
        conn = np.array(conn)
        if quadratic:
            conn, xyz = add_mid_nodes(conn, xyz, family)
        elements[(QUADRATIC if quadratic else LINEAR)[family]] = conn
    return xyz, elements


def add_mid_nodes(conn, xyz, family):
    """Append shared mid-edge nodes to linear elements (ccx edge order)."""
    pairs = np.array(EDGES[family]) - 1
    ends = np.sort(conn[:, pairs], axis=2).reshape(-1, 2)  # (E * edges, 2)
    unique, inverse = np.unique(ends, axis=0, return_inverse=True)
    mids = len(xyz) + inverse.reshape(len(conn), len(pairs))
    xyz = np.vstack([xyz, xyz[unique].mean(axis=1)])
    return np.hstack([conn, mids]), xyz


def outer_faces(xyz, elements):
    faces = boundary_faces(elements)
    avec = {ft: area_vectors(xyz, ft, f) for ft, f in faces.items()}
    cent = {ft: corner_centroids(xyz, ft, f) for ft, f in faces.items()}
    return faces, avec, cent


@pytest.mark.parametrize(("family", "quadratic", "count"), [
    ("hex", False, 24), ("hex", True, 24), ("tet", False, 48), ("tet", True, 48),
])  # fmt: skip
def test_boundary_of_a_2x2x2_block(family, quadratic, count):
    length = 3.0
    xyz, elements = block((2, 2, 2), (1.5, 1.5, 1.5), [[family] * 2] * 2, quadratic)
    faces, avec, cent = outer_faces(xyz, elements)
    assert sum(len(f) for f in faces.values()) == count
    assert sum(np.linalg.norm(a, axis=1).sum() for a in avec.values()) == pytest.approx(
        6 * length**2
    )
    for ftype, f in faces.items():
        on_wall = (np.isclose(xyz[f], 0) | np.isclose(xyz[f], length)).all(axis=1)  # (M, 3)
        assert on_wall.any(axis=1).all(), "an interior face was returned"
        unit = avec[ftype] / np.linalg.norm(avec[ftype], axis=1, keepdims=True)
        outward = np.where(np.isclose(cent[ftype], length), 1.0, 0.0) - np.isclose(cent[ftype], 0)
        np.testing.assert_allclose(unit, outward, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    shape=st.tuples(*[st.integers(1, 4)] * 3),
    spacing=st.tuples(*[st.floats(0.1, 10)] * 3),
    kind=st.sampled_from(["hex", "tet", "wedge", "mixed"]),
    quadratic=st.booleans(),
    data=st.data(),
)
def test_boundary_of_random_blocks_is_closed(shape, spacing, kind, quadratic, data):
    nx, ny, nz = shape
    if kind == "mixed":  # hex and wedge columns share their vertical quad faces
        pick = st.sampled_from(["hex", "wedge"])
        families = [[data.draw(pick) for _ in range(ny)] for _ in range(nx)]
    else:
        families = [[kind] * ny for _ in range(nx)]
    xyz, elements = block(shape, spacing, families, quadratic)
    faces, avec, cent = outer_faces(xyz, elements)
    allvec = np.concatenate(list(avec.values()))
    size = np.prod(np.multiply(shape, spacing))
    scale = max(spacing) ** 2 * max(shape) ** 2
    np.testing.assert_allclose(allvec.sum(axis=0), 0, atol=1e-9 * scale)
    volume = sum((cent[ft][:, 2] * avec[ft][:, 2]).sum() for ft in faces)
    assert volume == pytest.approx(size, rel=1e-9)
    per_top = {"hex": 1, "tet": 2, "wedge": 2}
    tops = sum(per_top[f] for column in families for f in column)
    sides = (nx * nz + ny * nz) * (2 if kind == "tet" else 1)
    assert len(allvec) == 2 * tops + 2 * sides


def test_boundary_skips_non_solid_types():
    xyz, elements = block((1, 1, 1), (1, 1, 1), [["hex"]])
    shells = {"S4": np.array([[1, 2, 3, 4]]), "B31": np.array([[1, 2]])}
    faces = boundary_faces({**elements, **shells})
    assert list(faces) == ["quad"] and len(faces["quad"]) == 6
    assert boundary_faces(shells) == {}
    assert boundary_faces({}) == {}


@pytest.mark.parametrize(("family", "quadratic", "count"), [
    ("hex", False, 4), ("hex", True, 4), ("tet", False, 8), ("wedge", True, 8),
])  # fmt: skip
def test_boundary_faces_on_the_top_nodes_are_the_top_faces(family, quadratic, count):
    xyz, elements = block((2, 2, 2), (1.5, 1.5, 1.5), [[family] * 2] * 2, quadratic)
    top = np.flatnonzero(np.isclose(xyz[:, 2], 3.0))  # row = node id
    faces = boundary_faces_on(elements, top)
    assert sum(len(f) for f in faces.values()) == count
    for ftype, f in faces.items():
        avec = area_vectors(xyz, ftype, f)
        unit = avec / np.linalg.norm(avec, axis=1, keepdims=True)
        np.testing.assert_allclose(unit, [[0, 0, 1]] * len(f), atol=1e-12)
    everything = boundary_faces_on(elements, np.arange(len(xyz)))
    assert everything.keys() == boundary_faces(elements).keys()
    for ftype, f in boundary_faces(elements).items():
        np.testing.assert_array_equal(everything[ftype], f)
    assert boundary_faces_on(elements, top[:2]) == {}


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(["hex", "tet", "wedge", "mixed"]),
    quadratic=st.booleans(),
    data=st.data(),
)
def test_boundary_faces_on_is_the_boundary_filtered_by_nodes(kind, quadratic, data):
    """The corner pre-filter of boundary_faces_on changes nothing: same faces, same order."""
    families = [[data.draw(st.sampled_from(["hex", "wedge"])) if kind == "mixed" else kind
                 for _ in range(2)] for _ in range(3)]  # fmt: skip
    xyz, elements = block((3, 2, 2), (1.0, 1.0, 1.0), families, quadratic)
    mask = data.draw(st.lists(st.booleans(), min_size=len(xyz), max_size=len(xyz)))
    nodes = np.flatnonzero(np.array(mask) | (xyz[:, 0] > 2.5))  # the x = 3 wall and more
    expected = {}
    for ftype, f in boundary_faces(elements).items():
        if np.isin(f, nodes).all(axis=1).any():
            expected[ftype] = f[np.isin(f, nodes).all(axis=1)]
    got = boundary_faces_on(elements, nodes)
    assert got.keys() == expected.keys()
    for ftype, f in expected.items():
        np.testing.assert_array_equal(got[ftype], f, strict=True)


def test_boundary_of_two_separate_elements_and_shared_faces():
    conn = np.array([[1, 2, 3, 4, 5, 6, 7, 8], [5, 6, 7, 8, 9, 10, 11, 12]])  # stacked in z
    faces = boundary_faces({"C3D8": conn})["quad"]
    assert len(faces) == 10
    assert not any(set(f) == {5, 6, 7, 8} for f in faces.tolist())


# ---- the solver decides the face numbers --------------------------------------------------

CCX_TYPES = ["C3D8", "C3D20", "C3D4", "C3D10", "C3D6", "C3D15"]


def test_element_set_faces_keeps_a_shared_face_once_in_its_first_order():
    conn = np.array([[1, 2, 3, 4, 5, 6, 7, 8], [5, 6, 7, 8, 9, 10, 11, 12]])  # stacked in z
    elements = {"C3D8": (np.array([10, 20]), conn)}
    faces = element_set_faces(elements, [20, 10, 20], [1, 2, 2])  # 20 S1 = 10 S2: shared
    np.testing.assert_array_equal(
        faces["quad"], [element_faces("C3D8", conn[1:], 1)[1][0], [9, 10, 11, 12]]
    )
    with pytest.raises(WearpostError, match="^element 30 is not a solid element of the mesh$"):
        element_set_faces(elements, [10, 30], [1, 1])
    with pytest.raises(WearpostError, match="^face S7 does not exist on C3D8"):
        element_set_faces(elements, [10], [7])
    with pytest.raises(WearpostError, match="^the file has no solid elements$"):
        element_set_faces({}, [10], [1], "the file")


def ccx_pressure_resultants(tmp_path, etype, pressure):
    """Pressure ``pressure`` on each face S1..Sn of the unit element, run through ccx.

    ccx reports as RF only the internal forces at fixed nodes: a load on a fixed node is lost.
    So the element is copied once per node, each copy fixed everywhere but at that node; the
    reactions of all copies together balance the whole load of the face. Returns the total
    reaction of each face's copies, which equals pressure * area * outward normal.
    """
    family, quadratic, n_faces, _, _ = TYPES[etype]
    xyz = reference(family, quadratic)
    nn = len(xyz)
    lines = ["*NODE"]
    elements, fixed = [], {k: [] for k in range(1, n_faces + 1)}
    for k in range(1, n_faces + 1):
        for free in range(nn):
            e = len(elements) + 1
            ids = (e - 1) * nn + np.arange(1, nn + 1)
            lines += [
                f"{i}, {x:.3f}, {y:.3f}, {z:.3f}" for i, (x, y, z) in zip(ids, xyz, strict=True)
            ]
            elements.append((e, k, ids))
            fixed[k] += [int(i) for j, i in enumerate(ids) if j != free]
    lines.append(f"*ELEMENT, TYPE={etype}, ELSET=EALL")
    for e, _, ids in elements:
        row = [str(e)] + [str(i) for i in ids]
        lines += [", ".join(row[:16]) + ",", ", ".join(row[16:])] if nn > 15 else [", ".join(row)]
    for k, nodes in fixed.items():
        lines.append(f"*NSET, NSET=FIX{k}")
        lines += [", ".join(map(str, nodes[i : i + 10])) for i in range(0, len(nodes), 10)]
    lines += ["*BOUNDARY"] + [f"FIX{k}, 1, 3" for k in fixed]
    lines += ["*MATERIAL, NAME=M", "*ELASTIC", "1000., 0.3"]
    lines += ["*SOLID SECTION, ELSET=EALL, MATERIAL=M", "*STEP", "*STATIC", "*DLOAD"]
    lines += [f"{e}, P{k}, {pressure}" for e, k, _ in elements]
    for k in fixed:
        lines += [f"*NODE PRINT, NSET=FIX{k}, TOTALS=ONLY", "RF"]
    lines.append("*END STEP")
    (tmp_path / "faces.inp").write_text("\n".join(lines) + "\n")
    run = subprocess.run(
        ["ccx", "-i", "faces"], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0 and "ERROR" not in run.stdout, run.stdout[-2000:]
    dat = (tmp_path / "faces.dat").read_text()
    totals = re.findall(r"total force \(fx,fy,fz\) for set FIX(\d+).*\n\s*\n(.*)", dat)
    return {int(k): np.array(v.split(), dtype=float) for k, v in totals}


@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX ccx is not installed")
@pytest.mark.ccx
@pytest.mark.parametrize("etype", CCX_TYPES)
def test_face_numbers_and_normals_match_ccx(tmp_path, etype):
    family, quadratic, n_faces, _, _ = TYPES[etype]
    pressure = 2.0
    reaction = ccx_pressure_resultants(tmp_path, etype, pressure)
    assert sorted(reaction) == list(range(1, n_faces + 1))
    x = np.vstack([np.full(3, np.nan), reference(family, quadratic)])
    conn = np.arange(1, len(x))[None, :]
    for k, (ftype, face) in enumerate(all_faces(etype, conn), start=1):
        expected = pressure * area_vectors(x, ftype, face)[0]  # p A n, n outward
        np.testing.assert_allclose(reaction[k], expected, atol=1e-6, err_msg=f"face S{k}")
