#!/usr/bin/env python3
"""Regenerate wearpost's CalculiX sample outputs: write each deck, run ccx, keep .inp/.frd/.dat.

    python sample_outputs/regenerate.py                 # all cases
    python sample_outputs/regenerate.py hertz basis     # named cases only
    python sample_outputs/regenerate.py --write-only    # write the decks, do not run ccx
    python sample_outputs/regenerate.py --summary [case ...]   # print a check of existing .frd

Every deck is written from the parameters below with structured numpy meshes (no mesher, so a
rerun gives the same deck byte for byte). Each case runs `ccx -i JOB` in its own folder; the
.inp, .frd and .dat are kept, every other ccx file (.sta, .cvg, .12d, spooles.out, ...) is
deleted. The wall time of each run and the values a test may check (derived from the imposed
motion or from Hertz theory, not from the solver output) go to sample_outputs/expected.json.
See sample_outputs/README.md for what each case models.

Units: mm, N, MPa (N/mm^2), s (pseudo-time of *STATIC steps).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CCX = os.environ.get("CCX", "ccx")

# UHMWPE (GUR 1050-like, linear elastic) and the counterface (CoCr; rigid through *RIGID BODY)
E_PE, NU_PE = 940.0, 0.46
E_COCR, NU_COCR = 210000.0, 0.3

# -------------------------------------------------------------------------------------------
# Mesh model: nodes merged by coordinates, C3D8 tensor-grid blocks, C3D4 sphere caps, and
# hanging-node equations where a fine block meets a coarser one (3:1 in-plane refinement).
# -------------------------------------------------------------------------------------------


class Model:
    """A growing mesh: nodes (merged when coincident), elements, sets, surfaces, equations."""

    def __init__(self, tol: float = 1e-7):
        self.xyz: list[tuple[float, float, float]] = []
        self._key: dict[tuple[int, int, int], int] = {}
        self.tol = tol
        self.elements: list[tuple[str, int, tuple[int, ...], str]] = []  # type, id, nodes, elset
        self.elsets: dict[str, list[int]] = {}
        self.nsets: dict[str, list[int]] = {}
        self.blocks: list[dict] = []  # tensor-grid hex blocks, for the hanging-node search
        self.equations: list[tuple[int, int, list[tuple[int, int, float]]]] = []

    # nodes -------------------------------------------------------------------------------
    def node(self, p, merge: bool = True) -> int:
        p = tuple(float(v) for v in p)
        key = tuple(int(round(v / self.tol)) for v in p)
        if merge and key in self._key:
            return self._key[key]
        self.xyz.append(p)
        nid = len(self.xyz)
        if merge:
            self._key[key] = nid
        return nid

    def coords(self) -> np.ndarray:
        return np.asarray(self.xyz)

    # elements ----------------------------------------------------------------------------
    def element(self, etype: str, nodes, elset: str) -> int:
        eid = len(self.elements) + 1
        self.elements.append((etype, eid, tuple(int(n) for n in nodes), elset))
        self.elsets.setdefault(elset, []).append(eid)
        return eid

    def hex_block(
        self, xs, ys, zs, elset: str, skip=None, name: str = "", merge: bool = True
    ) -> dict:
        """C3D8 elements on the tensor grid xs x ys x zs (ascending), without the cells for
        which skip(xc, yc, zc) (cell centre) is true. Returns the block with its node and
        element id arrays (0 where absent)."""
        xs, ys, zs = (np.asarray(v, float) for v in (xs, ys, zs))
        nx, ny, nz = len(xs), len(ys), len(zs)
        keep = np.ones((nx - 1, ny - 1, nz - 1), bool)
        if skip is not None:
            for i in range(nx - 1):
                for j in range(ny - 1):
                    for k in range(nz - 1):
                        c = (xs[i : i + 2].mean(), ys[j : j + 2].mean(), zs[k : k + 2].mean())
                        keep[i, j, k] = not skip(*c)
        nid = np.zeros((nx, ny, nz), int)
        eid = np.zeros((nx - 1, ny - 1, nz - 1), int)
        # nodes ordered k (bottom to top), j, i so that ids run along x fastest
        for k in range(nz):
            for j in range(ny):
                for i in range(nx):
                    used = keep[max(i - 1, 0) : i + 1, max(j - 1, 0) : j + 1, max(k - 1, 0) : k + 1]
                    if used.any():
                        nid[i, j, k] = self.node((xs[i], ys[j], zs[k]), merge=merge)
        for k in range(nz - 1):
            for j in range(ny - 1):
                for i in range(nx - 1):
                    if keep[i, j, k]:
                        n = nid
                        conn = (
                            n[i, j, k],
                            n[i + 1, j, k],
                            n[i + 1, j + 1, k],
                            n[i, j + 1, k],
                            n[i, j, k + 1],
                            n[i + 1, j, k + 1],
                            n[i + 1, j + 1, k + 1],
                            n[i, j + 1, k + 1],
                        )
                        eid[i, j, k] = self.element("C3D8", conn, elset)
        blk = dict(name=name, xs=xs, ys=ys, zs=zs, nid=nid, eid=eid)
        self.blocks.append(blk)
        return blk

    def sphere_cap(self, centre, radius: float, xs, ys, elset: str, apex_height: float) -> dict:
        """A rigid-counterface cap: the lower surface z = cz - sqrt(R^2 - r^2) over the plan
        grid xs x ys, split into triangles (diagonals alternating, checkerboard) and each
        triangle joined to one apex node apex_height above the pole: C3D4 elements whose
        face S1 (nodes 1-2-3) is the spherical surface (outward normal pointing down)."""
        cx, cy, cz = centre
        xs, ys = np.asarray(xs, float), np.asarray(ys, float)
        nid = np.zeros((len(xs), len(ys)), int)
        for j, y in enumerate(ys):
            for i, x in enumerate(xs):
                r2 = (x - cx) ** 2 + (y - cy) ** 2
                nid[i, j] = self.node((x, y, cz - math.sqrt(radius**2 - r2)), merge=False)
        apex = self.node((cx, cy, cz - radius + apex_height), merge=False)
        faces = self.tet_cap(nid, apex, elset)
        nodes = sorted(set(nid.ravel().tolist()) | {apex})
        return dict(nid=nid, apex=apex, faces=faces, nodes=nodes)

    def tet_cap(self, nid: np.ndarray, apex: int, elset: str) -> list[tuple[int, str]]:
        """C3D4 elements joining each triangle of the node grid nid (i, j) (two per cell,
        diagonals alternating, checkerboard) to the apex node; returns their faces S1 (nodes
        1-2-3: the grid surface, outward normal pointing away from the apex)."""
        X = self.coords()
        faces = []
        for j in range(nid.shape[1] - 1):
            for i in range(nid.shape[0] - 1):
                a, b, c, d = nid[i, j], nid[i + 1, j], nid[i + 1, j + 1], nid[i, j + 1]
                tris = [(a, b, c), (a, c, d)] if (i + j) % 2 == 0 else [(a, b, d), (b, c, d)]
                for t in tris:
                    p = X[np.array(t) - 1]
                    vol = np.dot(np.cross(p[1] - p[0], p[2] - p[0]), X[apex - 1] - p[0])
                    if vol < 0:
                        t = (t[0], t[2], t[1])
                    e = self.element("C3D4", (*t, apex), elset)
                    faces.append((e, "S1"))
        return faces

    # hanging nodes -----------------------------------------------------------------------
    def hanging_equations(self, fine: dict, coarse: dict, fixed=None):
        """Equations u_h = sum w_i u_i for every node of block `fine` that lies on a face or
        edge of a cell of block `coarse` without being one of the coarse nodes (a hanging
        node). w are the trilinear shape functions of that coarse cell at the node, so the
        fine mesh follows the coarse faces exactly. Dofs that a symmetry condition fixes
        (fixed(xyz) -> set of dofs) get no equation."""
        X = self.coords()
        cn = set(coarse["nid"][coarse["nid"] > 0].tolist())
        xs, ys, zs, ceid = coarse["xs"], coarse["ys"], coarse["zs"], coarse["eid"]
        tol = 1e-6

        def cells(v, lines):
            out = []
            for i in range(len(lines) - 1):
                if lines[i] - tol <= v <= lines[i + 1] + tol:
                    out.append(i)
            return out

        done = {h for h, _, _ in self.equations}
        for h in sorted(set(fine["nid"][fine["nid"] > 0].tolist()) - cn - done):
            p = X[h - 1]
            found = None
            for i in cells(p[0], xs):
                for j in cells(p[1], ys):
                    for k in cells(p[2], zs):
                        if ceid[i, j, k] > 0:
                            found = (i, j, k)
                            break
                    if found:
                        break
                if found:
                    break
            if found is None:
                continue
            i, j, k = found
            xi = np.clip(
                (p - [xs[i], ys[j], zs[k]])
                / [xs[i + 1] - xs[i], ys[j + 1] - ys[j], zs[k + 1] - zs[k]],
                0,
                1,
            )
            terms = []
            for di in (0, 1):
                for dj in (0, 1):
                    for dk in (0, 1):
                        w = (
                            (xi[0] if di else 1 - xi[0])
                            * (xi[1] if dj else 1 - xi[1])
                            * (xi[2] if dk else 1 - xi[2])
                        )
                        if w > 1e-9:
                            terms.append((int(coarse["nid"][i + di, j + dj, k + dk]), w))
            for dof in (1, 2, 3):
                if fixed is not None and dof in fixed(p):
                    continue
                self.equations.append((h, dof, [(n, dof, w) for n, w in terms]))

    def resolve_chains(self):
        """Substitute dependent dofs that appear as masters of other equations."""
        dep = {(h, d): terms for h, d, terms in self.equations}
        for _ in range(10):
            changed = False
            new = []
            for h, d, terms in self.equations:
                out: dict[tuple[int, int], float] = {}
                for n, dd, w in terms:
                    if (n, dd) in dep:
                        changed = True
                        for n2, d2, w2 in dep[(n, dd)]:
                            out[(n2, d2)] = out.get((n2, d2), 0.0) + w * w2
                    else:
                        out[(n, dd)] = out.get((n, dd), 0.0) + w
                new.append((h, d, [(n, dd, w) for (n, dd), w in out.items()]))
            self.equations = new
            dep = {(h, d): terms for h, d, terms in self.equations}
            if not changed:
                return
        raise RuntimeError("hanging-node equations do not resolve")

    def nested_blocks(self, levels, elset: str, fixed=None) -> list[dict]:
        """Hex blocks from fine to coarse: levels = [(xs, ys, zs), ...]. Level i leaves out its
        cells inside the bounding box of level i-1, and the nodes of level i-1 on that box
        are tied to level i by hanging-node equations."""
        blocks = []
        for i, (xs, ys, zs) in enumerate(levels):
            skip = None
            if i > 0:
                fx, fy, fz = levels[i - 1]
                box = (min(fx), max(fx), min(fy), max(fy), min(fz), max(fz))

                def skip(x, y, z, b=box):
                    return b[0] < x < b[1] and b[2] < y < b[3] and b[4] < z < b[5]

            blocks.append(self.hex_block(xs, ys, zs, elset, skip=skip, name=f"level{i}"))
        for i in range(1, len(blocks)):
            self.hanging_equations(blocks[i - 1], blocks[i], fixed)
        self.resolve_chains()
        return blocks

    # deck text ---------------------------------------------------------------------------
    def nodes_text(self, nset: str = "NALL") -> str:
        lines = [f"*NODE, NSET={nset}"]
        lines += [f"{i + 1:d}, {p[0]:.9g}, {p[1]:.9g}, {p[2]:.9g}" for i, p in enumerate(self.xyz)]
        return "\n".join(lines)

    def elements_text(self) -> str:
        lines = []
        last = None
        for etype, eid, nodes, elset in self.elements:
            if (etype, elset) != last:
                lines.append(f"*ELEMENT, TYPE={etype}, ELSET={elset}")
                last = (etype, elset)
            lines.append(f"{eid:d}, " + ", ".join(str(n) for n in nodes))
        return "\n".join(lines)

    def equations_text(self) -> str:
        if not self.equations:
            return ""
        lines = ["*EQUATION"]
        for h, dof, terms in self.equations:
            allt = [(h, dof, 1.0)] + [(n, d, -w) for n, d, w in terms]
            lines.append(str(len(allt)))
            for c in range(0, len(allt), 4):
                lines.append(", ".join(f"{n:d}, {d:d}, {w:.10g}" for n, d, w in allt[c : c + 4]))
        return "\n".join(lines)


def id_list(keyword: str, ids, per_line: int = 16) -> str:
    ids = [int(i) for i in ids]
    lines = [keyword]
    for c in range(0, len(ids), per_line):
        lines.append(", ".join(str(i) for i in ids[c : c + per_line]) + ",")
    return "\n".join(lines)


def surface_text(name: str, faces) -> str:
    return "\n".join([f"*SURFACE, NAME={name}, TYPE=ELEMENT"] + [f"{e:d}, {s}" for e, s in faces])


def top_faces(blk: dict, level: int = -1, where=None) -> list[tuple[int, str]]:
    """Faces S2 (the +z face, nodes 5-8) of the top cell layer of a hex block."""
    eid = blk["eid"][:, :, level]
    out = []
    for j in range(eid.shape[1]):
        for i in range(eid.shape[0]):
            if eid[i, j] > 0:
                xc = blk["xs"][i : i + 2].mean()
                yc = blk["ys"][j : j + 2].mean()
                if where is None or where(xc, yc):
                    out.append((int(eid[i, j]), "S2"))
    return out


def block_nodes(blk: dict, where) -> list[int]:
    xs, ys, zs, nid = blk["xs"], blk["ys"], blk["zs"], blk["nid"]
    out = []
    for k in range(len(zs)):
        for j in range(len(ys)):
            for i in range(len(xs)):
                if nid[i, j, k] > 0 and where(xs[i], ys[j], zs[k]):
                    out.append(int(nid[i, j, k]))
    return out


def data_lines(card: str, items: list[str], per_line: int) -> str:
    """A keyword card and its data items, per_line to a line."""
    rows = [", ".join(items[c : c + per_line]) for c in range(0, len(items), per_line)]
    return "\n".join([card, *rows])


def amplitude_text(name: str, t, v) -> str:
    """An *AMPLITUDE of (time, value) pairs, four to a line."""
    pairs = [f"{a:.10g}, {b:.10g}" for a, b in zip(t, v, strict=True)]
    return data_lines(f"*AMPLITUDE, NAME={name}", pairs, 4)


def time_points_text(name: str, times) -> str:
    """A *TIME POINTS set (step times), six to a line."""
    return data_lines(f"*TIME POINTS, NAME={name}", [f"{t:.10g}" for t in times], 6)


def materials_text(pe_elsets, rigid_elsets) -> str:
    out = [
        "** ---- materials: UHMWPE linear elastic; counterface CoCr (made rigid below)",
        "*MATERIAL, NAME=UHMWPE",
        "*ELASTIC",
        f"{E_PE:g}, {NU_PE:g}",
        "*MATERIAL, NAME=COCR",
        "*ELASTIC",
        f"{E_COCR:g}, {NU_COCR:g}",
    ]
    for s in pe_elsets:
        out.append(f"*SOLID SECTION, ELSET={s}, MATERIAL=UHMWPE")
    for s in rigid_elsets:
        out.append(f"*SOLID SECTION, ELSET={s}, MATERIAL=COCR")
    return "\n".join(out)


def contact_text(
    slave: str,
    master: str,
    k_pen: float,
    mu: float | None,
    stick: float,
    interaction: str = "PE_COCR",
) -> str:
    out = [
        f"** ---- contact: surface-to-surface, slave = polyethylene {slave},",
        "**      master = counterface",
        "**      linear pressure-overclosure penalty (slope in N/mm^3)",
        f"*CONTACT PAIR, INTERACTION={interaction}, TYPE=SURFACE TO SURFACE",
        f"{slave}, {master}",
        f"*SURFACE INTERACTION, NAME={interaction}",
        "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
        f"{k_pen:g}",
    ]
    if mu is not None:
        out += [
            "**      Coulomb friction mu, stick slope (N/mm^3); needed for CSLIP output",
            "*FRICTION",
            f"{mu:g}, {stick:g}",
        ]
    return "\n".join(out)


def counterface_parts(
    name: str,
    nodes,
    faces,
    ref: int,
    rotn: int,
    pe_elset: str,
    bearing,
    p: dict,
    equations=(),
    note=(),
) -> list[str]:
    """Deck parts of the rigid counterface NAME (master NAME_SURF) against BEARING (slave):
    its node sets, materials, *RIGID BODY, both surfaces and the contact pair."""
    return [
        id_list(f"*NSET, NSET={name}", nodes),
        f"*NSET, NSET={name}_REF\n{ref},",
        f"*NSET, NSET={name}_ROT\n{rotn},",
        *equations,
        materials_text([pe_elset], [name]),
        f"*RIGID BODY, NSET={name}, REF NODE={ref}, ROT NODE={rotn}",
        *note,
        surface_text("BEARING", bearing),
        surface_text(f"{name}_SURF", faces),
        contact_text("BEARING", f"{name}_SURF", p["k_pen"], p["mu"], p["stick"]),
    ]


def output_text(
    binary: bool,
    node_u: bool = False,
    node_nset: str | None = None,
    freq: int | str = 1,
    contact_nset: str | None = None,
) -> str:
    """Output cards; contact_nset limits the CONTACT rows to that node set (an NSET on
    *CONTACT FILE/OUTPUT is not in the 2.20 manual but is honoured: without it every node of
    every element gets a row). freq: every freq-th increment, or the name of a *TIME POINTS
    set (output at those times only)."""
    kind = "OUTPUT" if binary else "FILE"
    when = when_text(freq)
    out = []
    if node_u:
        extra = f", NSET={node_nset}" if node_nset else ""
        out += [f"*NODE {kind}, {when}{extra}", "U"]
    cset = f", NSET={contact_nset}" if contact_nset else ""
    out += [f"*CONTACT {kind}, {when}{cset}", "CDIS, CSTR"]
    return "\n".join(out)


def when_text(freq: int | str) -> str:
    """An output card's FREQUENCY=n, or TIME POINTS=NAME for a *TIME POINTS set's name."""
    return f"TIME POINTS={freq}" if isinstance(freq, str) else f"FREQUENCY={freq}"


def print_text(slave: str, master: str, refset: str | None, freq: int | str = 1) -> str:
    when = when_text(freq)
    out = [f"*CONTACT PRINT, SLAVE={slave}, MASTER={master}, TOTALS=ONLY, {when}", "CF"]
    if refset:
        out += [f"*NODE PRINT, NSET={refset}, {when}", "U, RF"]
    return "\n".join(out)


def rot(axis: str, deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "z":
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    raise ValueError(axis)


def hertz(F: float, R: float, E: float = E_PE, nu: float = NU_PE) -> dict:
    Es = E / (1 - nu**2)
    a = (3 * F * R / (4 * Es)) ** (1 / 3)
    return dict(
        E_star=Es, a=a, p0=3 * F / (2 * math.pi * a**2), delta=a**2 / R, p_mean=F / (math.pi * a**2)
    )


def lines(a: float, b: float, h: float) -> np.ndarray:
    n = int(round((b - a) / h))
    assert abs(n * h - (b - a)) < 1e-9, (a, b, h)
    return np.linspace(a, b, n + 1)


def step_text(
    title: str,
    inc: float,
    period: float,
    body: str,
    inc_max: int = 1000,
    nlgeom: bool = True,
    sizes: tuple[float, float] | None = None,
) -> str:
    """A *STATIC step of fixed increments inc (DIRECT), or, with sizes = (smallest,
    largest), ccx's own incrementation from inc (what *TIME POINTS output needs: ccx then
    ends an increment at every time point)."""
    card = f"*STEP, NLGEOM, INC={inc_max}" if nlgeom else f"*STEP, INC={inc_max}"
    static = ["*STATIC, DIRECT", f"{inc:.10g}, {period:.10g}"]
    if sizes:
        static = ["*STATIC", f"{inc:.10g}, {period:.10g}, {sizes[0]:.10g}, {sizes[1]:.10g}"]
    return "\n".join([f"** ==== {title}", card, *static, body, "*END STEP"])


def deck(parts) -> str:
    return "\n".join(p for p in parts if p) + "\n"


# -------------------------------------------------------------------------------------------
# Case 1: sks -- simplified knee simulator, sphere on block, one figure-eight cycle
# -------------------------------------------------------------------------------------------

SKS = dict(
    R=25.0,  # sphere radius (mm)
    F=500.0,  # normal load (N)
    mu=0.07,
    stick=5.0e3,
    k_pen=5.0e3,  # soft enough that the 0.4 mm facets of the cap (sag 0.0008 mm) do not
    # show in CPRESS (penetration at 60 MPa: 0.012 mm)
    ap=5.5,  # anterior-posterior (global y) translation amplitude (mm)
    ie_deg=5.0,  # internal-external rotation amplitude about the vertical axis (deg)
    axis_y=-20.0,  # the vertical rotation axis passes through (0, axis_y): 20 mm posterior
    n_frames=32,  # output frames of the cycle step (equal time intervals)
    n_sub=8,  # solver increments per output frame (ccx freezes the slave-master
    # match within an increment, so sliding needs increments << a)
    n_load=2,  # increments of the load-up step
    overclosure=0.002,  # initial interference of the sphere pole with the block top (mm)
    h=0.6,  # element edge in the refined patch (mm)
    patch_x=4.5,
    patch_y=9.0,  # refined patch |x| <= 4.5, |y| <= 9 (covers the contact path)
    fine_z=(-1.2, -0.6, 0.0),  # two 0.6 mm element layers in the patch
    outer_x=(8.0, 13.0),
    outer_y=(13.0, 18.0),  # coarse lines outside the patch (+-)
    coarse_z=(-10.0, -5.5, -3.0, -1.2, 0.0),
    cap_half=3.6,
    cap_h=0.4,  # sphere cap plan half-width and grid step (mm)
)


def sks_motion(t, p=SKS):
    """Imposed sphere motion at cycle time t in [0, 1]: AP translation u(t) of the reference
    point and rotation theta(t) about the vertical axis through it."""
    u = p["ap"] * np.sin(2 * np.pi * t)
    th = math.radians(p["ie_deg"]) * np.sin(4 * np.pi * t)
    return u, th


def sks_contact_point(t, p=SKS):
    """Where the sphere's lowest point (the contact centre) is on the fixed block top."""
    u, th = sks_motion(t, p)
    ay = p["axis_y"]
    x = -(0.0 - ay) * np.sin(th)
    y = ay + u + (0.0 - ay) * np.cos(th)
    return x, y


def build_sks(binary: bool, p=SKS) -> str:
    m = Model()
    px, py, h = p["patch_x"], p["patch_y"], p["h"]
    hc = 3 * h
    xf, yf = lines(-px, px, h), lines(-py, py, h)
    xc = np.r_[-np.array(p["outer_x"][::-1]), lines(-px, px, hc), np.array(p["outer_x"])]
    yc = np.r_[-np.array(p["outer_y"][::-1]), lines(-py, py, hc), np.array(p["outer_y"])]
    fine, coarse = m.nested_blocks([(xf, yf, p["fine_z"]), (xc, yc, p["coarse_z"])], "BLOCK")
    bearing = top_faces(fine)
    bottom = block_nodes(coarse, lambda x, y, z: abs(z - p["coarse_z"][0]) < 1e-9)
    R = p["R"]
    zc = R - p["overclosure"]
    cap = m.sphere_cap(
        (0.0, 0.0, zc),
        R,
        lines(-p["cap_half"], p["cap_half"], p["cap_h"]),
        lines(-p["cap_half"], p["cap_half"], p["cap_h"]),
        "BALL",
        apex_height=3.0,
    )
    ref = m.node((0.0, p["axis_y"], zc), merge=False)
    rotn = m.node((0.0, p["axis_y"], zc), merge=False)
    hz = hertz(p["F"], R)
    n, nsub = p["n_frames"], p["n_sub"]
    tt = np.linspace(0, 1, n * nsub + 1)
    th0 = math.radians(p["ie_deg"])
    fmt = "binary (*CONTACT OUTPUT)" if binary else "ASCII (*CONTACT FILE)"
    head = f"""** wearpost sample output: simplified knee simulator (SKS), one figure-eight cycle
** Written by sample_outputs/regenerate.py -- edit the parameters there, not this file.
** Units mm, N, MPa. CalculiX 2.20. Output format: {fmt}.
**
** A rigid sphere (R = {R:g} mm, CoCr, *RIGID BODY on a meshed cap) is pressed with {p["F"]:g} N
** onto a UHMWPE block (E = {E_PE:g} MPa, nu = {NU_PE:g}); the block top z = 0 is fixed in
** space (bottom clamped). Step 1 ramps the load; step 2 is one cycle of
**   u(t) = {p["ap"]:g} sin(2 pi t)      mm, AP translation (global y) of the sphere
**   theta(t) = {p["ie_deg"]:g} deg sin(4 pi t)  rotation of the sphere about the vertical
**              axis through (0, {p["axis_y"]:g}) (internal-external rotation, axis posterior)
** so the contact centre on the block top follows a figure eight crossing itself at (0, 0):
**   x = -{-p["axis_y"]:g} sin(theta), y = u - {-p["axis_y"]:g} (1 - cos theta).
** Step 2 runs {n * nsub} increments and writes every {nsub}th: ccx freezes the
** slave-master match within an increment, so each increment must slide << a.
** Hertz for this load: a = {hz["a"]:.3f} mm, p0 = {hz["p0"]:.1f} MPa.
**
** Mesh: C3D8 block, refined patch |x| <= {px:g}, |y| <= {py:g} mm with {h:g} mm elements in
** {len(p["fine_z"]) - 1} layers ({p["fine_z"][0]:g} < z < 0), tied to a 3x coarser C3D8 block by
** hanging-node *EQUATIONs; sphere cap: C3D4 (faces S1 on the sphere).
** Surface BEARING (slave) = the top faces (S2) of the refined patch."""
    parts = [
        head,
        "*HEADING",
        f"wearpost sks_eight ({'binary' if binary else 'ascii'})",
        "** ---- nodes: block, sphere cap (+ apex), then the rigid body's reference and",
        "**      rotation nodes",
        m.nodes_text(),
        m.elements_text(),
        id_list("*NSET, NSET=BLOCK_BOTTOM", bottom),
        *counterface_parts(
            "BALL",
            cap["nodes"],
            cap["faces"],
            ref,
            rotn,
            "BLOCK",
            bearing,
            p,
            equations=[
                "** ---- hanging nodes of the refined patch follow the coarse faces",
                m.equations_text(),
            ],
            note=[
                "** ---- surfaces: BEARING = polyethylene top (slave), BALL_SURF = sphere (master)"
            ],
        ),
        "** ---- amplitudes of the cycle (step time 0..1)",
        amplitude_text("AP", tt, np.sin(2 * np.pi * tt)),
        amplitude_text("IE", tt, np.sin(4 * np.pi * tt)),
        "*BOUNDARY\nBLOCK_BOTTOM, 1, 3",
        step_text(
            f"step 1: load the sphere to {p['F']:g} N",
            1.0 / p["n_load"],
            1.0,
            "\n".join(
                [
                    "*BOUNDARY",
                    "BALL_REF, 1, 2, 0.",
                    "BALL_ROT, 1, 3, 0.",
                    "*CLOAD",
                    f"BALL_REF, 3, {-p['F']:g}",
                    output_text(binary),
                    print_text("BEARING", "BALL_SURF", "BALL_REF"),
                ]
            ),
        ),
        step_text(
            f"step 2: one figure-eight cycle in {n * nsub} increments, written every "
            f"{nsub}th ({n} frames)",
            1.0 / (n * nsub),
            1.0,
            "\n".join(
                [
                    "*BOUNDARY, AMPLITUDE=AP",
                    f"BALL_REF, 2, 2, {p['ap']:g}",
                    "*BOUNDARY, AMPLITUDE=IE",
                    f"BALL_ROT, 3, 3, {th0:.10g}",
                    output_text(binary, freq=nsub),
                    print_text("BEARING", "BALL_SURF", "BALL_REF", freq=nsub),
                ]
            ),
        ),
    ]
    return deck(parts)


# -------------------------------------------------------------------------------------------
# Case 3: hertz -- static rigid sphere on a UHMWPE block, quarter model
# -------------------------------------------------------------------------------------------

HERTZ = dict(
    name="hertz",
    R=25.0,
    F=500.0,  # full-model load; the quarter model carries F/4
    mu=0.05,
    stick=1.0e4,
    k_pen=1.0e5,
    n_inc=4,
    out_every=2,  # 4 load increments, every 2nd written (half and full load)
    overclosure=0.001,
    # three element levels, 3:1 each: 0.15 mm, 0.45 mm, 1.35 mm (graded outward)
    fine_xy=3.15,
    fine_h=0.15,
    fine_z=(-0.9, -0.65, -0.45, -0.3, -0.15, 0.0),
    mid_xy=5.4,
    mid_z_depth=2.7,
    coarse_x=(7.2, 9.6, 12.8, 17.0, 22.5),  # beyond 5.4 (graded)
    coarse_z=(-22.5, -17.0, -12.8, -9.6, -7.2, -5.4, -4.05),
    cap_half=3.15,
    cap_h=0.15,
)

# The same Hertz check at coarser element sizes h at the contact (the cap grid coincides with
# the slave grid in each). The fine patch, the middle level and the depth of each level are
# whole numbers of the next coarser level's cells (3:1 in-plane), so only those change. The
# penalty slope scales as 1/h^2, keeping the penetration at p0 (p0/K) at 5.3x the chord sag
# of the cap facets (h^2/8R), as in the 0.15 mm case: with K = 1e5 at 0.6 mm the sag is 3x
# the penetration and CPRESS peaks at 93 MPa (Hertz 60.4), ccx's own area 23 % low.
HERTZ_030 = dict(
    HERTZ,
    name="hertz_030",
    k_pen=2.5e4,
    fine_h=0.3,
    fine_xy=3.6,
    fine_z=(-0.9, -0.6, -0.3, 0.0),
    cap_half=3.6,
    cap_h=0.3,
)
HERTZ_060 = dict(
    HERTZ,
    name="hertz_060",
    k_pen=6250.0,
    fine_h=0.6,
    fine_xy=3.6,
    fine_z=(-1.8, -1.2, -0.6, 0.0),
    mid_z_depth=5.4,
    coarse_z=(-22.5, -17.0, -12.8, -9.6, -7.2),
    cap_half=3.6,
    cap_h=0.6,
)


def build_hertz(p=HERTZ) -> str:
    m = Model()
    hf = p["fine_h"]
    hm, hc = 3 * hf, 9 * hf
    xf = lines(0, p["fine_xy"], hf)
    xm = lines(0, p["mid_xy"], hm)
    zm = lines(-p["mid_z_depth"], 0, hm)
    xc = np.r_[lines(0, p["mid_xy"], hc), p["coarse_x"]]
    zc = np.r_[p["coarse_z"], lines(-p["mid_z_depth"], 0, hc)]

    def sym(x):
        out = set()
        if abs(x[0]) < 1e-9:
            out.add(1)
        if abs(x[1]) < 1e-9:
            out.add(2)
        return out

    fine, mid, coarse = m.nested_blocks(
        [(xf, xf, p["fine_z"]), (xm, xm, zm), (xc, xc, zc)], "BLOCK", fixed=sym
    )
    bearing = top_faces(fine)
    blocks = (fine, mid, coarse)
    X0 = [block_nodes(b, lambda x, y, z: abs(x) < 1e-9) for b in blocks]
    Y0 = [block_nodes(b, lambda x, y, z: abs(y) < 1e-9) for b in blocks]
    bottom = block_nodes(coarse, lambda x, y, z: abs(z - zc[0]) < 1e-9)
    R, Fq = p["R"], p["F"] / 4
    zc0 = R - p["overclosure"]
    cap = m.sphere_cap(
        (0.0, 0.0, zc0),
        R,
        lines(0, p["cap_half"], p["cap_h"]),
        lines(0, p["cap_half"], p["cap_h"]),
        "BALL",
        apex_height=2.0,
    )
    ref = m.node((0.0, 0.0, zc0), merge=False)
    rotn = m.node((0.0, 0.0, zc0), merge=False)
    hz = hertz(p["F"], R)
    layers = np.round(np.diff(p["fine_z"]), 9)
    layer_text = (
        f"layers graded {layers.min():g}-{layers.max():g} mm"
        if layers.min() != layers.max()
        else f"layers of {layers[0]:g} mm"
    )
    head = f"""** wearpost sample output: Hertz check, rigid sphere on a UHMWPE block
** (quarter model)
** Written by sample_outputs/regenerate.py -- edit the parameters there, not this file.
** Units mm, N, MPa. CalculiX 2.20. Output: ASCII (*CONTACT FILE), *CONTACT PRINT totals.
**
** Rigid sphere R = {R:g} mm (CoCr, *RIGID BODY on a meshed cap) pressed with {p["F"]:g} N on a
** UHMWPE block (E = {E_PE:g} MPa, nu = {NU_PE:g}). Quarter model x >= 0, y >= 0 with symmetry
** planes x = 0 and y = 0: the quarter carries {Fq:g} N. Block 0 <= x, y <= {xc[-1]:g},
** {zc[0]:g} <= z <= 0 (bottom on rollers). Friction mu = {p["mu"]:g}; small strain (no NLGEOM).
** Hertz (full load): E* = E/(1-nu^2) = {hz["E_star"]:.1f} MPa,
**   a = (3FR/(4E*))^(1/3) = {hz["a"]:.3f} mm, p0 = 3F/(2 pi a^2) = {hz["p0"]:.1f} MPa,
**   approach delta = a^2/R = {hz["delta"]:.4f} mm.
**
** Mesh: C3D8 in three levels tied by hanging-node *EQUATIONs (3:1 each):
**   {hf:g} mm elements for 0 <= x, y <= {p["fine_xy"]:g}, {p["fine_z"][0]:g} <= z <= 0
**   ({layer_text}), {hm:g} mm to x, y = {p["mid_xy"]:g}, z = {zm[0]:g},
**   then {hc:g} mm graded to {xc[-1]:g} mm.
** Surface BEARING (slave) = the top faces (S2) of the {hf:g} mm patch."""
    parts = [
        head,
        "*HEADING",
        f"wearpost {p['name']} (quarter model)",
        m.nodes_text(),
        m.elements_text(),
        id_list("*NSET, NSET=SYM_X0", sorted(set(sum(X0, [])))),
        id_list("*NSET, NSET=SYM_Y0", sorted(set(sum(Y0, [])))),
        id_list("*NSET, NSET=BLOCK_BOTTOM", bottom),
        *counterface_parts(
            "BALL",
            cap["nodes"],
            cap["faces"],
            ref,
            rotn,
            "BLOCK",
            bearing,
            p,
            equations=[
                "** ---- hanging nodes of the finer levels follow the coarser faces",
                m.equations_text(),
            ],
        ),
        "** ---- symmetry planes and rollers under the block",
        "*BOUNDARY",
        "SYM_X0, 1, 1",
        "SYM_Y0, 2, 2",
        "BLOCK_BOTTOM, 3, 3",
        step_text(
            f"step 1: press the sphere with {Fq:g} N (quarter of {p['F']:g} N) in "
            f"{p['n_inc']} equal increments",
            1.0 / p["n_inc"],
            1.0,
            "\n".join(
                [
                    "*BOUNDARY",
                    "BALL_REF, 1, 2, 0.",
                    "BALL_ROT, 1, 3, 0.",
                    "*CLOAD",
                    f"BALL_REF, 3, {-Fq:g}",
                    output_text(False, freq=p["out_every"]),
                    print_text("BEARING", "BALL_SURF", "BALL_REF", freq=p["out_every"]),
                ]
            ),
            nlgeom=False,
        ),
    ]
    return deck(parts)


# -------------------------------------------------------------------------------------------
# Case 2: pop -- pin-on-plate, linear reciprocating sliding along global y
# -------------------------------------------------------------------------------------------

POP = dict(
    R=25.0,  # spherical end of the rigid pin (mm)
    F=200.0,  # normal load (N)
    mu=0.07,
    stick=5.0e3,
    k_pen=5.0e3,
    stroke=5.0,  # 0 -> +5 -> 0 -> -5 -> 0 mm along global y, constant speed
    n_frames=20,  # output frames of the cycle step
    n_sub=8,  # solver increments per frame (0.125 mm each)
    n_load=2,
    overclosure=0.002,
    h=0.5,
    patch_x=2.25,
    patch_y=7.5,
    fine_z=(-1.0, -0.5, 0.0),
    outer_x=(5.0, 8.0),
    outer_y=(10.5, 14.0),
    coarse_z=(-8.0, -4.5, -2.2, -1.0, 0.0),
    cap_half=2.4,
    cap_h=0.4,
)


def pop_motion(t, p=POP):
    """Triangle wave: pin y position at cycle time t in [0, 1]."""
    return p["stroke"] * np.interp(t, [0, 0.25, 0.5, 0.75, 1.0], [0, 1, 0, -1, 0])


def build_pop(p=POP) -> str:
    m = Model()
    px, py, h = p["patch_x"], p["patch_y"], p["h"]
    xf, yf = lines(-px, px, h), lines(-py, py, h)
    xc = np.r_[-np.array(p["outer_x"][::-1]), lines(-px, px, 3 * h), np.array(p["outer_x"])]
    yc = np.r_[-np.array(p["outer_y"][::-1]), lines(-py, py, 3 * h), np.array(p["outer_y"])]
    fine, coarse = m.nested_blocks([(xf, yf, p["fine_z"]), (xc, yc, p["coarse_z"])], "PLATE")
    bearing = top_faces(fine)
    top_nodes = block_nodes(fine, lambda x, y, z: abs(z) < 1e-9)
    bottom = block_nodes(coarse, lambda x, y, z: abs(z - p["coarse_z"][0]) < 1e-9)
    R = p["R"]
    zc = R - p["overclosure"]
    g = lines(-p["cap_half"], p["cap_half"], p["cap_h"])
    cap = m.sphere_cap((0.0, 0.0, zc), R, g, g, "PIN", apex_height=2.0)
    ref = m.node((0.0, 0.0, zc), merge=False)
    rotn = m.node((0.0, 0.0, zc), merge=False)
    hz = hertz(p["F"], R)
    n, nsub, st = p["n_frames"], p["n_sub"], p["stroke"]
    head = f"""** wearpost sample output: pin-on-plate, linear reciprocating sliding
** Written by sample_outputs/regenerate.py -- edit the parameters there, not this file.
** Units mm, N, MPa. CalculiX 2.20. Output: ASCII CONTACT blocks and DISP blocks (*NODE FILE U,
** written for the BEARING nodes only: NSET=BEARING_NODES).
**
** A rigid pin with a spherical end (R = {R:g} mm, CoCr, *RIGID BODY on a meshed cap) is pressed
** with {p["F"]:g} N on a UHMWPE plate (E = {E_PE:g} MPa, nu = {NU_PE:g}; bottom clamped) and
** slides along global y only: 0 -> +{st:g} -> 0 -> -{st:g} -> 0 mm at constant speed
** (one cycle, {n} frames of {4 * st / n:g} mm, each solved in {nsub} increments).
** Friction mu = {p["mu"]:g}.
** Hertz for this load: a = {hz["a"]:.3f} mm, p0 = {hz["p0"]:.1f} MPa.
**
** Mesh: C3D8 plate, refined patch |x| <= {px:g}, |y| <= {py:g} mm with {h:g} mm elements in
** {len(p["fine_z"]) - 1} layers, tied to a 3x coarser C3D8 block by hanging-node *EQUATIONs;
** pin cap: C3D4 (faces S1 on the sphere).
** Surface BEARING (slave) = the top faces (S2) of the refined patch."""
    tt = np.linspace(0, 1, 5)
    parts = [
        head,
        "*HEADING",
        "wearpost pop_recip",
        m.nodes_text(),
        m.elements_text(),
        id_list("*NSET, NSET=PLATE_BOTTOM", bottom),
        id_list("*NSET, NSET=BEARING_NODES", top_nodes),
        *counterface_parts(
            "PIN",
            cap["nodes"],
            cap["faces"],
            ref,
            rotn,
            "PLATE",
            bearing,
            p,
            equations=[
                "** ---- hanging nodes of the refined patch follow the coarse faces",
                m.equations_text(),
            ],
        ),
        "** ---- stroke (step time 0..1, linear between the points)",
        amplitude_text("STROKE", tt, pop_motion(tt, p) / p["stroke"]),
        "*BOUNDARY\nPLATE_BOTTOM, 1, 3",
        step_text(
            f"step 1: load the pin to {p['F']:g} N",
            1.0 / p["n_load"],
            1.0,
            "\n".join(
                [
                    "*BOUNDARY",
                    "PIN_REF, 1, 2, 0.",
                    "PIN_ROT, 1, 3, 0.",
                    "*CLOAD",
                    f"PIN_REF, 3, {-p['F']:g}",
                    output_text(False, node_u=True, node_nset="BEARING_NODES"),
                    print_text("BEARING", "PIN_SURF", "PIN_REF"),
                ]
            ),
        ),
        step_text(
            f"step 2: one reciprocating cycle in {n * nsub} increments, written every "
            f"{nsub}th ({n} frames)",
            1.0 / (n * nsub),
            1.0,
            "\n".join(
                [
                    "*BOUNDARY, AMPLITUDE=STROKE",
                    f"PIN_REF, 2, 2, {p['stroke']:g}",
                    output_text(False, node_u=True, node_nset="BEARING_NODES", freq=nsub),
                    print_text("BEARING", "PIN_SURF", "PIN_REF", freq=nsub),
                ]
            ),
        ),
    ]
    return deck(parts)


# -------------------------------------------------------------------------------------------
# Flat block-on-block cases (4: retouch, 5: basis): a small UHMWPE block (the "pin", slave,
# top face BEARING) under a larger rigid flat plate (master) moved by displacement control.
# -------------------------------------------------------------------------------------------


def flat_pair(
    m: Model, half: float, height: float, n_xy: int, n_z: int, plate_half: float, plate_t: float
):
    """UHMWPE block |x|,|y| <= half, -height <= z <= 0 (C3D8 n_xy x n_xy x n_z) and a rigid
    plate |x|,|y| <= plate_half, 0 <= z <= plate_t (C3D8 2 x 2 x 1) touching its top."""
    g = np.linspace(-half, half, n_xy + 1)
    blk = m.hex_block(g, g, np.linspace(-height, 0, n_z + 1), "PE")
    gp = np.linspace(-plate_half, plate_half, 3)
    plate = m.hex_block(gp, gp, [0.0, plate_t], "PLATE", merge=False)  # own nodes
    bearing = top_faces(blk)
    plate_faces = [(int(e), "S1") for e in plate["eid"].ravel()]
    bottom = block_nodes(blk, lambda x, y, z: abs(z + height) < 1e-9)
    plate_nodes = sorted(int(v) for v in plate["nid"].ravel() if v > 0)
    return blk, plate, bearing, plate_faces, bottom, plate_nodes


RETOUCH = dict(
    half=2.0,
    height=3.0,
    n_xy=8,
    n_z=4,
    plate_half=8.0,
    plate_t=1.0,
    mu=0.1,
    stick=1.0e4,
    k_pen=1.0e4,
    press=0.03,  # plate pushed 0.03 mm into the 3 mm block (1 % strain, about 10 MPa)
    lift=0.3,  # plate lifted 0.3 mm above the undeformed block top
    # (title, increments, plate displacement (x, y, z) at the step end, in contact?)
    steps=[
        ("press", 2, (0.0, 0.0, "-press"), True),
        ("slide +x 2.0 mm in contact", 8, (2.0, 0.0, "-press"), True),
        ("lift off", 2, (2.0, 0.0, "lift"), False),
        ("move +y 3.0 mm while apart", 4, (2.0, 3.0, "lift"), False),
        ("press again", 2, (2.0, 3.0, "-press"), True),
        ("slide -x 1.5 mm in contact", 6, (0.5, 3.0, "-press"), True),
    ],
)


def _z(v, p):
    if isinstance(v, str):
        return -p["press"] if v == "-press" else p["lift"]
    return v


def build_retouch(p=RETOUCH) -> str:
    m = Model()
    blk, plate, bearing, pfaces, bottom, pnodes = flat_pair(
        m, p["half"], p["height"], p["n_xy"], p["n_z"], p["plate_half"], p["plate_t"]
    )
    ref = m.node((0.0, 0.0, p["plate_t"]), merge=False)
    rotn = m.node((0.0, 0.0, p["plate_t"]), merge=False)
    b, pl = f"{2 * p['half']:g} x {2 * p['half']:g} x {p['height']:g}", f"{2 * p['plate_half']:g}"
    head = f"""** wearpost sample output: contact, lift-off, re-contact
** (ccx does not reset CSLIP while the contact is open)
** Written by sample_outputs/regenerate.py -- edit the parameters there, not this file.
** Units mm, N, MPa. CalculiX 2.20. Output: ASCII CONTACT blocks.
**
** A UHMWPE block {b} mm (bottom clamped; top = BEARING, slave) under a rigid flat
** plate {pl} x {pl} mm (master) that always covers the whole block top.
** Plate motion by displacement control of its reference node, friction mu = {p["mu"]:g}:
**   1 press {p["press"]:g} mm   2 slide +x 2.0 mm   3 lift {p["lift"]:g} mm (contact opens)
**   4 move +y 3.0 mm while apart   5 press again   6 slide -x 1.5 mm
** Sliding in contact: 2.0 + 1.5 = 3.5 mm of plate travel. Relative displacement since t = 0 at
** the re-contact: (2.0, 3.0) mm, which ccx carries into CSLIP when the contact closes again.
** Mesh: C3D8, {p["n_xy"]} x {p["n_xy"]} x {p["n_z"]} block, 2 x 2 x 1 plate (*RIGID BODY)."""
    steps = []
    for k, (title, ninc, (x, y, z), _) in enumerate(p["steps"], 1):
        steps.append(
            step_text(
                f"step {k}: {title}",
                1.0 / ninc,
                1.0,
                "\n".join(
                    [
                        "*BOUNDARY",
                        f"PLATE_REF, 1, 1, {x:g}",
                        f"PLATE_REF, 2, 2, {y:g}",
                        f"PLATE_REF, 3, 3, {_z(z, p):g}",
                        "PLATE_ROT, 1, 3, 0.",
                        output_text(False),
                        print_text("BEARING", "PLATE_SURF", "PLATE_REF"),
                    ]
                ),
            )
        )
    parts = [
        head,
        "*HEADING",
        "wearpost retouch",
        m.nodes_text(),
        m.elements_text(),
        id_list("*NSET, NSET=PE_BOTTOM", bottom),
        *counterface_parts("PLATE", pnodes, pfaces, ref, rotn, "PE", bearing, p),
        "*BOUNDARY\nPE_BOTTOM, 1, 3",
        *steps,
    ]
    return deck(parts)


BASIS = dict(
    half=1.5,
    height=2.0,
    n_xy=6,
    n_z=3,
    plate_half=5.0,
    plate_t=0.5,
    mu=0.1,
    stick=1.0e4,
    k_pen=1.0e4,
    tilt_x=30.0,
    tilt_z=20.0,  # the whole model is rotated by Rz(20 deg) Rx(30 deg)
    press=0.02,
    # slides of the plate in the block's top plane: (title, increments, local angle from the
    # rotated x axis in deg, distance mm)
    slides=[("slide A", 5, 0.0, 1.0), ("slide B", 4, 120.0, 0.8)],
    n_press=2,
)


def basis_frame(p=BASIS):
    """Q (local -> global), the block-top normal n, and the global unit slide directions."""
    Q = rot("z", p["tilt_z"]) @ rot("x", p["tilt_x"])
    n = Q @ np.array([0.0, 0.0, 1.0])
    dirs = [
        Q @ np.array([math.cos(math.radians(a)), math.sin(math.radians(a)), 0.0])
        for _, _, a, _ in p["slides"]
    ]
    return Q, n, dirs


def build_basis(p=BASIS) -> str:
    m = Model()
    blk, plate, bearing, pfaces, bottom, pnodes = flat_pair(
        m, p["half"], p["height"], p["n_xy"], p["n_z"], p["plate_half"], p["plate_t"]
    )
    Q, n, dirs = basis_frame(p)
    m.xyz = [tuple(Q @ np.array(x)) for x in m.xyz]
    ref = m.node(Q @ np.array([0.0, 0.0, p["plate_t"]]), merge=False)
    rotn = m.node(Q @ np.array([0.0, 0.0, p["plate_t"]]), merge=False)
    u = -p["press"] * n
    b = f"{2 * p['half']:g} x {2 * p['half']:g} x {p['height']:g}"
    head = f"""** wearpost sample output: tangent basis check on a tilted flat contact
** Written by sample_outputs/regenerate.py -- edit the parameters there, not this file.
** Units mm, N, MPa. CalculiX 2.20. Output: ASCII CONTACT blocks.
**
** A UHMWPE block {b} mm (bottom clamped; top = BEARING, slave) under a rigid flat
** plate (master), the whole model rotated by Q = Rz({p["tilt_z"]:g} deg) Rx({p["tilt_x"]:g} deg):
** block-top normal n = ({n[0]:.6f}, {n[1]:.6f}, {n[2]:.6f}) (global).
** Step 1 presses the plate {p["press"]:g} mm along -n; then the plate slides in the block-top
** plane:"""
    for (title, ninc, ang, d), t in zip(p["slides"], dirs, strict=True):
        head += (
            f"\n**   {title}: {d:g} mm along t = ({t[0]:.6f}, {t[1]:.6f}, {t[2]:.6f}) "
            f"({ang:g} deg from Q x), {ninc} increments"
        )
    head += """
** CSLIP (slave relative to master) of every BEARING node is then about -(plate travel).
** Mesh: C3D8 block, 2 x 2 x 1 C3D8 plate (*RIGID BODY)."""
    steps = [
        step_text(
            f"step 1: press {p['press']:g} mm along -n",
            1.0 / p["n_press"],
            1.0,
            "\n".join(
                ["*BOUNDARY"]
                + [f"PLATE_REF, {i + 1}, {i + 1}, {u[i]:.10g}" for i in range(3)]
                + [
                    "PLATE_ROT, 1, 3, 0.",
                    output_text(False),
                    print_text("BEARING", "PLATE_SURF", "PLATE_REF"),
                ]
            ),
        )
    ]
    for k, ((title, ninc, _ang, d), t) in enumerate(zip(p["slides"], dirs, strict=True), 2):
        u = u + d * t
        steps.append(
            step_text(
                f"step {k}: {title}, {d:g} mm along ({t[0]:.6f}, {t[1]:.6f}, {t[2]:.6f})",
                1.0 / ninc,
                1.0,
                "\n".join(
                    ["*BOUNDARY"]
                    + [f"PLATE_REF, {i + 1}, {i + 1}, {u[i]:.10g}" for i in range(3)]
                    + [output_text(False), print_text("BEARING", "PLATE_SURF", "PLATE_REF")]
                ),
            )
        )
    parts = [
        head,
        "*HEADING",
        "wearpost basis",
        m.nodes_text(),
        m.elements_text(),
        id_list("*NSET, NSET=PE_BOTTOM", bottom),
        *counterface_parts("PLATE", pnodes, pfaces, ref, rotn, "PE", bearing, p),
        "*BOUNDARY\nPE_BOTTOM, 1, 3",
        *steps,
    ]
    return deck(parts)


# -------------------------------------------------------------------------------------------
# Values a test may check, derived from the parameters above (never from solver output)
# -------------------------------------------------------------------------------------------


def expected_sks(p=SKS) -> dict:
    n = p["n_frames"]
    t = np.linspace(0, 1, n + 1)
    u, th = sks_motion(t, p)
    xc, yc = sks_contact_point(t, p)
    return dict(
        load_N=p["F"],
        friction_mu=p["mu"],
        hertz=hertz(p["F"], p["R"]),
        frames={"step1": p["n_load"], "step2": n},
        step2_increments=n * p["n_sub"],
        motion="u(t) = ap sin(2 pi t) along global y (sphere reference point); "
        "theta(t) = ie sin(4 pi t) about the vertical axis through (0, axis_y); "
        "t = step-2 time in [0, 1]",
        ap_mm=p["ap"],
        ie_deg=p["ie_deg"],
        axis_y_mm=p["axis_y"],
        cycle_time=t.tolist(),
        sphere_y_mm=u.tolist(),
        sphere_rot_deg=np.degrees(th).tolist(),
        contact_centre_x_mm=xc.tolist(),
        contact_centre_y_mm=yc.tolist(),
        path_crossing="contact centre passes (0, 0) at t = 0 and t = 0.5 with directions "
        "(-ML, +AP) and (-ML, -AP): a figure eight",
        friction_force_N=p["mu"] * p["F"],
    )


def expected_pop(p=POP) -> dict:
    n = p["n_frames"]
    t = np.linspace(0, 1, n + 1)
    return dict(
        load_N=p["F"],
        friction_mu=p["mu"],
        hertz=hertz(p["F"], p["R"]),
        frames={"step1": p["n_load"], "step2": n},
        step2_increments=n * p["n_sub"],
        cycle_time=t.tolist(),
        pin_y_mm=pop_motion(t, p).tolist(),
        slip_direction_global=[0.0, 1.0, 0.0],
        sigma_star=0.0,
        cross_shear=0.0,
        theta_bar_deg_with_e1_global_x=90.0,
        friction_force_N=p["mu"] * p["F"],
    )


def expected_hertz(p=HERTZ) -> dict:
    loads = [
        p["F"] / 4 * k * p["out_every"] / p["n_inc"]
        for k in range(1, p["n_inc"] // p["out_every"] + 1)
    ]
    frames = [hertz(4 * f, p["R"]) for f in loads]
    return dict(
        element_size_mm=p["fine_h"],
        load_N_full=p["F"],
        load_N_quarter=p["F"] / 4,
        R_mm=p["R"],
        E_MPa=E_PE,
        nu=NU_PE,
        hertz=hertz(p["F"], p["R"]),
        quarter_contact_area_mm2=math.pi * hertz(p["F"], p["R"])["a"] ** 2 / 4,
        frames_written=p["n_inc"] // p["out_every"],
        increments=p["n_inc"],
        frame_loads_N_quarter=loads,
        frame_hertz_a_mm=[h["a"] for h in frames],
        frame_hertz_p0_MPa=[h["p0"] for h in frames],
        frame_quarter_contact_area_mm2=[math.pi * h["a"] ** 2 / 4 for h in frames],
    )


def expected_retouch(p=RETOUCH) -> dict:
    pos = np.zeros(3)
    steps, travel = [], 0.0
    for k, (title, ninc, (x, y, z), touching) in enumerate(p["steps"], 1):
        new = np.array([x, y, _z(z, p)])
        d = float(np.linalg.norm((new - pos)[:2]))
        steps.append(
            dict(
                step=k,
                title=title,
                increments=ninc,
                plate_end_mm=new.tolist(),
                in_contact_at_end=touching,
                plate_tangential_travel_mm=d,
            )
        )
        if touching and k in (2, 6):
            travel += d
        pos = new
    G = E_PE / (2 * (1 + NU_PE))
    return dict(
        steps=steps,
        in_contact_sliding_mm=travel,
        relative_displacement_at_recontact_mm=[2.0, 3.0],
        note="every BEARING node is in contact from step 1 increment 1 to the end of "
        "step 2 and from step 5 increment 2 to the end; the plate travel while in "
        "contact is 2.0 + 1.5 mm. The nodal slip is smaller by the block's elastic "
        "shear (about mu p h / G = %.3f mm at each start and reversal) and the "
        "stick compliance; Poisson expansion while pressing adds < 0.01 mm."
        % (p["mu"] * 10.0 * p["height"] / G),
    )


def expected_basis(p=BASIS) -> dict:
    Q, n, dirs = basis_frame(p)
    from wearpost.readers._contact import tangent_basis

    (t1,), (t2,) = tangent_basis(-n[None, :])
    slides = []
    for (title, ninc, ang, d), t in zip(p["slides"], dirs, strict=True):
        slides.append(
            dict(
                title=title,
                increments=ninc,
                distance_mm=d,
                local_angle_deg=ang,
                plate_direction_global=t.tolist(),
                slave_slip_global_mm=(-d * t).tolist(),
                delta_cslip1_mm=float(-d * t @ t1),
                delta_cslip2_mm=float(-d * t @ t2),
            )
        )
    return dict(
        rotation=f"Q = Rz({p['tilt_z']:g} deg) Rx({p['tilt_x']:g} deg)",
        Q=Q.tolist(),
        slave_normal=n.tolist(),
        master_normal=(-n).tolist(),
        ccx_t1=t1.tolist(),
        ccx_t2=t2.tolist(),
        press_mm=p["press"],
        frames={"step1": p["n_press"], **{f"step{k}": s[1] for k, s in enumerate(p["slides"], 2)}},
        slides=slides,
    )


# -------------------------------------------------------------------------------------------
# Running
# -------------------------------------------------------------------------------------------

import knee  # noqa: E402  (after the helpers: knee.py imports them from this module)
import paper  # noqa: E402  (likewise)

CASES = {
    "sks": (
        expected_sks,
        [("sks_eight", lambda: build_sks(False)), ("sks_eight_bin", lambda: build_sks(True))],
    ),
    "pop": (expected_pop, [("pop_recip", build_pop)]),
    "hertz": (expected_hertz, [("hertz", build_hertz)]),
    "hertz_030": (
        lambda: expected_hertz(HERTZ_030),
        [("hertz_030", lambda: build_hertz(HERTZ_030))],
    ),
    "hertz_060": (
        lambda: expected_hertz(HERTZ_060),
        [("hertz_060", lambda: build_hertz(HERTZ_060))],
    ),
    "retouch": (expected_retouch, [("retouch", build_retouch)]),
    "basis": (expected_basis, [("basis", build_basis)]),
    "knee": (
        lambda: knee.expected_knee(),
        [("knee", lambda: knee.build_knee()), ("knee_mirror", lambda: knee.build_knee(True))],
    ),
    "paper": (
        lambda: paper.expected_paper(),
        [("poc", lambda: paper.build_poc()), ("sks", lambda: paper.build_sks())],
    ),
}
KEEP = (".inp", ".frd", ".dat")


def ccx_version() -> str:
    try:
        out = subprocess.run([CCX, "-v"], capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return " ".join(out.split()) or "unknown"


def clean(folder: Path, job: str) -> None:
    for f in folder.iterdir():
        if f.name == "spooles.out" or (f.name.startswith(job + ".") and f.suffix not in KEEP):
            f.unlink()


def run_job(folder: Path, job: str) -> float:
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "2")
    t0 = time.perf_counter()
    log = folder / f"{job}.log"
    with open(log, "w") as fh:
        r = subprocess.run(
            [CCX, "-i", job], cwd=folder, stdout=fh, stderr=subprocess.STDOUT, env=env
        )
    wall = time.perf_counter() - t0
    text = log.read_text(errors="replace")
    ok = r.returncode == 0 and "Job finished" in text and "*ERROR" not in text
    if not ok:
        tail = "\n".join(text.splitlines()[-30:])
        raise RuntimeError(f"ccx failed for {folder.name}/{job} (rc {r.returncode}):\n{tail}")
    log.unlink()
    clean(folder, job)
    return wall


def summary(folder: Path, job: str) -> dict:
    """Facts about one written .frd/.dat: CONTACT frames per step, rows, value ranges."""
    from wearpost.readers import frd as frd_reader

    frd = folder / f"{job}.frd"
    frames = frd_reader.parse(frd).frames
    steps: dict[int, int] = {}
    for f in frames:
        steps[f.step] = steps.get(f.step, 0) + 1
    p = np.concatenate([f.pressure for f in frames])
    s = np.concatenate([np.hypot(f.slip1, f.slip2) for f in frames])
    rows = {len(f.node_ids) for f in frames}
    pmax, pmin, smax = p.max(), p.min(), s.max()
    from wearpost.readers.dat import read_contact_totals

    dat_path = folder / f"{job}.dat"
    pairs = read_contact_totals(dat_path) if dat_path.exists() else []
    deck_lines = (folder / f"{job}.inp").read_text().splitlines()
    start = next(i for i, ln in enumerate(deck_lines) if ln.upper().startswith("*NODE,"))
    nodes = 0
    for ln in deck_lines[start + 1 :]:
        if ln.startswith("*"):
            break
        nodes += bool(ln.strip())
    return dict(
        size_bytes=frd.stat().st_size,
        contact_frames_per_step=steps,
        contact_rows_per_frame=sorted(rows),
        nodes_in_deck=nodes,
        cpress_max=float(pmax),
        cpress_min=float(pmin),
        cslip_max=float(smax),
        last_contact_force={p.name: p.force[-1].tolist() for p in pairs},
        last_contact_area={p.name: float(p.area[-1]) for p in pairs},
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="*", help=f"cases to regenerate (default all): {list(CASES)}")
    ap.add_argument("--write-only", action="store_true", help="write the decks, do not run ccx")
    ap.add_argument("--summary", action="store_true", help="only print a check of the .frd")
    args = ap.parse_args(argv)
    names = args.cases or list(CASES)
    for c in names:
        if c not in CASES:
            ap.error(f"unknown case {c!r}; known: {list(CASES)}")
    exp_path = HERE / "expected.json"
    expected = json.loads(exp_path.read_text()) if exp_path.exists() else {}
    if not args.summary:
        version = ccx_version()
    for c in names:
        folder = HERE / c
        folder.mkdir(exist_ok=True)
        make_expected, jobs = CASES[c]
        entry = expected.get(c, {})
        if not args.summary:
            entry = dict(make_expected(), runs=entry.get("runs", {}))
        for job, build in jobs:
            if not args.summary:
                (folder / f"{job}.inp").write_text(build())
                if args.write_only:
                    print(f"wrote {c}/{job}.inp")
                    continue
                print(f"running {c}/{job} ...", flush=True)
                wall = run_job(folder, job)
                entry["runs"][job] = dict(
                    wall_time_s=round(wall, 1),
                    ccx=version,
                    omp_threads=os.environ.get("OMP_NUM_THREADS", "2"),
                )
                print(f"  {wall:.1f} s", flush=True)
            if (folder / f"{job}.frd").exists():
                s = summary(folder, job)
                print(f"{c}/{job}: " + json.dumps(s))
                if not args.summary:
                    entry["runs"][job].update(
                        frd_bytes=s["size_bytes"],
                        nodes=s["nodes_in_deck"],
                        contact_frames=s["contact_frames_per_step"],
                    )
        expected[c] = entry
        if not args.summary and not args.write_only:
            exp_path.write_text(json.dumps(expected, indent=1) + "\n")
            if c == "retouch":  # fil/retouch.fil is this run written as an Abaqus .fil
                subprocess.run([sys.executable, str(HERE / "fil" / "make_fil.py")], check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
