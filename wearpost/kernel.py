"""Per-node accumulation over the increments of a cycle (docs/method.md sections 2 and 3).

:func:`accumulate`, one numba function, reads a chunk of nodes' history once (then the
increments that count); :func:`crossing_fields` validates and shapes its inputs, runs the
chunks in threads, each taking the next chunk when it is done with one, and names the
outputs. Nothing here knows about files or wear laws.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .errors import WearpostError
from .threads import over_ranges

#: pressure over an increment: trapezoid (p_j + p_j-1)/2, or the end value p_j (the paper's)
PRESSURE_RULES = {"trapezoid": 0, "end": 1}
#: dominant orientation: axial (doubled-angle mean) or the paper's plain weighted mean
ORIENTATION_RULES = {"axial": 0, "paper": 1}
#: the size of an increment in eq. 5 (docs/method.md section 3.3): its duration, its sliding
#: distance, or 1 (the paper's literal count)
SIGMA_MEASURES = {"time": 0, "sliding": 1, "count": 2}

_PI = math.pi
#: increments a chunk of nodes holds (a thread's scratch: 4.5 MB): the chunk's increments are
#: swept frame by frame along the rows of the frame-major (K, N) arrays, 612 nodes (4.9 kB of
#: pressure a row) for 214 increments; chunks of 64 to 4096 nodes took the same time within
#: 6 %, runs of 64 nodes for 32 increments 1.5x longer (the prefetcher)
_CHUNK_INCREMENTS = 2**17
#: nodes per thread below which one thread does the whole surface
_THREAD_NODES = 4096
#: columns of the kernel's scratch sums, a row per node of a chunk
_LAM, _CNT, _S2, _C2, _WTH, _DIST, _WORK, _AXIAL, _MEAN, _SQ, _SIZE = range(11)
_ACC_ROWS = 11
#: rows of the kernel's out after the named fields: frictional work, length of the ML axis
#: projected on the tangent plane (the frame's check)
_WORK_ROW, _LENGTH_ROW = 8, 9
#: Cephes' atan: tan(3 pi / 8), the bits of pi / 2 beyond its float64, and the rational's
#: coefficients (numerator; denominator after its leading 1)
_TAN_3PI_8 = 2.41421356237309504880
_MOREBITS = 6.123233995736765886130e-17
_ATAN_P = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
           -1.228866684490136173410e2, -6.485021904942025371773e1)  # fmt: skip
_ATAN_Q = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
           4.853903996359136964868e2, 1.945506571482613964425e2)  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def _frame(normals, a, i, f, r):
    """Row r of f (M, 7): e1 = a - (a.n) n normalised and e2 = n x e1 at node i, then the
    length of a - (a.n) n."""
    n0, n1, n2 = normals[i, 0], normals[i, 1], normals[i, 2]
    an = a[0] * n0 + a[1] * n1 + a[2] * n2
    x, y, z = a[0] - an * n0, a[1] - an * n1, a[2] - an * n2
    h = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / h, y / h, z / h
    f[r, 0], f[r, 1], f[r, 2] = x, y, z
    f[r, 3] = n1 * z - n2 * y
    f[r, 4] = n2 * x - n0 * z
    f[r, 5] = n0 * y - n1 * x
    f[r, 6] = h


@numba.njit(cache=True, error_model="numpy")
def _frames(normals, a, f):
    """:func:`_frame` of every node into f (N, 7)."""
    for i in range(normals.shape[0]):
        _frame(normals, a, i, f, i)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _axis_angles(c1, c2, m):
    """c1[:m] = the angle in [0, pi) of the axis of each (c1, c2) [rad]: Cephes' atan of
    |c2| / |c1| (reduced to |t| <= 0.66 about 0, pi/4 or pi/2, then t + t z P(z) / Q(z) with
    z = t^2), branch-free so that the loop vectorises; within 1 ulp of pi of numpy's arctan2
    folded to [0, pi), at 5 ns an angle where numpy's took 30."""
    for q in range(m):
        u, v = c1[q], c2[q]
        ax, ay = abs(u), abs(v)
        big = ay > _TAN_3PI_8 * ax
        mid = ay > 0.66 * ax
        num = -ax if big else (ay - ax if mid else ay)
        den = ay if big else (ay + ax if mid else (ax if ax > 0.0 else 1.0))
        y0 = 0.5 * _PI if big else (0.25 * _PI if mid else 0.0)
        more = _MOREBITS if big else (0.5 * _MOREBITS if mid else 0.0)
        t = num / den
        z = t * t
        pz = (((_ATAN_P[0] * z + _ATAN_P[1]) * z + _ATAN_P[2]) * z + _ATAN_P[3]) * z + _ATAN_P[4]
        qz = (((z + _ATAN_Q[0]) * z + _ATAN_Q[1]) * z + _ATAN_Q[2]) * z + _ATAN_Q[3]
        qz = qz * z + _ATAN_Q[4]
        th = y0 + (t + t * z * pz / qz + more)
        flipped = _PI - th
        flipped = 0.0 if flipped >= _PI else flipped  # a tiny angle below pi rounds to pi
        c1[q] = flipped if (u < 0.0) != (v < 0.0) else th  # quadrant II or IV


@numba.njit(cache=True, nogil=True, error_model="numpy")
def accumulate(
    p, s, tau, dt, normal, a, end_rule, paper_rule, measure, slip_tol, p_min, lo, hi, out, pmo,
    frame, acc, c1, c2, w, size, node,
):  # fmt: skip
    """The cycle fields of the chunk of nodes lo..hi-1 into out (10, N) and pmo (N, 3): one
    pass over the chunk's history, frame by frame along the rows of the frame-major arrays,
    keeps the increments that count (their frame components, weight, size and node) and each
    node's sums in a row of its own; the axes' angles of the kept increments
    (:func:`_axis_angles`); a pass over them about each node's mean axis; the fields.

    p (K, N) pressure of the baseline frame and the cycle's frames; s (K, N, 3) accumulated
    slip; tau (K, N) shear traction, or (0, N) for none; dt (K,) increment durations (dt[0]
    unused); normal (N, 3) the outward normals; a the unit ML axis of the orientation frame
    (:func:`_frame`); measure a value of :data:`SIGMA_MEASURES`. Increments are j = 1..K-1.
    out receives per node: Lambda, n_active, thetabar, sigma, sigma_star, cross_shear, pmo
    angle (the axial thetabar), sliding distance, frictional work (0 without tau), the
    frame's projected length; pmo the pmo angle as a global unit vector. Scratch for M >=
    hi - lo nodes: frame (M, 7), acc (M, 11), c1, c2, w, size and node ((K - 1) M). It
    releases the GIL: threads run disjoint chunks, each with scratch of its own.
    """
    k = p.shape[0]
    has_tau = tau.shape[0] == k
    acc[:] = 0.0
    for ii in range(hi - lo):
        _frame(normal, a, lo + ii, frame, ii)
    m = np.int64(0)  # not a literal 0: _axis_angles(c1, c2, m) compiles once, for int64
    for j in range(1, k):
        for i in range(lo, hi):
            ii = i - lo
            p0 = p[j - 1, i]
            p1 = p[j, i]
            if not (p0 > 0.0 and p1 > 0.0):
                continue
            dx = s[j, i, 0] - s[j - 1, i, 0]
            dy = s[j, i, 1] - s[j - 1, i, 1]
            dz = s[j, i, 2] - s[j - 1, i, 2]
            dn = dx * normal[i, 0] + dy * normal[i, 1] + dz * normal[i, 2]
            dx -= dn * normal[i, 0]
            dy -= dn * normal[i, 1]
            dz -= dn * normal[i, 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            if not d > slip_tol:
                continue
            phat = p1 if end_rule else 0.5 * (p0 + p1)
            u = dx * frame[ii, 0] + dy * frame[ii, 1] + dz * frame[ii, 2]
            v = dx * frame[ii, 3] + dy * frame[ii, 4] + dz * frame[ii, 5]
            wij = phat * d
            sz = dt[j] if measure == 0 else (d if measure == 1 else 1.0)
            c1[m] = u
            c2[m] = v
            w[m] = wij
            size[m] = sz
            node[m] = ii
            m += 1
            acc[ii, _SIZE] += sz
            acc[ii, _CNT] += 1.0
            acc[ii, _LAM] += wij
            r = phat / d
            acc[ii, _S2] += 2.0 * r * u * v
            acc[ii, _C2] += r * (u * u - v * v)
            if phat > p_min:
                acc[ii, _DIST] += d
            if has_tau:
                t1 = abs(tau[j, i])
                acc[ii, _WORK] += (t1 if end_rule else 0.5 * (abs(tau[j - 1, i]) + t1)) * d
    _axis_angles(c1, c2, m)
    theta = c1
    if paper_rule:
        for q in range(m):
            acc[node[q], _WTH] += w[q] * theta[q]
    for ii in range(hi - lo):
        lam = acc[ii, _LAM]
        axial = 0.5 * math.atan2(acc[ii, _S2], acc[ii, _C2])
        if axial < 0.0:
            axial += _PI
        if axial >= _PI:
            axial = 0.0
        acc[ii, _AXIAL] = axial
        acc[ii, _MEAN] = acc[ii, _WTH] / lam if (paper_rule and lam > 0.0) else axial
    for q in range(m):
        ii = node[q]
        dth = theta[q] - acc[ii, _MEAN]
        if not paper_rule:  # wrap to [-pi/2, pi/2): |dth| < pi before
            if dth >= 0.5 * _PI:
                dth -= _PI
            elif dth < -0.5 * _PI:
                dth += _PI
        acc[ii, _SQ] += (w[q] * dth) ** 2 / size[q]
    for ii in range(hi - lo):
        i = lo + ii
        out[_LENGTH_ROW, i] = frame[ii, 6]
        cnt = acc[ii, _CNT]
        if cnt == 0.0:  # no increment counts: every field 0, the pmo axis along e1
            for c in range(_LENGTH_ROW):
                out[c, i] = 0.0
            for c in range(3):
                pmo[i, c] = frame[ii, c]
            continue
        lam = acc[ii, _LAM]
        s2 = acc[ii, _S2]
        c2_sum = acc[ii, _C2]
        axial = acc[ii, _AXIAL]
        sigma = math.sqrt(acc[ii, _SQ] * (acc[ii, _SIZE] / cnt)) / cnt  # eq. 5, mean size
        sigma0 = lam * _PI / (math.sqrt(12.0) * cnt**1.5)
        out[0, i] = lam
        out[1, i] = cnt
        out[2, i] = acc[ii, _MEAN]
        out[3, i] = sigma
        out[4, i] = sigma / sigma0 if sigma0 > 0.0 else 0.0
        # CS >= 0 exactly: rounding of |(s2, c2)| / lam can give -1e-17 for straight sliding
        cs = 0.5 * (1.0 - math.sqrt(s2 * s2 + c2_sum * c2_sum) / lam) if lam > 0.0 else 0.0
        out[5, i] = max(cs, 0.0)
        out[6, i] = axial
        out[7, i] = acc[ii, _DIST]
        out[_WORK_ROW, i] = acc[ii, _WORK]
        ca, sa = math.cos(axial), math.sin(axial)
        for c in range(3):
            pmo[i, c] = ca * frame[ii, c] + sa * frame[ii, 3 + c]


def _unit_axis(ml_axis: np.ndarray) -> np.ndarray:
    """The medial-lateral axis as a unit 3-vector (an error for anything else)."""
    a = np.asarray(ml_axis, dtype=np.float64)
    norm = np.linalg.norm(a)
    if a.shape != (3,) or not np.isfinite(norm):
        raise WearpostError(f"the medial-lateral axis {a.tolist()} is not a finite 3-vector")
    if norm == 0:
        raise WearpostError(f"the medial-lateral axis {a.tolist()} is the zero vector")
    return a / norm


def _durations(time, p: np.ndarray, measure: str, source: str | None) -> np.ndarray:
    """(K,) increment durations dt[j] = t_j - t_j-1 (dt[0] = 1, unused); all 1 for equal
    increments (``time`` None); an error where the time measure meets an increment with a
    node in contact at both ends (p (K, N)) whose time does not grow."""
    k = p.shape[0]
    if time is None:
        return np.ones(k)
    t = np.asarray(time, dtype=np.float64)
    if t.shape != (k,):
        raise WearpostError(f"time {t.shape} does not match the {k} frames of pressure")
    dt = np.r_[1.0, np.diff(t)]
    for j in np.flatnonzero(~(dt > 0)) if measure == "time" else ():
        if ((p[j - 1] > 0) & (p[j] > 0)).any():
            raise WearpostError(
                f"the cycle's frame {j} (t = {t[j]:g}) does not come after frame {j - 1} "
                f"(t = {t[j - 1]:g}), and nodes slide in contact between them: sigma* by "
                "time needs growing times (--sigma-measure sliding or count does not)",
                source,
            )
    return dt


def _check_frame(length: np.ndarray, a: np.ndarray, source: str | None) -> None:
    """An error where the unit axis ``a`` projects shorter than 1e-6 on a tangent plane."""
    bad = ~(length >= 1e-6)
    if bad.any():
        raise WearpostError(
            f"the medial-lateral axis {a.tolist()} is normal to the surface at "
            f"{int(bad.sum())} nodes: choose another --ml-axis",
            source,
        )


def orientation_frame(
    normals: np.ndarray, ml_axis: np.ndarray, source: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """e1 = ML axis projected on each node's tangent plane, e2 = n x e1 (docs/method.md section 2);
    ``source`` (the file of the normals) is named in the error of an axis normal to them."""
    a = _unit_axis(ml_axis)
    nrm = np.ascontiguousarray(normals, dtype=np.float64)
    f = np.empty((len(nrm), 7))
    _frames(nrm, a, f)
    _check_frame(f[:, 6], a, source)
    return f[:, :3].copy(), f[:, 3:6].copy()


#: the kernel's per-node outputs, in the order of its out rows, with their units
#: (L = length, F = force, "1" = dimensionless, rad = radians)
FIELDS = {
    "tribological_intensity": "F/L",
    "n_active": "1",
    "dominant_orientation": "rad",
    "sigma": "F/L",
    "sigma_star": "1",
    "cross_shear": "1",
    "pmo_angle": "rad",
    "sliding_distance": "L",
}


def crossing_fields(
    pressure: np.ndarray,
    slip: np.ndarray,
    normals: np.ndarray,
    ml_axis: np.ndarray = (1.0, 0.0, 0.0),
    pressure_rule: str = "trapezoid",
    orientation: str = "axial",
    slip_tol: float = 0.0,
    p_min: float = 0.0,
    shear: np.ndarray | None = None,
    source: str | None = None,
    measure: str = "time",
    time: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Per-node cycle fields from a baseline frame plus the cycle's frames.

    pressure (K, N) [F/L^2] and slip (K, N, 3) [L] hold row 0 = the baseline state and rows
    1..K-1 = the cycle's frames; normals (N, 3) outward unit normals. ``slip_tol`` [L]: an
    increment that slides no more has no weight; ``p_min`` [F/L^2]: pressure above which
    sliding counts toward the sliding distance. ``measure`` sizes an increment in eq. 5
    (:data:`SIGMA_MEASURES`); ``time`` (K,) the frames' times for "time" (None: equal
    increments). Returns the arrays named in :data:`FIELDS`
    plus ``pmo_direction`` (N, 3), the principal molecular orientation as a global vector,
    and, where ``shear`` (K, N) [F/L^2] is given, ``frictional_work`` [F/L]. ``source``, the
    file the arrays came from, is named in the errors about them.
    """
    if pressure_rule not in PRESSURE_RULES:
        raise WearpostError(f"unknown pressure rule {pressure_rule!r} (trapezoid or end)")
    if orientation not in ORIENTATION_RULES:
        raise WearpostError(f"unknown orientation rule {orientation!r} (axial or paper)")
    if measure not in SIGMA_MEASURES:
        raise WearpostError(f"unknown sigma measure {measure!r} ({', '.join(SIGMA_MEASURES)})")
    p = np.ascontiguousarray(pressure, dtype=np.float64)
    s = np.ascontiguousarray(slip, dtype=np.float64)
    nrm = np.ascontiguousarray(normals, dtype=np.float64)
    k, n = p.shape
    if k < 2:
        raise WearpostError("a cycle needs at least one increment (two frames)", source)
    if s.shape != (k, n, 3) or nrm.shape != (n, 3):
        raise WearpostError(f"slip {s.shape} / normals {nrm.shape} do not match pressure {p.shape}")
    a = _unit_axis(ml_axis)
    dt = _durations(time, p, measure, source)
    if shear is None:
        tau = np.zeros((0, n))
    else:
        tau = np.ascontiguousarray(shear, dtype=np.float64)
        if tau.shape != (k, n):
            raise WearpostError(f"shear {tau.shape} does not match pressure {p.shape}")
    out = np.empty((_LENGTH_ROW + 1, n))
    pmo = np.empty((n, 3))
    args = (
        p, s, tau, dt, nrm, a,
        PRESSURE_RULES[pressure_rule], ORIENTATION_RULES[orientation], SIGMA_MEASURES[measure],
        float(slip_tol), float(p_min),
    )  # fmt: skip
    nodes = max(1, min(n, _CHUNK_INCREMENTS // (k - 1)))
    chunks = iter(range(0, n, nodes))  # taken one at a time by the threads (next() holds the GIL)

    def work(first: int, last: int) -> None:
        """One thread (of index ``first``): chunks until none is left, in scratch of its own."""
        frame, acc = np.empty((nodes, 7)), np.empty((nodes, _ACC_ROWS))
        c1, c2, w, size = np.empty((4, (k - 1) * nodes))
        node = np.empty((k - 1) * nodes, dtype=np.int32)
        for lo in chunks:
            hi = min(lo + nodes, n)
            accumulate(*args, lo, hi, out, pmo, frame, acc, c1, c2, w, size, node)

    over_ranges(work, max(1, min(numba.config.NUMBA_NUM_THREADS, n // _THREAD_NODES)))
    _check_frame(out[_LENGTH_ROW], a, source)
    fields = dict(zip(FIELDS, out, strict=False))
    fields["n_active"] = fields["n_active"].astype(np.int64)
    if shear is not None:
        fields["frictional_work"] = out[_WORK_ROW]
    del fields["pmo_angle"]
    fields["pmo_direction"] = pmo
    return fields
