"""The knee sample: a parametric total knee under an ISO 14243-3-form walking cycle.

Two rigid CoCr femoral condyles (surfaces of revolution about the medial-lateral flexion axis)
on a dished UHMWPE insert fixed on a tibial tray, written as a CalculiX 2.20 deck by
sample_outputs/regenerate.py (case "knee": knee.inp, and its medial-lateral mirror image
knee_mirror.inp). See sample_outputs/README.md, section "knee", for the sources of every
parameter and what the deck models.

Axes (right knee): x medial-lateral, +x lateral (medial at -x); y anterior-posterior, +y
anterior; z superior. The mirror twin is the left knee: every x reflected (medial at +x).
Units mm, N, MPa, rad in the deck (deg in the tables below), s = *STATIC pseudo-time.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from regenerate import (
    E_PE,
    NU_PE,
    Model,
    amplitude_text,
    contact_text,
    deck,
    id_list,
    materials_text,
    output_text,
    print_text,
    step_text,
    surface_text,
    time_points_text,
    top_faces,
)

# -------------------------------------------------------------------------------------------
# Parameters. Sources (full references in sample_outputs/README.md, section 6):
# [ISO]   ISO 14243-3 (displacement-controlled knee wear test): the form of the cycle and its
#         extreme values; the standard's own table is paywalled and was not available here.
# [RANGE] generic TKA ranges of issue 11, consistent with the FE wear studies cited in the
#         README (Zhang et al. 2019, Abdelgaied et al. 2018, Wang et al. 2018); no numeric
#         design table was available here, so each value is a typical pick inside its range.
# -------------------------------------------------------------------------------------------

KNEE = dict(
    # femoral component (CoCr, made rigid)
    R_sag=40.0,  # sagittal radius of each condyle about the flexion axis (mm), one radius over
    # the arc the 0-58 deg cycle reaches (a single-radius design) [RANGE: distal radius]
    R_front=22.0,  # frontal radius of each condyle (mm) [RANGE]
    spacing=44.0,  # medial-lateral distance of the two condyle lowest points (mm) [RANGE 40-50]
    # insert (UHMWPE, E and nu of regenerate.E_PE, NU_PE: 940 MPa, 0.46)
    R_sag_ins=80.0,  # sagittal radius of each dish (mm): conformity R_sag/R_sag_ins = 0.5
    R_front_ins=30.0,  # frontal radius of each dish (mm): conformity 0.73
    width=72.0,  # insert medial-lateral width W (mm)
    depth=48.0,  # insert anterior-posterior depth (mm)
    t_min=8.0,  # thickness under the dish bottoms (mm) [RANGE: about 8 mm minimum]
    rim=4.0,  # the top is capped 4 mm above the dish bottoms (eminence, rims)
    force_offset=0.07,  # axial force line medial of the insert centre, as a fraction of W [ISO]
    # contact
    mu=0.04,  # CoCr-UHMWPE in serum [RANGE 0.04-0.07]
    k_pen=1.0e3,  # penalty slope (N/mm^3): penetration 0.01 mm at 10 MPa, 3x the chord sag
    # of the condyle facets (h^2/8R = 0.003 mm); adds about 10 % to the contact compliance
    # (Hertz approach at the peak: 0.23 mm at a mean 27 MPa, i.e. 117 N/mm^3)
    stick=1.0e3,
    overclosure=0.005,  # the condyles start 0.005 mm into both dish bottoms (mm)
    seat=None,  # wear loops: a first step presses the femur this far down (mm, displacement),
    # so that it reaches a worn insert before the force holds it (None: no such step)
    # cycle
    n_frames=40,  # the cycle's 2.5 % steps, each cut into as many increments as sliding needs:
    slide_error=0.25,  # ccx keeps each increment's slave-master match, so a condyle that
    # slides d within an increment is measured against a facet plane d^2 / (2 R_sag) off its
    # surface; an increment may slide no more than that gap is this fraction of the mean
    # penalty penetration p_mean / k_pen (Hertz at the medial force): 0.47 mm at 168 N,
    # 0.74 mm at 2600 N (cycle_times; every increment is a written frame)
    n_load=2,  # increments of the load-in step
    # mesh
    h_x=1.0,  # insert element edge across the tracks (mm)
    h_y=1.0,  # insert element edge along the tracks (mm)
    layers=(0.8, 1.2, 1.8, 2.0, 2.2),  # element layers under a dish bottom, top first (mm)
    fem_hx=0.6,  # condyle facet edge across (medial-lateral, mm)
    fem_harc=1.0,  # condyle facet edge along the sagittal arc (mm)
    fem_half=9.0,  # each condyle is meshed |x - x_condyle| <= 9 mm
    margin=2.0,  # fine insert region and condyle arc reach this far beyond the contact (mm)
)

# ISO 14243-3-form walking cycle, values at 0, 5, ..., 95 % of the cycle (100 % = 0 %): a
# reconstruction of the standard's curves to its characteristic values [ISO], not its table:
# flexion 0-58 deg (stance peak near 15 %, swing peak near 70 %), axial force with its two
# 2600 N peaks near 15 and 45 % and 168 N in swing, tibial AP displacement 0 to -5.2 mm
# (posterior), tibial internal(+)/external(-) rotation -1.9 to +5.7 deg. Between the points:
# a periodic Catmull-Rom curve (gait_curve).
GAIT = dict(
    flexion_deg=np.array(
        [0, 8, 15, 19, 18, 15, 11, 7, 5, 6, 12, 24, 38, 50, 57, 57, 48, 32, 15, 4], float
    ),
    force_N=np.array(
        [168, 1000, 2350, 2550, 2000, 1400, 1150, 1350, 2050, 2600, 1900, 700] + [168] * 8,
        float,
    ),
    ap_mm=np.array(
        [0, -0.6, -1.0, -0.9, -0.6, -0.4, -0.3, -0.4, -0.9, -1.8]
        + [-3.0, -4.3, -5.1, -5.2, -4.6, -3.4, -2.0, -0.9, -0.3, 0.0],
        float,
    ),
    ie_deg=np.array(
        [0, -1.0, -1.9, -1.5, -0.5, 0.5, 1.5, 2.5, 3.5, 4.5]
        + [5.3, 5.7, 5.5, 4.6, 3.5, 2.4, 1.4, 0.6, 0.1, 0.0],
        float,
    ),
)


def gait_curve(name: str, t) -> np.ndarray:
    """GAIT[name] at cycle time t in [0, 1] (periodic Catmull-Rom through the 5 % points)."""
    v = GAIT[name]
    n = len(v)
    u = np.asarray(t, float) * n
    i = np.floor(u).astype(int)
    s = u - i
    p0, p1, p2, p3 = (v[(i + k) % n] for k in (-1, 0, 1, 2))
    return 0.5 * (
        2 * p1
        + (p2 - p0) * s
        + (2 * p0 - 5 * p1 + 4 * p2 - p3) * s**2
        + (3 * p1 - p0 - 3 * p2 + p3) * s**3
    )


# -------------------------------------------------------------------------------------------
# Geometry
# -------------------------------------------------------------------------------------------


def condyle_x(p=KNEE) -> dict[str, float]:
    """x of each condyle's lowest point (= its dish bottom) in the right knee."""
    return {"MEDIAL": -p["spacing"] / 2, "LATERAL": p["spacing"] / 2}


def dish_z(x, y, xc: float, p=KNEE):
    """Height of the dish surface of the compartment at xc (0 at its bottom; inf where the
    frontal profile has no point): a torus, sagittal radius R_sag_ins about an x axis at
    z = R_sag_ins, frontal radius R_front_ins."""
    Rs, Rf = p["R_sag_ins"], p["R_front_ins"]
    dx = np.asarray(x, float) - xc
    with np.errstate(invalid="ignore"):
        r = (Rs - Rf) + np.sqrt(Rf**2 - dx**2)
        z = Rs - np.sqrt(r**2 - np.asarray(y, float) ** 2)
    return np.where(np.abs(dx) < Rf, z, np.inf)


def insert_top(x, y, p=KNEE):
    """Height of the insert's top: the lower of the two dishes, capped at the rim height."""
    xs = condyle_x(p).values()
    return np.minimum(p["rim"], np.minimum(*(dish_z(x, y, xc, p) for xc in xs)))


def condyle_point(dx, phi, xc: float, p=KNEE):
    """Point of the condyle at xc (femur frame, undeformed): dx from its frontal centre,
    phi (rad) along the sagittal arc from the lowest point, positive posterior."""
    Rs, Rf = p["R_sag"], p["R_front"]
    r = (Rs - Rf) + np.sqrt(Rf**2 - dx**2)
    zf = Rs - p["overclosure"]
    return np.stack(np.broadcast_arrays(xc + dx, -r * np.sin(phi), zf - r * np.cos(phi)), -1)


def contact_path(t, p=KNEE) -> dict[str, dict]:
    """Where each condyle touches its dish for rigid bodies (frictionless, no indentation)
    at cycle times t: the insert-frame (x, y) of the contact and the condyle arc angle (rad,
    femur frame) that touches. The femur's flexion axis stays at y = 0; the tray moves by
    the AP displacement u and rotates by the IE angle about the vertical axis through the
    insert centre, so the two sagittal circles (radii R_sag, R_sag_ins) touch on the line
    through their centres."""
    th = np.radians(gait_curve("flexion_deg", t))
    u = gait_curve("ap_mm", t)
    ie = np.radians(gait_curve("ie_deg", t))
    dR = p["R_sag_ins"] - p["R_sag"]
    out = {}
    for name, xc in condyle_x(p).items():
        # the femoral axis point above this condyle, in the insert frame: R(-ie) (P - u y^)
        px, py = xc, -u
        xi = np.cos(ie) * px + np.sin(ie) * py
        yi = -np.sin(ie) * px + np.cos(ie) * py
        L = np.hypot(yi, dR)
        out[name] = dict(x=xi, y=p["R_sag_ins"] * yi / L, arc=th - np.arcsin(yi / L))
    return out


def slide_cap(F, p=KNEE) -> np.ndarray:
    """Largest flexion sliding (mm) an increment may take under the axial force F (N): the
    facet-plane gap d^2 / (2 R_sag) at most slide_error times the mean penalty penetration
    of the medial contact, p_mean / k_pen, Hertz at F times the medial share."""
    f = np.maximum(np.asarray(F, float), 1.0) * medial_share(p)
    a = hertz_radius(f, p)
    p_mean = f / (math.pi * a**2)
    return np.sqrt(2 * p["R_sag"] * p["slide_error"] * p_mean / p["k_pen"])


def cycle_times(p=KNEE) -> np.ndarray:
    """The cycle step's increment ends (cycle time, 0 excluded, 1 included): each 2.5 %
    step (n_frames of them) cut into the fewest increments that keep every increment's
    flexion sliding R_sag |d theta| within slide_cap, the cuts equidistributing
    sliding / slide_cap inside the step."""
    out = []
    for k in range(p["n_frames"]):
        t = np.linspace(k, k + 1, 2001) / p["n_frames"]
        slide = np.abs(np.diff(np.radians(gait_curve("flexion_deg", t)))) * p["R_sag"]
        use = np.r_[0.0, np.cumsum(slide / slide_cap(gait_curve("force_N", t[1:]), p))]
        n = max(1, math.ceil(use[-1] - 1e-9))
        out += list(np.interp(use[-1] * np.arange(1, n) / n, use, t)) + [t[-1]]
    return np.round(np.array(out), 10)


def hertz_radius(F: float, p=KNEE) -> float:
    """Hertz contact radius (mm) of one condyle in its dish under F (N), from the mean of
    the two relative radii of curvature."""
    Rx = 1 / (1 / p["R_front"] - 1 / p["R_front_ins"])
    Ry = 1 / (1 / p["R_sag"] - 1 / p["R_sag_ins"])
    Es = E_PE / (1 - NU_PE**2)
    return (3 * F * math.sqrt(Rx * Ry) / (4 * Es)) ** (1 / 3)


def medial_share(p=KNEE) -> float:
    """Medial part of the axial force by the lever rule (varus-valgus free, the force line
    medially offset): contact points at the condyle lowest points, no friction."""
    e = p["force_offset"] * p["width"]
    return (p["spacing"] / 2 + e) / p["spacing"]


def graded(a: float, b: float, h0: float, growth: float = 1.6) -> np.ndarray:
    """Lines from a to b (mm): spacings h0 growth, h0 growth^2, ... from a, scaled so that
    the last line is b."""
    L = abs(b - a)
    sizes = [h0 * growth]
    while sum(sizes) < L - 1e-9:
        sizes.append(sizes[-1] * growth)
    sizes = np.array(sizes) * L / sum(sizes)
    return a + math.copysign(1.0, b - a) * np.r_[0.0, np.cumsum(sizes)]


def snap(lo: float, hi: float, h: float) -> np.ndarray:
    """Lines at multiples of h covering [lo, hi]."""
    return np.arange(math.floor(lo / h), math.ceil(hi / h) + 1) * h


def layout(p=KNEE) -> dict:
    """Where the contact reaches, widened by the peak Hertz radius + margin (a, mm): the
    half-width of each track's fine region (half_x, mm), its y lines, the condyle arc (rad)."""
    t = np.linspace(0, 1, 2001)
    path = contact_path(t, p)
    a = hertz_radius(gait_curve("force_N", t).max() * medial_share(p), p) + p["margin"]
    wx = max(
        np.abs(c["x"] - xc).max()
        for c, xc in zip(path.values(), condyle_x(p).values(), strict=True)
    )
    half = math.ceil((wx + a) / p["h_x"]) * p["h_x"]
    ylo = min(c["y"].min() for c in path.values()) - a
    yhi = max(c["y"].max() for c in path.values()) + a
    arc_lo = min(c["arc"].min() for c in path.values()) - a / p["R_sag"]
    arc_hi = max(c["arc"].max() for c in path.values()) + a / p["R_sag"]
    return dict(half_x=half, ys=snap(ylo, yhi, p["h_y"]), arc=(arc_lo, arc_hi), a=a)


def insert_lines(p=KNEE) -> tuple[np.ndarray, np.ndarray]:
    """Insert x and y lines: fine over both tracks, graded to the insert edges."""
    lay = layout(p)
    hx, half, W, D = p["h_x"], lay["half_x"], p["width"] / 2, p["depth"] / 2
    xc = p["spacing"] / 2
    inner = graded(xc - half, 0.0, hx)[::-1]  # from 0 to the inner edge of the lateral track
    k = round(half / hx)
    track = xc + np.arange(-k, k + 1) * hx
    outer = graded(xc + half, W, hx)
    xs_half = np.r_[inner, track[1:], outer[1:]]
    xs = np.r_[-xs_half[::-1], xs_half[1:]] + 0.0  # + 0.0: no -0 in the deck
    ys = lay["ys"]
    ys = np.r_[graded(ys[0], -D, p["h_y"])[::-1], ys[1:-1], graded(ys[-1], D, p["h_y"])]
    return xs, ys


# -------------------------------------------------------------------------------------------
# Deck
# -------------------------------------------------------------------------------------------


def mirror_model(m: Model) -> None:
    """Reflect the model in the plane x = 0 (every node id keeps its mirrored node); element
    node orders are swapped so that volumes stay positive and faces keep their numbers
    (C3D8: 1<->2, 3<->4, 5<->6, 7<->8 keeps S2 on top; C3D4: 2<->3 keeps S1)."""
    m.xyz = [(0.0 - x, y, z) for x, y, z in m.xyz]  # 0.0 - x: no -0 in the deck
    order = {"C3D8": (1, 0, 3, 2, 5, 4, 7, 6), "C3D4": (0, 2, 1, 3)}
    m.elements = [
        (et, eid, tuple(nodes[k] for k in order[et]), es) for et, eid, nodes, es in m.elements
    ]


def build_knee(mirror: bool = False, p=KNEE) -> str:
    """The knee deck (right knee; mirror=True: its medial-lateral mirror image, a left knee)."""
    m = Model()
    xs, ys = insert_lines(p)
    lay = layout(p)
    depth = np.cumsum((0.0,) + tuple(p["layers"][::-1]))
    s = depth / depth[-1]  # node layers from the underside (0) to the top (1)
    assert abs(depth[-1] - p["t_min"]) < 1e-9, "layers must add up to t_min"
    blk = m.hex_block(xs, ys, s, "INSERT", name="insert")
    zb = -p["t_min"]
    for (i, j, k), n in np.ndenumerate(blk["nid"]):
        top = float(insert_top(xs[i], ys[j], p))
        m.xyz[n - 1] = (xs[i], ys[j], zb + (top - zb) * s[k])
    tray = [int(n) for n in blk["nid"][:, :, 0].ravel()]
    tracks = {}
    for name, xc in condyle_x(p).items():
        tracks[name] = top_faces(
            blk,
            where=lambda x, y, xc=xc: (
                abs(x - xc) < lay["half_x"] and lay["ys"][0] < y < lay["ys"][-1]
            ),
        )
    eid_nodes = {eid: nodes for _, eid, nodes, _ in m.elements}
    track_nodes = sorted({n for f in tracks.values() for e, _ in f for n in eid_nodes[e][4:]})
    # condyles: C3D4 caps on the arc the contact reaches, apex on the flexion axis
    arc0, arc1 = lay["arc"]
    nphi = math.ceil((arc1 - arc0) * p["R_sag"] / p["fem_harc"])
    phis = np.linspace(arc0, arc1, nphi + 1)
    nx = round(2 * p["fem_half"] / p["fem_hx"])
    dxs = np.linspace(-p["fem_half"], p["fem_half"], nx + 1)
    zf = p["R_sag"] - p["overclosure"]
    femur_faces, femur_nodes = {}, []
    for name, xc in condyle_x(p).items():
        nid = np.zeros((len(dxs), len(phis)), int)
        for j, ph in enumerate(phis):
            for i, dx in enumerate(dxs):
                nid[i, j] = m.node(condyle_point(dx, ph, xc, p), merge=False)
        apex = m.node((xc, 0.0, zf), merge=False)
        femur_faces[name] = m.tet_cap(nid, apex, "FEMUR")
        femur_nodes += nid.ravel().tolist() + [apex]
    xf = -p["force_offset"] * p["width"]
    fem_ref = m.node((xf, 0.0, zf), merge=False)
    fem_rot = m.node((xf, 0.0, zf), merge=False)
    tray_ref = m.node((0.0, 0.0, zb), merge=False)
    tray_rot = m.node((0.0, 0.0, zb), merge=False)
    if mirror:
        mirror_model(m)
    side = -1.0 if mirror else 1.0  # rotations about z flip sign in the mirror image
    times = cycle_times(p)
    n, tt = len(times), np.r_[0.0, times]
    fmax = gait_curve("force_N", tt).max()
    a0 = hertz_radius(fmax * medial_share(p), p)
    knee_side = "LEFT knee: medial at +x" if mirror else "RIGHT knee: medial at -x"
    binary = mirror  # the twin writes binary CONTACT blocks (*CONTACT OUTPUT): a third the size
    fmt = "binary (*CONTACT OUTPUT)" if binary else "ASCII (*CONTACT FILE)"
    job = "knee_mirror" if mirror else "knee"
    rsi, rfi, hx, hy = p["R_sag_ins"], p["R_front_ins"], p["h_x"], p["h_y"]
    f0, iz = gait_curve("force_N", 0.0), "-" if mirror else "+"
    k0 = 0 if p["seat"] is None else 1  # the steps before the load-in
    seat_text = "" if not k0 else (
        f"** Step 1: the femur pressed {p['seat']:g} mm down (displacement), for a wear loop.\n"
    )  # fmt: skip
    cuts = f"{p['n_frames']} steps of {100 / p['n_frames']:g} %"
    head = f"""** wearpost sample output: a total knee under an ISO 14243-3-form walking cycle
** Written by sample_outputs/regenerate.py (sample_outputs/knee.py) -- edit the parameters
** there, not this file. Units mm, N, MPa, rad. CalculiX 2.20. Output: {fmt} CONTACT
** blocks for the track nodes only (NSET=TRACK_NODES), *CONTACT PRINT totals per compartment.
**
** {knee_side}; +y anterior, z superior.{" (ML mirror image of knee.inp.)" if mirror else ""}
** Femoral component: two rigid CoCr condyles (*RIGID BODY FEMUR), each a surface of
**   revolution about the medial-lateral flexion axis (y = 0, z = {zf:g}): sagittal radius
**   {p["R_sag"]:g} mm, frontal radius {p["R_front"]:g} mm, lowest points {p["spacing"]:g} mm
**   apart; meshed (C3D4 caps, faces S1) only on the arc the contact reaches.
** Insert: UHMWPE (E = {E_PE:g} MPa, nu = {NU_PE:g}), {p["width"]:g} x {p["depth"]:g} mm, two dished
**   tracks (sagittal radius {rsi:g} mm, frontal {rfi:g} mm: less conforming than the
**   condyles), {p["t_min"]:g} mm under the dish bottoms; C3D8 on a graded tensor grid,
**   {hx:g} x {hy:g} mm in the tracks. Its underside is the rigid body TRAY (the tibial tray).
** Slave surfaces (insert top faces S2): MEDIAL, LATERAL (BEARING = both); masters
**   FEMUR_MEDIAL, FEMUR_LATERAL. Friction mu = {p["mu"]:g}.
{seat_text}** Step {k0 + 1}: axial force to {f0:g} N (cycle start) in {p["n_load"]} increments.
** Step {k0 + 2}: one walking cycle (step time = cycle fraction) in {n} increments, each ended at a
**   *TIME POINTS time and written: the cycle's {cuts}, each cut so that no
**   increment slides the condyle more than slide_cap (knee.py):
**   flexion (FEMUR_ROT dof 1, rad), axial force (-z on FEMUR_REF, {abs(xf):g} mm medial of
**   the insert centre: x = {xf * side:g}), varus-valgus free (FEMUR_ROT dof 2),
**   femur fixed in x, y and internal-external rotation; tibial AP displacement (TRAY_REF
**   dof 2) and internal(+)/external rotation of the tibia (TRAY_ROT dof 3, {iz}z for
**   internal) about the vertical axis through the insert centre.
** Lever rule: medial share of the axial force {medial_share(p):.3f}. Hertz contact radius
**   at the peak medial force: {a0:.2f} mm."""
    fem_all = sorted(femur_nodes)
    parts = [
        head,
        "*HEADING",
        f"wearpost {job}",
        m.nodes_text(),
        m.elements_text(),
        id_list("*NSET, NSET=FEMUR", fem_all),
        f"*NSET, NSET=FEMUR_REF\n{fem_ref},",
        f"*NSET, NSET=FEMUR_ROT\n{fem_rot},",
        id_list("*NSET, NSET=TRAY", tray),
        f"*NSET, NSET=TRAY_REF\n{tray_ref},",
        f"*NSET, NSET=TRAY_ROT\n{tray_rot},",
        id_list("*NSET, NSET=TRACK_NODES", track_nodes),
        materials_text(["INSERT"], ["FEMUR"]),
        f"*RIGID BODY, NSET=FEMUR, REF NODE={fem_ref}, ROT NODE={fem_rot}",
        f"*RIGID BODY, NSET=TRAY, REF NODE={tray_ref}, ROT NODE={tray_rot}",
        "** ---- surfaces: MEDIAL, LATERAL = insert tracks (slaves), FEMUR_* = condyles",
        surface_text("MEDIAL", tracks["MEDIAL"]),
        surface_text("LATERAL", tracks["LATERAL"]),
        surface_text("BEARING", tracks["MEDIAL"] + tracks["LATERAL"]),
        surface_text("FEMUR_MEDIAL", femur_faces["MEDIAL"]),
        surface_text("FEMUR_LATERAL", femur_faces["LATERAL"]),
        *(
            contact_text(c, f"FEMUR_{c}", p["k_pen"], p["mu"], p["stick"], f"PE_COCR_{c}")
            for c in ("MEDIAL", "LATERAL")
        ),
        "** ---- the walking cycle (step time 0..1; values at every increment)",
        amplitude_text("FLEXION", tt, np.radians(gait_curve("flexion_deg", tt))),
        amplitude_text("FORCE", tt, gait_curve("force_N", tt)),
        amplitude_text("AP", tt, gait_curve("ap_mm", tt)),
        amplitude_text("IE", tt, side * np.radians(gait_curve("ie_deg", tt))),
        time_points_text("CYCLE", times),
    ]
    prints = [
        output_text(binary, freq=1, contact_nset="TRACK_NODES"),
        print_text("MEDIAL", "FEMUR_MEDIAL", "FEMUR_REF"),
        print_text("LATERAL", "FEMUR_LATERAL", "TRAY_REF"),
    ]
    held = ["FEMUR_REF, 1, 2, 0.", "FEMUR_ROT, 1, 1, 0.", "FEMUR_ROT, 3, 3, 0.",
            "TRAY_REF, 1, 3, 0.", "TRAY_ROT, 1, 3, 0."]  # fmt: skip
    seat = [] if p["seat"] is None else [
        step_text(
            f"step 1: seat, the femur pressed {p['seat']:g} mm down (displacement)",
            1.0 / p["n_load"], 1.0,
            "\n".join(["*BOUNDARY", *held, f"FEMUR_REF, 3, 3, {-p['seat']:.10g}", *prints]),
        )
    ]  # fmt: skip
    parts += [
        *seat,
        step_text(
            f"step {k0 + 1}: load-in, axial force to {gait_curve('force_N', 0.0):g} N",
            1.0 / p["n_load"],
            1.0,
            "\n".join(
                [
                    "*BOUNDARY, OP=NEW" if seat else "*BOUNDARY",
                    *held,
                    "*CLOAD",
                    f"FEMUR_REF, 3, {-gait_curve('force_N', 0.0):.10g}",
                    *prints,
                ]
            ),
        ),
        step_text(
            f"step {k0 + 2}: one walking cycle in {n} increments, each written (TIME POINTS=CYCLE)",
            float(times[0]),
            1.0,
            sizes=(1e-5, 1.0 / p["n_frames"]),
            body="\n".join(
                [
                    "*BOUNDARY, AMPLITUDE=FLEXION",
                    "FEMUR_ROT, 1, 1, 1.",
                    "*BOUNDARY, AMPLITUDE=AP",
                    "TRAY_REF, 2, 2, 1.",
                    "*BOUNDARY, AMPLITUDE=IE",
                    "TRAY_ROT, 3, 3, 1.",
                    "*CLOAD, AMPLITUDE=FORCE",
                    "FEMUR_REF, 3, -1.",
                    output_text(binary, freq="CYCLE", contact_nset="TRACK_NODES"),
                    print_text("MEDIAL", "FEMUR_MEDIAL", "FEMUR_REF", freq="CYCLE"),
                    print_text("LATERAL", "FEMUR_LATERAL", "TRAY_REF", freq="CYCLE"),
                ]
            ),
        ),
    ]
    return deck(parts)


def expected_knee(p=KNEE) -> dict:
    """Values a test may check, from the imposed motion, load and geometry."""
    t = np.r_[0.0, cycle_times(p)]
    path = contact_path(t, p)
    th = np.radians(gait_curve("flexion_deg", t))
    slide = np.abs(np.diff(th)) * p["R_sag"]
    force = gait_curve("force_N", t)
    return dict(
        side="knee: right knee, medial at -x; knee_mirror: left knee, medial at +x",
        frames={"step1": p["n_load"], "step2": len(t) - 1},
        step2_increments=len(t) - 1,
        cycle_time=t.tolist(),
        axial_force_N=force.tolist(),
        load_in_force_N=float(gait_curve("force_N", 0.0)),
        flexion_deg=gait_curve("flexion_deg", t).tolist(),
        ap_mm=gait_curve("ap_mm", t).tolist(),
        ie_deg=gait_curve("ie_deg", t).tolist(),
        force_line_x_mm=-p["force_offset"] * p["width"],
        medial_share_lever_rule=medial_share(p),
        friction_mu=p["mu"],
        max_flexion_sliding_per_increment_mm=float(slide.max()),
        rigid_contact_path={
            k: dict(x_mm=v["x"].tolist(), y_mm=v["y"].tolist()) for k, v in path.items()
        },
        hertz_radius_at_peak_medial_force_mm=hertz_radius(force.max() * medial_share(p), p),
    )


def main(argv: list[str] | None = None) -> int:
    """``python sample_outputs/knee.py --seat 0.3 -o out/knee_seat.inp``: a knee deck of its
    own (the shipped ones are regenerate.py's), e.g. for a wear loop, or with other
    increments (``--slide-error 1``: the increment study of sample_outputs/README.md)."""
    ap = argparse.ArgumentParser(description="Write a knee deck (the parameters of KNEE).")
    ap.add_argument(
        "--seat",
        type=float,
        default=None,
        help="press the femur this far down (mm) in a first, displaced step",
    )
    ap.add_argument(
        "--slide-error",
        type=float,
        default=KNEE["slide_error"],
        help="cut the cycle's increments to this share of the penetration (see KNEE)",
    )
    ap.add_argument("--mirror", action="store_true", help="the left knee (medial at +x)")
    ap.add_argument("-o", "--output", type=Path, required=True, help="the deck to write")
    args = ap.parse_args(argv)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    p = dict(KNEE, seat=args.seat, slide_error=args.slide_error)
    args.output.write_text(build_knee(args.mirror, p))
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
