"""The contact resultants of each frame from nodal pressures: contact area, normal force,
peak and mean pressure, centre of pressure (docs/method.md sections 5.2-5.3).

The contact area has three estimators (:data:`AREA_ESTIMATORS`), all from nodal pressures:

- ``rim`` (default): a sub-element reconstruction of the contact edge. p^2 of a Hertzian
  patch, p0^2 (1 - r^2/a^2), is a quadratic that goes linearly through zero at the rim,
  and the solver's rim nodes carry pressures averaged with faces out of contact. So the
  nodes whose edge neighbours are all loaded (the interior) keep q = p^2, the two rings of
  nodes around them get q extrapolated from them by a local least-squares quadratic
  (exact for Hertz; never beyond the tangent plane; see :func:`rim_field`), and the area
  is where the interpolated q > 0. The normal force and the centre of pressure are
  integrated inside the tangent-plane (linear) extrapolation's edge, which lies just
  outside: the averaged-down rim pressures, interpolated, under-integrate inside the edge.
- ``film``: where the interpolated pressure exceeds the threshold (a pressure-sensitive
  film); with exact zeros off contact every face with a loaded node counts almost whole.
- ``tributary``: the sum of the lumped nodal areas of the nodes with p > threshold (what
  Abaqus reports as CAREA).

``rim`` and ``film`` sample their field on a fixed parametric sub-grid of each face in a
numba loop over frames (in threads over frame ranges), so (K, N) pressures need no K x
faces x cells temporaries.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from scipy import sparse

from .errors import WearpostError
from .model import Surface
from .quadrature import SurfaceQuadrature, as_quadrature, tangent_offsets
from .threads import over_ranges

#: contact-area estimators (see the module docstring); the first is the default
AREA_ESTIMATORS = ("rim", "film", "tributary")


@numba.njit(cache=True, nogil=True)
def _add_contact_area(
    field, level, pressure, x, conn, shape, weights, convex, area, force, moment, k0, k1
):  # fmt: skip
    """Per frame k in [k0, k1), over the faces with a node above ``level`` and their sub-grid
    cells c where the interpolated ``field`` > ``level``: area[k] += weights[m, c];
    force[k] += weights[m, c] * p(c) and moment[k] += weights[m, c] * p(c) x(c), p and x
    interpolated from ``pressure`` (K, N) and ``x`` (N, 3) (give a (0, N) pressure to skip
    the resultants)."""
    n_faces, n_nodes = conn.shape
    n_cells = shape.shape[0]
    resultants = pressure.shape[0] > 0
    for k in range(k0, k1):
        values = np.empty(n_nodes)
        total = 0.0
        f_k = 0.0
        m_k = np.zeros(3)
        for m in range(n_faces):
            lo = np.inf
            hi = -np.inf
            for a in range(n_nodes):
                v = field[k, conn[m, a]]
                values[a] = v
                lo = min(lo, v)
                hi = max(hi, v)
            if hi <= level:
                continue
            whole = convex and lo > level
            if whole and not resultants:
                for c in range(n_cells):
                    total += weights[m, c]
                continue
            for c in range(n_cells):
                if not whole:
                    v = 0.0
                    for a in range(n_nodes):
                        v += shape[c, a] * values[a]
                    if v <= level:
                        continue
                total += weights[m, c]
                if resultants:
                    pc = 0.0
                    xc = np.zeros(3)
                    for a in range(n_nodes):
                        node = conn[m, a]
                        pc += shape[c, a] * pressure[k, node]
                        for d in range(3):
                            xc[d] += shape[c, a] * x[node, d]
                    f_k += weights[m, c] * pc
                    for d in range(3):
                        m_k[d] += weights[m, c] * pc * xc[d]
        area[k] += total
        if resultants:
            force[k] += f_k
            for d in range(3):
                moment[k, d] += m_k[d]


@numba.njit(cache=True, nogil=True)
def _extrapolate(start, k, offset, q, loaded, interior, bound, grad, grad2, hess, out):
    """Per frame f: out[f] (N,) by :func:`rim_field`'s rule from q (K, N) and the fits at
    the ``interior`` nodes (``grad`` (K, N, 2); ``grad2`` (K, N, 2) and ``hess`` (K, N, 3)
    as (h11, h12, h22)): q there, extrapolated over two rings around them at most
    ``bound`` (K, N), then the rest from ``loaded`` (K, N). The node pairs (i, k) are
    grouped by i, node i's at ``start[i]:start[i + 1]``, with x_k - x_i in i's tangent
    basis ``offset`` (P, 2), and symmetric."""
    n = q.shape[1]
    best = np.empty(n)
    source = np.empty(n, np.intp)
    through = np.empty(n, np.intp)
    for f in range(q.shape[0]):
        value = out[f]
        g, g2, h = grad[f].copy(), grad2[f].copy(), hess[f].copy()
        reached = interior[f].copy()
        for j in range(n):
            value[j] = q[f, j] if reached[j] else np.nan
        for _ in range(2):
            source[:] = -1
            for i in range(n):
                if not reached[i]:
                    continue
                for pair in range(start[i], start[i + 1]):
                    j = k[pair]
                    if reached[j]:
                        continue
                    dx, dy = offset[pair, 0], offset[pair, 1]
                    linear = value[i] + (g[i, 0] * dx + g[i, 1] * dy)
                    form = h[i, 0] * (dx * dx) + 2.0 * h[i, 1] * dx * dy + h[i, 2] * (dy * dy)
                    curved = value[i] + (g2[i, 0] * dx + g2[i, 1] * dy) + 0.5 * form
                    estimate = np.minimum(linear, curved)
                    # the smallest estimate at j, the first of equal ones, NaN only without
                    # another
                    if (
                        source[j] < 0
                        or estimate < best[j]
                        or (np.isnan(best[j]) and not np.isnan(estimate))
                    ):
                        best[j], source[j], through[j] = estimate, i, pair
            for j in range(n):
                i = source[j]
                if i < 0:
                    continue
                dx, dy = offset[through[j], 0], offset[through[j], 1]
                value[j] = np.minimum(best[j], bound[f, j])
                g[j, 0], g[j, 1] = g[i, 0], g[i, 1]
                g2[j, 0] = g2[i, 0] + (h[i, 0] * dx + h[i, 1] * dy)
                g2[j, 1] = g2[i, 1] + (h[i, 1] * dx + h[i, 2] * dy)
                h[j, 0], h[j, 1], h[j, 2] = h[i, 0], h[i, 1], h[i, 2]
                reached[j] = True
        for j in range(n):
            if not reached[j] and loaded[f, j]:
                value[j] = q[f, j]
        for j in range(n):
            if not reached[j] and not loaded[f, j]:
                top = 1.0
                for pair in range(start[j], start[j + 1]):
                    if loaded[f, k[pair]]:
                        top = max(top, value[k[pair]])
                value[j] = -top


def rim_field(quad: SurfaceQuadrature, pressure: np.ndarray, threshold: float = 0.0) -> np.ndarray:
    """The signed fields q (K, N, 2) [pressure^2] whose zero levels are the ``rim`` edges:
    ``[..., 0]`` the quadratic reconstruction (the contact area), ``[..., 1]`` the tangent-
    plane one, which lies outside it (the region of the force and centre of pressure).

    Per frame: loaded nodes have p > threshold; the interior is the loaded nodes whose edge
    neighbours are all loaded, with q = p^2 - threshold^2. At each interior node q is
    fitted in its tangent plane by least squares over the other interior nodes: linearly
    (gradient g) over its face neighbours, the minimum-norm fit where they do not span the
    plane, and quadratically (gradient g2, Hessian H) over those up to two face rings away
    where at least five give a well-conditioned fit (else g2 = g, H = 0). The extrapolation
    then goes out two rings of face neighbours: a node j next to reached ones gets the
    smallest over them of q_i + g_i . d (tangent plane) or of min(that, q_i + g2_i . d +
    d.H_i.d / 2) (quadratic, never beyond the tangent plane), d = x_j - x_i, and carries
    that neighbour's fit on (g, g2 + H d, H), at most (n_j p_j)^2 - threshold^2 with n_j the
    number of faces at j. The solver's nodal value is the mean of its n_j faces'
    non-negative values there, so no face reaches more than n_j times it: an unloaded node
    stays at or below the threshold, a rim node with a small averaged pressure keeps the
    edge near it. The rest: a loaded node keeps p^2 - threshold^2 (a contact without an
    interior), an unloaded node gets minus the larger of 1 and the largest q of
    its loaded neighbours.

    The frames are independent: the fits of a block of frames are taken at once, over the
    disjoint copies of the surface that their nodes form, and the extrapolation is a numba
    loop over the frames (:func:`_extrapolate`).
    """
    i, k, offset, edge = quad.node_pairs()
    ring = _Pairs.grouped(i, k, offset, quad.surface.n_nodes)
    two_ring = _two_ring_pairs(quad)
    out = np.empty(pressure.shape + (2,))
    block = max(1, 2**18 // two_ring.i.size)  # frames: bounds the pair arrays
    for lo in range(0, pressure.shape[0], block):
        p = pressure[lo : lo + block]
        loaded = p > threshold
        q = np.where(loaded, p**2 - threshold**2, 0.0)
        rim, _, pair = ring.between(loaded, ~loaded)
        interior = loaded.copy()
        interior.reshape(-1)[rim[edge[pair]]] = False  # an edge neighbour unloaded
        bound = (quad.faces_per_node * np.maximum(p, 0.0)) ** 2 - threshold**2
        for m, fit in enumerate(_fits(ring, two_ring, q, interior)):
            grad, grad2, hess = (a.reshape(q.shape + (-1,)) for a in fit)
            args = (q, loaded, interior, bound, grad, grad2, hess, out[lo : lo + block, :, m])
            _extrapolate(ring.start, ring.k, ring.offset, *args)
    return out


class _Pairs(NamedTuple):
    """Directed node pairs (i, k) (P,) grouped by i, ``offset`` (P, 2) = x_k - x_i in node
    i's tangent basis [length], node i's pairs at ``start[i]:start[i + 1]``."""

    i: np.ndarray
    k: np.ndarray
    offset: np.ndarray
    start: np.ndarray

    @classmethod
    def grouped(cls, i: np.ndarray, k: np.ndarray, offset: np.ndarray, n: int) -> _Pairs:
        """The pairs of ``n`` nodes, ``i`` sorted."""
        return cls(i, k, offset, np.searchsorted(i, np.arange(n + 1)))

    def between(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pairs with a[i] and b[k] in each frame of ``a``, ``b`` (F, N) bool, frame by
        frame in pair order: i and k as indices into the frames' nodes flattened (F N,),
        and the pair indices."""
        n = a.shape[1]
        nodes = np.flatnonzero(a)
        own = nodes % n
        first = self.start[own]
        count = self.start[own + 1] - first
        pair = np.arange(count.sum()) + np.repeat(first + count - np.cumsum(count), count)
        shift = np.repeat(nodes - own, count)  # the index of the frame's node 0
        i, k = shift + self.i[pair], shift + self.k[pair]
        keep = b.reshape(-1)[k]
        return i[keep], k[keep], pair[keep]


def _fits(
    ring: _Pairs, two_ring: _Pairs, q: np.ndarray, interior: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
    """The quadratic and the tangent-plane fits (g, g2, H) of :func:`rim_field` over the
    ``interior`` nodes (F, N) of q (F, N), at the frames' nodes flattened: (F N, 2),
    (F N, 2), (F N, 3); only at the interior nodes with a face neighbour outside it, the
    only ones that :func:`_extrapolate` extrapolates from (0 elsewhere)."""
    flat = q.reshape(-1)
    front = np.zeros_like(interior)
    front.reshape(-1)[ring.between(interior, ~interior)[0]] = True
    i, k, pair = ring.between(front, interior)
    dx, dy = ring.offset[pair].T
    grad = _least_squares_gradient(i, dx, dy, flat[k] - flat[i], q.size)
    i, k, pair = two_ring.between(front, interior)
    grad2, hess = _least_squares_quadratic(i, two_ring.offset[pair], flat[k] - flat[i], grad)
    return (grad, grad2, hess), (grad, grad, np.zeros_like(hess))


def _least_squares_gradient(
    node: np.ndarray, dx: np.ndarray, dy: np.ndarray, dq: np.ndarray, n: int
) -> np.ndarray:
    """Per node, the g (2,) minimising sum (dq - g . d)^2 over its pairs (``node``, offsets
    d = (dx, dy), differences dq): (n, 2), the minimum-norm solution where the offsets do
    not span the plane (0 without pairs)."""
    sums = [
        np.bincount(node, w, minlength=n) for w in (dx * dx, dx * dy, dy * dy, dx * dq, dy * dq)
    ]
    grad = np.zeros((n, 2))
    some = np.flatnonzero(sums[0] + sums[2])  # the nodes with a non-zero offset
    a, b, c, r0, r1 = (s[some] for s in sums)
    det = a * c - b * b
    trace = a + c
    full = det > 1e-12 * trace**2
    with np.errstate(invalid="ignore", divide="ignore"):
        # the inverse [[c, -b], [-b, a]] / det, or for a rank-1 matrix M its pseudo-inverse
        # M / trace^2
        inv = np.where(
            full[:, None, None],
            np.stack([np.stack([c, -b], 1), np.stack([-b, a], 1)], 1) / det[:, None, None],
            np.stack([np.stack([a, b], 1), np.stack([b, c], 1)], 1) / trace[:, None, None] ** 2,
        )
    grad[some] = np.einsum("nab,nb->na", inv, np.stack([r0, r1], 1))
    return grad


def _two_ring_pairs(quad: SurfaceQuadrature) -> _Pairs:
    """The pairs of distinct nodes at most two face rings apart, in the tangent bases of
    :meth:`SurfaceQuadrature.node_pairs`."""
    i, k, _, _ = quad.node_pairs()
    n = quad.surface.n_nodes
    ring = sparse.csr_matrix((np.ones(i.size), (i, k)), shape=(n, n))
    two = (ring @ ring + ring).tocoo()
    keep = np.flatnonzero(two.row != two.col)
    keep = keep[np.argsort(two.row[keep], kind="stable")]  # grouped by i
    i2, k2 = two.row[keep].astype(np.intp), two.col[keep].astype(np.intp)
    return _Pairs.grouped(i2, k2, tangent_offsets(quad.surface, i2, k2), n)


def _least_squares_quadratic(
    node: np.ndarray, d: np.ndarray, dq: np.ndarray, grad: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per node, the g (2,) and symmetric H minimising sum (dq - g . d - d.H.d / 2)^2 over its
    pairs (``node``, sorted, offsets d (P, 2), differences dq): the gradients (n, 2) and
    Hessians (n, 3) as (h11, h12, h22); ``grad`` and 0 where a node has fewer than 5 pairs
    or their offsets, scaled by their rms length, give a normal matrix of condition above
    1e8."""
    n = grad.shape[0]
    grad2, hess = grad.copy(), np.zeros((n, 3))
    nodes, start, count = np.unique(node, return_index=True, return_counts=True)
    if not nodes.size:
        return grad2, hess
    scale = np.sqrt(np.add.reduceat((d**2).sum(axis=1), start) / count)
    u, v = d.T / np.repeat(scale, count)
    # (5, P): the sums over each node's pairs run along a contiguous axis (the fastest)
    monomials = np.stack([u, v, u * u / 2, u * v, v * v / 2])
    normal = np.add.reduceat(monomials[:, None] * monomials, start, axis=2).transpose(2, 0, 1)
    rhs = np.add.reduceat(monomials * dq, start, axis=1).T
    eig = np.linalg.eigvalsh(normal)
    good = (count >= 5) & (eig[:, 0] > 1e-8 * eig[:, -1])
    solution = np.linalg.solve(normal[good], rhs[good][:, :, None])[:, :, 0]
    h = scale[good][:, None]
    grad2[nodes[good]] = solution[:, :2] / h
    hess[nodes[good]] = solution[:, 2:] / h**2
    return grad2, hess


def contact_area(
    surface: Surface | SurfaceQuadrature,
    pressure: np.ndarray,
    estimator: str = AREA_ESTIMATORS[0],
    threshold: float = 0.0,
    subdivisions: int = 8,
) -> np.ndarray:
    """Contact area (K,) [length^2] of each frame of nodal pressures (K, N) by ``estimator``
    (one of :data:`AREA_ESTIMATORS`, see the module docstring); nodes count as loaded where
    p > ``threshold`` [pressure]. ``rim`` and ``film`` sample their field at the cell
    centroids of the fixed sub-grid of :meth:`SurfaceQuadrature.subgrid`."""
    return _estimate(as_quadrature(surface), pressure, estimator, threshold, subdivisions)[0]


def _estimate(
    quad: SurfaceQuadrature, pressure: np.ndarray, estimator: str, threshold: float,
    subdivisions: int, rim: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Area (K,), normal force (K,) and moment (K, 3) of each frame: the force and moment are
    those of the clipped pressure over the whole surface, except for ``rim``, where they
    are taken inside its tangent-plane edge only (the solver's rim nodes carry averaged
    pressures that the interpolation spreads over the faces out of contact). ``rim``: the
    :func:`rim_field` at these nodes when it was reconstructed on a larger surface (a
    region's share of the whole bearing surface's), else it is reconstructed here."""
    p = _check_pressure(quad, pressure)
    if estimator not in AREA_ESTIMATORS:
        raise WearpostError(
            f"unknown contact-area estimator {estimator!r} (known: {', '.join(AREA_ESTIMATORS)})"
        )
    if not np.isfinite(threshold) or threshold < 0:
        raise WearpostError(f"the contact pressure threshold must be >= 0, got {threshold}")
    if int(subdivisions) != subdivisions or subdivisions < 1:
        raise WearpostError(f"subdivisions must be a positive integer, got {subdivisions}")
    clipped = np.maximum(p, 0.0)
    force = clipped @ quad.nodal_weights
    moment = clipped @ quad.moment_weights
    if estimator == "tributary":
        return (p > threshold) @ quad.tributary_weights, force, moment
    area = np.zeros(p.shape[0])
    if estimator == "film":
        _sample(quad, subdivisions, p, threshold, clipped[:0], area, force, moment)
        return area, force, moment
    if rim is None:
        rim = rim_field(quad, p, threshold)
    if rim.shape != p.shape + (2,):
        raise WearpostError(f"the rim field has shape {rim.shape}, expected {p.shape + (2,)}")
    force, moment = np.zeros_like(force), np.zeros_like(moment)
    _sample(quad, subdivisions, rim[..., 0], 0.0, clipped[:0], area, force, moment)
    _sample(quad, subdivisions, rim[..., 1], 0.0, clipped, np.zeros_like(area), force, moment)
    return area, force, moment


def _sample(
    quad: SurfaceQuadrature, subdivisions: int, field: np.ndarray, level: float,
    pressure: np.ndarray, area: np.ndarray, force: np.ndarray, moment: np.ndarray,
) -> None:  # fmt: skip
    """Adds each frame's sub-grid area where ``field`` (K, N) > ``level`` to ``area``, and
    the resultants of ``pressure`` there to ``force`` and ``moment`` (see
    :func:`_add_contact_area`)."""
    field = np.ascontiguousarray(field)
    for block in quad.subgrid(int(subdivisions)).values():
        # with non-negative shape functions (tri3, quad4) a value inside a face lies between
        # its nodal values, so a face entirely above the level counts whole unsampled; a
        # face with no node above it counts nothing, on quadratic faces too, where the
        # interpolation overshoots between nodal values (negative corner weights)
        convex = bool((block.shape >= 0).all())
        args = (
            field, float(level), pressure, quad.surface.coordinates, block.connectivity,
            block.shape, block.weights, convex, area, force, moment,
        )  # fmt: skip
        over_ranges(lambda k0, k1, args=args: _add_contact_area(*args, k0, k1), field.shape[0])


def _check_pressure(quad: SurfaceQuadrature, pressure: np.ndarray) -> np.ndarray:
    n = quad.surface.n_nodes
    p = np.ascontiguousarray(pressure, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != n:
        raise WearpostError(f"pressure has shape {p.shape}, expected (K, {n})")
    return p


def frame_contact(
    surface: Surface | SurfaceQuadrature,
    pressure: np.ndarray,
    threshold: float = 0.0,
    subdivisions: int = 8,
    estimator: str = AREA_ESTIMATORS[0],
    rim: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Contact resultants of each frame from nodal pressures (K, N) [force/length^2];
    ``rim`` as for :func:`_estimate` (a region's share of the whole surface's edge).

    - ``contact_area`` (K,) [length^2]: :func:`contact_area` by ``estimator`` (the solver's
      negative values included: for ``film`` the zero crossing next to the contact edge then
      falls inside the face).
    - ``normal_force`` (K,) [force]: integral of p dA, p clipped at 0 first (docs/method.md
      section 2), over the whole surface; for ``rim`` inside its tangent-plane edge (see
      :func:`_estimate`).
    - ``max_pressure`` (K,): the largest nodal pressure (clipped at 0).
    - ``mean_pressure`` (K,): normal_force / contact_area, 0 where contact_area is 0.
    - ``centre_of_pressure`` (K, 3) [length]: integral of p x dA / normal_force (over the
      same region) in the reference configuration, NaN where normal_force is 0.
    """
    quad = as_quadrature(surface)
    area, force, moment = _estimate(quad, pressure, estimator, threshold, subdivisions, rim)
    clipped = np.maximum(_check_pressure(quad, pressure), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(area > 0, force / area, 0.0)
        centre = np.where((force > 0)[:, None], moment / force[:, None], np.nan)
    return {
        "contact_area": area,
        "normal_force": force,
        "max_pressure": clipped.max(axis=1),
        "mean_pressure": mean,
        "centre_of_pressure": centre,
    }
