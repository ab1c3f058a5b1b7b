"""Integrals over the bearing surface in the reference configuration (docs/method.md section 5).

Every face is isoparametric: the geometry and the nodal fields are interpolated by the same
shape functions of the face's own type, so curved quadratic faces are integrated on their
curved shape. Reference elements:

- triangles (``triangle``, ``triangle6``): (r, s) with r, s >= 0, r + s <= 1; barycentrics
  L = (1 - r - s, r, s) for corners 0, 1, 2; tri6 mid-edge nodes on edges 0-1, 1-2, 2-0.
- quads (``quad``, ``quad8``): (xi, eta) in [-1, 1]^2; corners (-1,-1), (1,-1), (1,1),
  (-1,1); quad8 (serendipity) mid-edge nodes on edges 0-1, 1-2, 2-3, 3-0.

Gauss rules (the same for the linear and quadratic face of a shape):

- triangles: the 7-point degree-5 rule of Radon (1948, Monatsh. Math. 52:286), as tabulated
  by Dunavant (1985, Int. J. Numer. Meth. Eng. 21:1129) for degree 5. Exact for a quadratic
  field times the quadratic |J| of a flat tri6 with displaced mid-edge nodes (degree 4).
- quads: 3 x 3 Gauss-Legendre, exact to degree 5 in each of xi and eta. Exact for a
  serendipity field (degree 2 in each) times the |J| of a flat quad8 (degree 3 in each).

Integrating a nodal field u is then one matrix-vector product: integral of u dA =
sum_i u_i W_i with the consistent nodal weights W_i = integral of N_i dA.

The contact resultants of a frame (area, force, centre of pressure) are
:mod:`wearpost.contact`'s.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import WearpostError
from .model import Surface

# ---------------------------------------------------------------------------------------
# shape functions: points (P, 2) -> N (P, n), dN/d(r, s) or dN/d(xi, eta) (P, n, 2)

_QUAD_CORNERS = np.array([(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)])
_QUAD8_MIDS = np.array([(0.0, -1.0), (1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)])
_TRI_DL = np.array([(-1.0, -1.0), (1.0, 0.0), (0.0, 1.0)])  # dL_a/d(r, s)
_TRI_EDGES = ((0, 1), (1, 2), (2, 0))
#: the boundary of each face type as a cycle of its nodes (mid-edge nodes between corners)
_BOUNDARY = {
    "triangle": (0, 1, 2),
    "triangle6": (0, 3, 1, 4, 2, 5),
    "quad": (0, 1, 2, 3),
    "quad8": (0, 4, 1, 5, 2, 6, 3, 7),
}


def _barycentric(points: np.ndarray) -> np.ndarray:
    r, s = points[:, 0], points[:, 1]
    return np.stack([1.0 - r - s, r, s], axis=1)


def _tri3(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lam = _barycentric(points)
    return lam, np.broadcast_to(_TRI_DL, (len(points), 3, 2)).copy()


def _tri6(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lam = _barycentric(points)
    n = [lam[:, a] * (2.0 * lam[:, a] - 1.0) for a in range(3)]
    dn = [(4.0 * lam[:, a] - 1.0)[:, None] * _TRI_DL[a] for a in range(3)]
    for a, b in _TRI_EDGES:
        n.append(4.0 * lam[:, a] * lam[:, b])
        dn.append(4.0 * (lam[:, b][:, None] * _TRI_DL[a] + lam[:, a][:, None] * _TRI_DL[b]))
    return np.stack(n, axis=1), np.stack(dn, axis=1)


def _quad4(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    xi, eta = points[:, :1], points[:, 1:]
    xa, ea = _QUAD_CORNERS[:, 0], _QUAD_CORNERS[:, 1]
    fx, fe = 1.0 + xi * xa, 1.0 + eta * ea
    return 0.25 * fx * fe, 0.25 * np.stack([xa * fe, ea * fx], axis=2)


def _quad8(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    xi, eta = points[:, :1], points[:, 1:]
    xa, ea = _QUAD_CORNERS[:, 0], _QUAD_CORNERS[:, 1]
    fx, fe = 1.0 + xi * xa, 1.0 + eta * ea
    n_c = 0.25 * fx * fe * (xi * xa + eta * ea - 1.0)
    dn_c = 0.25 * np.stack(
        [xa * fe * (2.0 * xi * xa + eta * ea), ea * fx * (xi * xa + 2.0 * eta * ea)], axis=2
    )
    xm, em = _QUAD8_MIDS[:, 0], _QUAD8_MIDS[:, 1]
    bx, be = 1.0 - xi**2, 1.0 - eta**2
    on_xi = xm == 0.0  # nodes 4, 6 (edges along xi); nodes 5, 7 have eta_a = 0
    fx, fe = 1.0 + xi * xm, 1.0 + eta * em
    n_m = np.where(on_xi, 0.5 * bx * fe, 0.5 * fx * be)
    dn_m = np.stack(
        [np.where(on_xi, -xi * fe, 0.5 * xm * be), np.where(on_xi, 0.5 * em * bx, -eta * fx)],
        axis=2,
    )
    return np.concatenate([n_c, n_m], axis=1), np.concatenate([dn_c, dn_m], axis=1)


_SHAPES: dict[str, Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]] = {
    "triangle": _tri3,
    "triangle6": _tri6,
    "quad": _quad4,
    "quad8": _quad8,
}

# ---------------------------------------------------------------------------------------
# Gauss rules on the reference elements: points (Q, 2), weights (Q,) summing to the
# reference area (1/2 for the triangle, 4 for the square)


def _tri7() -> tuple[np.ndarray, np.ndarray]:
    # Radon's 7-point degree-5 rule (Dunavant 1985, degree 5):
    # the centroid and two orbits (a, a, 1 - 2a) with a = (6 -+ sqrt 15)/21; weights
    # 9/40 and (155 -+ sqrt 15)/1200 for a triangle of unit area.
    r15 = np.sqrt(15.0)
    lam, w = [(1 / 3, 1 / 3, 1 / 3)], [9 / 40]
    for a, wa in (((6 - r15) / 21, (155 - r15) / 1200), ((6 + r15) / 21, (155 + r15) / 1200)):
        b = 1.0 - 2.0 * a
        lam += [(b, a, a), (a, b, a), (a, a, b)]
        w += [wa] * 3
    return np.array(lam)[:, 1:], 0.5 * np.array(w)


def _gauss3x3() -> tuple[np.ndarray, np.ndarray]:
    # 3-point Gauss-Legendre (0, +-sqrt(3/5); weights 8/9, 5/9) in each direction
    # (Abramowitz & Stegun 1964, Table 25.4).
    x = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
    w = np.array([5 / 9, 8 / 9, 5 / 9])
    xi, eta = np.meshgrid(x, x, indexing="ij")
    return np.stack([xi.ravel(), eta.ravel()], axis=1), np.outer(w, w).ravel()


_TRIANGLE_RULE = _tri7()
_QUAD_RULE = _gauss3x3()
_RULES = {
    "triangle": _TRIANGLE_RULE,
    "triangle6": _TRIANGLE_RULE,
    "quad": _QUAD_RULE,
    "quad8": _QUAD_RULE,
}


def _subgrid_points(ftype: str, subdivisions: int) -> tuple[np.ndarray, float]:
    """Centroids of the fixed parametric sub-grid cells and the (equal) cell area."""
    s = subdivisions
    if ftype.startswith("quad"):
        c = -1.0 + (2.0 * np.arange(s) + 1.0) / s
        xi, eta = np.meshgrid(c, c, indexing="ij")
        return np.stack([xi.ravel(), eta.ravel()], axis=1), 4.0 / s**2
    # s^2 congruent sub-triangles: s(s+1)/2 upward cells (i, j), (i+1, j), (i, j+1) and
    # s(s-1)/2 downward cells (i+1, j), (i+1, j+1), (i, j+1), in units of 1/s
    up = [(i + 1 / 3, j + 1 / 3) for i in range(s) for j in range(s - i)]
    down = [(i + 2 / 3, j + 2 / 3) for i in range(s - 1) for j in range(s - 1 - i)]
    return np.array(up + down) / s, 0.5 / s**2


def _jacobians(x: np.ndarray, dshape: np.ndarray) -> np.ndarray:
    """|dX/du x dX/dv| (M, P) of faces with node coordinates x (M, n, 3) at P points."""
    out = np.empty((x.shape[0], dshape.shape[0]))
    chunk = max(1, 2**18 // dshape.shape[0])
    for lo in range(0, x.shape[0], chunk):
        xs = x[lo : lo + chunk]
        tu = dshape[:, :, 0] @ xs  # (m, P, 3)
        tv = dshape[:, :, 1] @ xs
        out[lo : lo + chunk] = np.linalg.norm(np.cross(tu, tv), axis=-1)
    return out


# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FaceQuadrature:
    """The points of one face type: shape functions there and the weights of each face."""

    connectivity: np.ndarray  # (M, n) node indices
    shape: np.ndarray  # (P, n) shape functions at the points
    weights: np.ndarray  # (M, P) |J| times the reference weight [length^2]


class SurfaceQuadrature:
    """Gauss quadrature of a :class:`Surface`, precomputed once in its reference configuration.

    ``faces[ftype]`` holds the Gauss points of each face type; ``nodal_weights`` (N,) are
    W_i = integral of N_i dA [length^2], so integral of u dA = u @ nodal_weights;
    ``moment_weights`` (N, 3) are integral of N_i x dA [length^3]; ``tributary_weights``
    (N,) the HRZ-lumped nodal areas [length^2] (positive, summing to the area);
    ``faces_per_node`` (N,) how many faces each node belongs to.
    """

    def __init__(self, surface: Surface) -> None:
        self.surface = surface
        n = surface.n_nodes
        self.faces: dict[str, FaceQuadrature] = {}
        self.nodal_weights = np.zeros(n)
        self.tributary_weights = np.zeros(n)
        self.moment_weights = np.zeros((n, 3))
        self.faces_per_node = np.zeros(n)
        for ftype, conn in surface.faces.items():
            points, w = _RULES[ftype]
            shape, dshape = _SHAPES[ftype](points)
            x = surface.coordinates[conn]  # (M, n, 3)
            block = FaceQuadrature(conn, shape, _jacobians(x, dshape) * w)
            self.faces[ftype] = block
            self.nodal_weights += np.bincount(
                conn.ravel(), (block.weights @ shape).ravel(), minlength=n
            )
            # HRZ lumping: the diagonal of the consistent mass matrix, scaled per face to its
            # area (positive for every face type; the equal share on flat affine faces)
            diag = block.weights @ shape**2  # (M, n)
            diag *= (block.weights.sum(axis=1) / diag.sum(axis=1))[:, None]
            self.tributary_weights += np.bincount(conn.ravel(), diag.ravel(), minlength=n)
            self.faces_per_node += np.bincount(conn.ravel(), minlength=n)
            wx = block.weights[:, :, None] * (shape @ x)  # (M, P, 3): |J| w x at the points
            moments = np.einsum("mpi,pa->mai", wx, shape)  # (M, n, 3)
            for i in range(3):
                self.moment_weights[:, i] += np.bincount(
                    conn.ravel(), moments[:, :, i].ravel(), minlength=n
                )
        self._subgrids: dict[int, dict[str, FaceQuadrature]] = {}
        self._pairs: tuple[np.ndarray, ...] | None = None

    @property
    def area(self) -> float:
        """Surface area [length^2]."""
        return float(sum(block.weights.sum() for block in self.faces.values()))

    def subgrid(self, subdivisions: int) -> dict[str, FaceQuadrature]:
        """The fixed contact-area sub-grid of each face type (cached per ``subdivisions``).

        Quads: subdivisions^2 equal cells of the parametric square; triangles:
        subdivisions^2 congruent sub-triangles of the parametric triangle. One sample per
        cell at its centroid, weighted by |J| there times the cell's parametric area, then
        scaled per face so that a face's cell weights sum to its Gauss-rule area (no change
        on flat affine faces and flat quad4; a midpoint-rule correction on curved ones).
        """
        if subdivisions not in self._subgrids:
            grids = {}
            for ftype, block in self.faces.items():
                points, cell = _subgrid_points(ftype, subdivisions)
                shape, dshape = _SHAPES[ftype](points)
                x = self.surface.coordinates[block.connectivity]
                w = _jacobians(x, dshape) * cell
                w *= (block.weights.sum(axis=1) / w.sum(axis=1))[:, None]
                grids[ftype] = FaceQuadrature(block.connectivity, shape, w)
            self._subgrids[subdivisions] = grids
        return self._subgrids[subdivisions]

    def node_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Directed node pairs (i, k) of the surface (cached).

        Returns ``i``, ``k`` (P,) over the pairs of nodes that share a face, ``offset``
        (P, 2) = x_k - x_i in a tangent basis of node i [length], and ``edge`` (P,) True
        where i and k are consecutive on a face's boundary (edge neighbours).
        """
        if self._pairs is None:
            s = self.surface
            n = s.n_nodes
            pairs, edges = [], []
            for ftype, conn in s.faces.items():
                m = conn.shape[1]
                a, b = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
                off = a != b
                pairs.append(conn[:, a[off]].ravel() * n + conn[:, b[off]].ravel())
                cyc = np.array(_BOUNDARY[ftype])
                nxt = np.roll(cyc, -1)
                ring = np.concatenate(
                    [conn[:, cyc] * n + conn[:, nxt], conn[:, nxt] * n + conn[:, cyc]], axis=1
                )
                edges.append(ring.ravel())
            key = np.unique(np.concatenate(pairs))
            i, k = key // n, key % n
            offset = tangent_offsets(s, i, k)
            self._pairs = (i, k, offset, np.isin(key, np.concatenate(edges)))
        return self._pairs


def tangent_offsets(surface: Surface, i: np.ndarray, k: np.ndarray) -> np.ndarray:
    """x_k - x_i (P, 2) [length] in the tangent basis of node i that :meth:`node_pairs` uses:
    t1 = n x e (e the x axis, or the y axis where n is within 26 degrees of x), t2 = n x t1."""
    normal = surface.normals[i]
    helper = np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    t1 = np.cross(normal, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(normal, t1)
    d = surface.coordinates[k] - surface.coordinates[i]
    return np.stack([(d * t1).sum(axis=1), (d * t2).sum(axis=1)], axis=1)


def as_quadrature(surface: Surface | SurfaceQuadrature) -> SurfaceQuadrature:
    """``surface``'s quadrature (a SurfaceQuadrature is kept as it is)."""
    return surface if isinstance(surface, SurfaceQuadrature) else SurfaceQuadrature(surface)


def integrate(surface: Surface | SurfaceQuadrature, values: np.ndarray) -> float | np.ndarray:
    """Integral over S of the interpolated nodal field ``values`` (N,) or (K, N).

    Returns a float, or (K,) for (K, N) values; units [value] * [length]^2. Pass a
    :class:`SurfaceQuadrature` to reuse the precomputed weights.
    """
    quad = as_quadrature(surface)
    u = np.asarray(values, dtype=np.float64)
    n = quad.surface.n_nodes
    if u.ndim not in (1, 2) or u.shape[-1] != n:
        raise WearpostError(f"nodal values have shape {u.shape}, expected ({n},) or (K, {n})")
    out = u @ quad.nodal_weights
    return float(out) if u.ndim == 1 else out
