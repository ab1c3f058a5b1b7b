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
    interior), an unloaded node gets minus the largest q of its loaded neighbours (-1
    without any).
    """
    i, k, offset, edge = quad.node_pairs()
    i2, k2, offset2 = _two_ring_pairs(quad)
    n = quad.surface.n_nodes
    dx, dy = offset[:, 0], offset[:, 1]
    out = np.empty(pressure.shape + (2,))
    for f, p in enumerate(pressure):
        loaded = p > threshold
        q = np.where(loaded, p**2 - threshold**2, 0.0)
        interior = loaded & (np.bincount(i[edge], ~loaded[k[edge]], minlength=n) == 0)
        both = interior[i] & interior[k]
        grad = _least_squares_gradient(i[both], dx[both], dy[both], q[k[both]] - q[i[both]], n)
        near = np.flatnonzero(interior[i2] & interior[k2])
        fit = _least_squares_quadratic(i2[near], offset2[near], q[k2[near]] - q[i2[near]], grad)
        flat = (grad, np.zeros((n, 3)))
        for m, (grad2, hess) in enumerate((fit, flat)):
            result = _extrapolate(quad, p, threshold, q, interior, grad, grad2, hess)
            rest = np.isnan(result)
            result[rest & loaded] = q[rest & loaded]
            open_ = rest & ~loaded
            beside = open_[i] & loaded[k]
            neighbour = np.full(n, 1.0)
            np.maximum.at(neighbour, i[beside], result[k[beside]])
            result[open_] = -neighbour[open_]
            out[f, :, m] = result
    return out


def _extrapolate(
    quad: SurfaceQuadrature, p: np.ndarray, threshold: float, q: np.ndarray,
    interior: np.ndarray, grad: np.ndarray, grad2: np.ndarray, hess: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """q (N,) at the interior nodes and the two rings around them by :func:`rim_field`'s
    rule from the interior's fits (``grad`` (N, 2); ``grad2`` (N, 2) and ``hess`` (N, 3) as
    (h11, h12, h22)), NaN elsewhere."""
    i, k, offset, _ = quad.node_pairs()
    reached = interior.copy()
    grad, grad2, hess = grad.copy(), grad2.copy(), hess.copy()
    result = np.where(reached, q, np.nan)
    for _ in range(2):
        step = np.flatnonzero(reached[i] & ~reached[k])
        if not step.size:
            break
        src, d = i[step], offset[step]
        linear = result[src] + (grad[src] * d).sum(axis=1)
        curved = result[src] + (grad2[src] * d).sum(axis=1) + 0.5 * _quadratic_form(hess[src], d)
        estimate = np.minimum(linear, curved)
        order = np.lexsort((estimate, k[step]))  # by target node, smallest first
        first = order[np.r_[True, np.diff(k[step][order]) > 0]]
        src, target, d = src[first], k[step][first], d[first]
        bound = (quad.faces_per_node[target] * np.maximum(p[target], 0.0)) ** 2
        result[target] = np.minimum(estimate[first], bound - threshold**2)
        grad[target] = grad[src]
        grad2[target] = grad2[src] + _hessian_times(hess[src], d)
        hess[target] = hess[src]
        reached[target] = True
    return result


def _least_squares_gradient(
    node: np.ndarray, dx: np.ndarray, dy: np.ndarray, dq: np.ndarray, n: int
) -> np.ndarray:
    """Per node, the g (2,) minimising sum (dq - g . d)^2 over its pairs (``node``, offsets
    d = (dx, dy), differences dq): (n, 2), the minimum-norm solution where the offsets do
    not span the plane (0 without pairs)."""
    a = np.bincount(node, dx * dx, minlength=n)
    b = np.bincount(node, dx * dy, minlength=n)
    c = np.bincount(node, dy * dy, minlength=n)
    r = np.stack(
        [np.bincount(node, dx * dq, minlength=n), np.bincount(node, dy * dq, minlength=n)], 1
    )
    det = a * c - b * b
    trace = a + c
    full = det > 1e-12 * trace**2
    with np.errstate(invalid="ignore", divide="ignore"):
        # the inverse [[c, -b], [-b, a]] / det, or for a rank-1 (or zero) matrix M its
        # pseudo-inverse M / trace^2
        inv = np.where(
            full[:, None, None],
            np.stack([np.stack([c, -b], 1), np.stack([-b, a], 1)], 1) / det[:, None, None],
            np.stack([np.stack([a, b], 1), np.stack([b, c], 1)], 1) / trace[:, None, None] ** 2,
        )
    inv[trace == 0] = 0.0
    return np.einsum("nab,nb->na", inv, r)


def _two_ring_pairs(quad: SurfaceQuadrature) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Directed pairs (i, k) of distinct nodes at most two face rings apart, sorted by i, and
    x_k - x_i (P, 2) in node i's tangent basis (that of :meth:`SurfaceQuadrature.node_pairs`)."""
    i, k, _, _ = quad.node_pairs()
    n = quad.surface.n_nodes
    ring = sparse.csr_matrix((np.ones(i.size), (i, k)), shape=(n, n))
    two = (ring @ ring + ring).tocoo()
    keep = np.flatnonzero(two.row != two.col)
    keep = keep[np.argsort(two.row[keep], kind="stable")]  # grouped by i
    i2, k2 = two.row[keep].astype(np.intp), two.col[keep].astype(np.intp)
    return i2, k2, tangent_offsets(quad.surface, i2, k2)


def _quadratic_form(hess: np.ndarray, d: np.ndarray) -> np.ndarray:
    """d.H.d for H stored as (h11, h12, h22) (P, 3) and offsets d (P, 2)."""
    return (
        hess[:, 0] * d[:, 0] ** 2 + 2 * hess[:, 1] * d[:, 0] * d[:, 1] + hess[:, 2] * d[:, 1] ** 2
    )


def _hessian_times(hess: np.ndarray, d: np.ndarray) -> np.ndarray:
    """H d (P, 2) for H stored as (h11, h12, h22) (P, 3)."""
    return np.stack(
        [hess[:, 0] * d[:, 0] + hess[:, 1] * d[:, 1], hess[:, 1] * d[:, 0] + hess[:, 2] * d[:, 1]],
        1,
    )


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
    u, v = (d / np.repeat(scale, count)[:, None]).T
    monomials = np.stack([u, v, u * u / 2, u * v, v * v / 2], axis=1)  # (P, 5)
    normal = np.add.reduceat(monomials[:, :, None] * monomials[:, None, :], start)
    rhs = np.add.reduceat(monomials * dq[:, None], start)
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
