"""A plain-numpy reference of docs/method.md sections 2-3, written from the text, loop-free over
increments and independent of the numba kernel (eigen-decomposition for the cross-shear,
explicit wrapping), so the property tests can hold the kernel to it."""

from __future__ import annotations

import numpy as np


def reference_fields(p, s, normals, ml_axis=(1.0, 0.0, 0.0), end_rule=False, paper=False,
                     slip_tol=0.0, p_min=0.0, tau=None, measure="count", time=None):  # fmt: skip
    """measure: how eq. 5 sizes an increment (docs/method.md section 3.3): "count" (each is 1,
    the paper's literal n_i), "time" (its duration, from ``time`` (K,)), "sliding" (d)."""
    p = np.clip(np.asarray(p, float), 0, None)
    s = np.asarray(s, float)
    n_nodes = p.shape[1]
    out = {k: np.zeros(n_nodes) for k in ("lam", "n", "thetabar", "sigma_star", "cs", "dist")}
    a = np.asarray(ml_axis, float) / np.linalg.norm(ml_axis)
    for i in range(n_nodes):
        n = normals[i] / np.linalg.norm(normals[i])
        e1 = a - a.dot(n) * n
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        ds = np.diff(s[:, i, :], axis=0)
        ds = ds - np.outer(ds @ n, n)
        d = np.linalg.norm(ds, axis=1)
        both = (p[:-1, i] > 0) & (p[1:, i] > 0)
        phat = p[1:, i] if end_rule else 0.5 * (p[:-1, i] + p[1:, i])
        ok = both & (d > slip_tol)
        w = np.where(ok, phat * d, 0.0)[ok]
        theta = np.mod(np.arctan2(ds[ok] @ e2, ds[ok] @ e1), np.pi)
        theta[theta >= np.pi] = 0.0
        cnt = len(w)
        lam = w.sum()
        out["lam"][i] = lam
        out["n"][i] = cnt
        out["dist"][i] = d[ok][phat[ok] > p_min].sum()
        if tau is not None:
            t = np.abs(np.asarray(tau, float)[:, i])
            that = t[1:] if end_rule else 0.5 * (t[:-1] + t[1:])
            out.setdefault("work", np.zeros(n_nodes))[i] = (that * d)[ok].sum()
        if cnt == 0:
            continue
        if paper:
            tb = (w * theta).sum() / lam
            dth = theta - tb
        else:
            tb = np.mod(0.5 * np.arctan2((w * np.sin(2 * theta)).sum(),
                                         (w * np.cos(2 * theta)).sum()), np.pi)  # fmt: skip
            dth = theta - tb
            dth = np.where(dth >= np.pi / 2, dth - np.pi, dth)
            dth = np.where(dth < -np.pi / 2, dth + np.pi, dth)
        out["thetabar"][i] = tb
        size = {"count": np.ones(cnt), "sliding": d[ok]}.get(measure)
        if size is None:
            size = np.diff(np.asarray(time, float))[ok]
        sigma = np.sqrt(((w * dth) ** 2 / size).sum() * size.mean()) / cnt
        sigma0 = (lam / cnt) * np.sqrt(cnt * np.pi**2 / 12) / cnt
        out["sigma_star"][i] = sigma / sigma0
        u = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        m = (w[:, None, None] * u[:, :, None] * u[:, None, :]).sum(axis=0)
        lmin, lmax = np.linalg.eigvalsh(m)
        out["cs"][i] = lmin / (lmin + lmax)
    return out
