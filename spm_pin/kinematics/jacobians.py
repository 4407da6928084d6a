"""Jacobians of the closure (paper Eqs. 6-8) and the dexterity 1/kappa(J).

v, w: (n, 3, 3) [sample, leg, xyz]; A, J: (n, 3, 3); b: (n, 3).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .vec import add, cross, cross3, dot, scale

__all__ = ["jacobians", "kinematic_jacobian", "inverse_condition", "normalized_det_a"]

Array = NDArray[Any]


def jacobians(v: Array, w: Array, u: Array) -> tuple[Array, Array]:
    """A = [v_i x w_i]^T and b_i = (u_i x v_i) . w_i (Eq. 7).

    v, w: (n, 3, 3); u: (3, 3) the design's actuated axes (:func:`spm_pin.kinematics.u_axes`; required: a
    general SPM's u_i are not the coaxial -e_z) -> A (n, 3, 3), b (n, 3).
    """
    a = cross((v[..., 0], v[..., 1], v[..., 2]), (w[..., 0], w[..., 1], w[..., 2]))  # Eq. 7a, (n, 3) each
    lead = v.shape[:-2]
    buf = np.empty((3, v.shape[-2]) + lead)  # (xyz, leg, sample...): samples contiguous
    legs_first = (len(lead),) + tuple(range(len(lead)))
    for k in range(3):
        buf[k] = a[k].transpose(legs_first)
    A = buf.transpose(tuple(range(2, 2 + len(lead))) + (1, 0))
    u = np.asarray(u, dtype=float)
    b = u[..., 0] * a[0] + u[..., 1] * a[1] + u[..., 2] * a[2]  # Eq. 7b: (u_i x v_i) . w_i = u_i . (v_i x w_i)
    return A, b


def kinematic_jacobian(v: Array, w: Array, u: Array) -> Array:
    """J = B^-1 A (Eq. 8), theta_dot = J omega. (n, 3, 3); rows a_i / b_i (inf at a serial singularity)."""
    A, b = jacobians(v, w, u)
    J = np.empty_like(A)  # A's layout: samples contiguous
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.divide(A, b[..., None], out=J)


def inverse_condition(J: Array) -> Array:
    """2-norm inverse condition number 1/kappa(J) = s_min / s_max, in [0, 1]. (n, 3, 3) -> (n,).

    Non-finite Jacobians (a serial singularity, b_i = 0) give 0. In closed form, component by component
    (numpy's batched LAPACK costs about 1 us a matrix), from the eigenvalues l1 >= l2 >= l3 of M = J^T J:
    with B = M - q I, q = tr(M) / 3, p^2 = tr(B^2) / 6 and r = det(B) / (2 p^3), the eigenvalue
    q + 2 p cos(acos(r) / 3) (the largest, r >= 0) or q + 2 p cos(acos(r) / 3 + 2 pi / 3) (the smallest,
    r < 0) lies at least sqrt(3) p from the other two, so it and its eigenvector e (the longest cross
    product of two rows of M - l I) are accurate. The other two are those of M restricted to e's orthogonal
    complement, a 2 x 2 block in closed form: the Gram matrix of J f, J h for an orthonormal basis f, h of
    it. With the largest isolated, s_min = |J f x J h| / s2; with the smallest, s_min = |J e|: both from J
    itself, so a small singular value keeps its digits. The characteristic polynomial alone would lose half
    the digits at a double eigenvalue (every coaxial SPM at tilt 0); this keeps the error near that of an
    SVD (tests/test_kinematics.py checks it against ``numpy.linalg.svd``).
    """
    J = np.asarray(J, dtype=float)
    Jf = J.reshape(-1, 3, 3)
    Jc = Jf.transpose(1, 2, 0)  # [row, column, sample]
    if Jc.strides[2] != Jc.itemsize:  # the samples not contiguous (as they are from kinematic_jacobian): a copy
        Jc = Jc.copy()
    cols = [(Jc[0, k], Jc[1, k], Jc[2, k]) for k in range(3)]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # huge J: LAPACK below
        m00, m11, m22 = dot(cols[0], cols[0]), dot(cols[1], cols[1]), dot(cols[2], cols[2])  # M = J^T J
        m01, m02, m12 = dot(cols[0], cols[1]), dot(cols[0], cols[2]), dot(cols[1], cols[2])
        q = (m00 + m11 + m22) / 3.0
        finite = np.isfinite(q)  # where J is finite unless J^T J overflows
        if not finite.all():
            finite[~finite] = np.all(np.isfinite(Jf[~finite]), axis=(-2, -1))
        b00, b11, b22 = m00 - q, m11 - q, m22 - q  # B = M - q I
        p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (m01 * m01 + m02 * m02 + m12 * m12)) / 6.0)
        det_b = b00 * (b11 * b22 - m12 * m12) - m01 * (m01 * b22 - m12 * m02) + m02 * (m01 * m12 - b11 * m02)
        r = np.clip(np.where(p > 0.0, det_b / (2.0 * p**3), 0.0), -1.0, 1.0)
        top = r >= 0.0  # the largest eigenvalue is the isolated one
        phi = np.arccos(r) / 3.0
        d = 2.0 * p * np.cos(np.where(top, phi, phi + 2.0 * np.pi / 3.0))  # isolated eigenvalue - q
        c0, c1, c2 = (b00 - d, m01, m02), (m01, b11 - d, m12), (m02, m12, b22 - d)  # rows of M - l I
        x01, x02, x12 = cross(c0, c1), cross(c0, c2), cross(c1, c2)  # each along the eigenvector
        n01, n02, n12 = dot(x01, x01), dot(x02, x02), dot(x12, x12)
        use02, use12 = n02 > n01, (n12 > n01) & (n12 > n02)
        e = tuple(np.where(use12, c, np.where(use02, b, a)) for a, b, c in zip(x01, x02, x12, strict=True))
        ne = np.where(use12, n12, np.where(use02, n02, n01))
        f = tuple(np.where(use12, y, x) for x, y in zip(c0, c1, strict=True))  # a row used: orthogonal to e
        e = scale(1.0 / np.sqrt(ne), e)  # type: ignore[arg-type]
        f = scale(1.0 / np.sqrt(dot(f, f)), f)  # type: ignore[arg-type]
        h = cross(e, f)  # (f, h): an orthonormal basis of e's complement
        jf = scale(f[0], cols[0])  # J f and J h: the 2 x 2 block is their Gram matrix
        jf = add(add(jf, scale(f[1], cols[1])), scale(f[2], cols[2]))
        jh = add(add(scale(h[0], cols[0]), scale(h[1], cols[1])), scale(h[2], cols[2]))
        n_ff, n_fh, n_hh = dot(jf, jf), dot(jf, jh), dot(jh, jh)
        mean, hyp = 0.5 * (n_ff + n_hh), np.hypot(0.5 * (n_ff - n_hh), n_fh)
        # largest isolated: s1^2 = q + d, s2^2 = mean + hyp, s2 s3 = |J f x J h| (the block's determinant);
        # smallest isolated: s1^2 = mean + hyp, s3 = |J e|
        jxj = cross(jf, jh)
        je = add(add(scale(e[0], cols[0]), scale(e[1], cols[1])), scale(e[2], cols[2]))
        ic = np.where(top, np.sqrt(dot(jxj, jxj) / ((q + d) * (mean + hyp))), np.sqrt(dot(je, je) / (mean + hyp)))
        ic = np.minimum(ic, 1.0)
        ic = np.where(p > 0.0, ic, 1.0)  # M = q I
        good = finite & (q > 0.0) & np.isfinite(ic) & ((ne > 0.0) | (p == 0.0))
    ic = np.where(good, ic, 0.0)
    rest = finite & ~good & (q > 0.0)
    if rest.any():  # no eigenvector came out (a degenerate J): LAPACK for those
        ic[rest] = _inverse_condition_lapack(Jf[rest])
    # entries so small or large that J^T J underflows or overflows: again, J scaled by a power of 2 (exact;
    # 1/kappa does not depend on the scale)
    odd = finite & ~((q > 1e-100) & (q < 1e100))
    if odd.any():
        k = np.flatnonzero(odd)
        big = np.abs(Jf[k]).max(axis=(1, 2))
        k, big = k[big > 0.0], big[big > 0.0]  # J = 0 keeps 1/kappa = 0
        if k.size:
            ic[k] = inverse_condition(np.ldexp(Jf[k], -np.frexp(big)[1][:, None, None]))
    return ic.reshape(J.shape[:-2])


def _inverse_condition_lapack(J: Array) -> Array:
    """1/kappa of finite J (n, 3, 3) by ``numpy.linalg.eigvalsh`` of J^T J."""
    lam = np.linalg.eigvalsh(np.einsum("...ji,...jk->...ik", J, J))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.sqrt(np.clip(lam[..., 0], 0.0, None) / lam[..., 2])
    return np.where(lam[..., 2] > 0, ratio, 0.0)


def normalized_det_a(v: Array, w: Array) -> Array:
    """det A with the rows a_i = v_i x w_i normalized: in [-1, 1], 0 at a parallel singularity. (n,)."""
    A = cross3(v, w)
    A = A / np.linalg.norm(A, axis=-1, keepdims=True)
    return np.linalg.det(A)
