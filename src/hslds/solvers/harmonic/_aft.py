"""Compiled alternating-frequency-time (AFT) evaluation of the model's forces.

Every time sample is evaluated by the model's own kernels
(:func:`hslds.model.kernels.generalized_force` for the restoring force, damping included,
and :func:`hslds.model.kernels.tangent_stiffness` for its exact derivative ``dR/dq``):
one implementation of the physics (paper Eq. 1), called here once per sample of the
orbit. Nothing in this module knows a force law.
"""

from __future__ import annotations

import numba
import numpy as np

from ...model import kernels

__all__ = ["balance", "restoring_at_samples", "add_linear_blocks"]


@numba.njit(cache=True, error_model="numpy")
def add_linear_blocks(J, M, C, omega, H):
    """``J += -Omega^2 k^2 M`` on every harmonic's cos and sin block, and the damping
    ``Omega k C`` (cos row, sin column) and ``-Omega k C`` (sin row, cos column).

    The Z-independent part of the balance Jacobian (``q' = Omega dq/dtheta``), added
    block by block instead of as two dense Kronecker products.
    """
    w2 = omega * omega
    for k in range(1, H + 1):
        rc = (2 * k - 1) * 6
        rs = 2 * k * 6
        m = -w2 * k * k
        d = omega * k
        for r in range(6):
            for c in range(6):
                J[rc + r, rc + c] += m * M[r, c]
                J[rs + r, rs + c] += m * M[r, c]
                J[rc + r, rs + c] += d * C[r, c]
                J[rs + r, rc + c] -= d * C[r, c]


@numba.njit(cache=True, error_model="numpy")
def _synthesis(Z, omega, E, q, qd):
    """``q = E Z`` and ``q' = Omega E (d/dtheta Z)`` at the samples, (n_t, 6) each."""
    nt, nb = E.shape
    H = (nb - 1) // 2
    for n in range(nt):
        for r in range(6):
            q[n, r] = E[n, 0] * Z[0, r]
            qd[n, r] = 0.0
        for k in range(1, H + 1):
            ec = E[n, 2 * k - 1]
            es = E[n, 2 * k]
            for r in range(6):
                a = Z[2 * k - 1, r]
                b = Z[2 * k, r]
                q[n, r] += ec * a + es * b
                # d/dtheta (a cos + b sin) = k (b cos - a sin)
                qd[n, r] += omega * k * (ec * b - es * a)


@numba.njit(cache=True, error_model="numpy")
def restoring_at_samples(Z, omega, E, B, kind, params, damp, f):
    """Restoring force ``R(q, q')`` (n_t, 6) along the orbit Z at the samples of E."""
    nt = E.shape[0]
    q = np.empty((nt, 6))
    qd = np.empty((nt, 6))
    _synthesis(Z, omega, E, q, qd)
    for n in range(nt):
        kernels.generalized_force(q[n], qd[n], B, kind, params, damp, f[n])


@numba.njit(cache=True, error_model="numpy")
def balance(Z, omega, E, P, CT, ST, B, kind, params, damp, M, C, F, dF, R, A, jacobian):
    """Balance residual R (2H+1, 6) and, with ``jacobian``, its exact Jacobian, fused.

    ``A[:n, :n] = dR/dZ`` (harmonic-major, n = 6(2H+1)) and ``A[:n, n] = dR/dOmega``
    are written into ``A`` (the bordered matrix of the continuation; its last row is
    the caller's). ``CT, ST`` (2H+1, n_t): ``cos, sin`` of ``m theta_n``, m = 0..2H, the
    direct DFT of the tangent stiffness samples (exact for |m| <= 2H, as an FFT
    would be). ``F, dF``: the forcing coefficients and their
    Omega-derivative. Returns False when a sample force or stiffness is not finite.
    """
    nt, nb = E.shape
    H = (nb - 1) // 2
    q = np.empty((nt, 6))
    qd = np.empty((nt, 6))
    f = np.empty((nt, 6))
    _synthesis(Z, omega, E, q, qd)
    ok = True
    for n in range(nt):
        kernels.generalized_force(q[n], qd[n], B, kind, params, damp, f[n])
        for r in range(6):
            if not np.isfinite(f[n, r]):
                ok = False
    w2 = omega * omega
    Pf = np.dot(P, f)
    for j in range(nb):
        k = (j + 1) // 2
        for r in range(6):
            zm = 0.0
            for c in range(6):
                zm += M[r, c] * Z[j, c]
            R[j, r] = Pf[j, r] - w2 * k * k * zm - F[j, r]
    if not jacobian:
        return ok
    nn = 6 * nb
    K = np.empty((nt, 36))
    Kn = np.empty((6, 6))
    for n in range(nt):
        kernels.tangent_stiffness(q[n], B, kind, params, Kn)
        for r in range(6):
            for c in range(6):
                K[n, 6 * r + c] = Kn[r, c]
    # Fourier coefficients C_m = Cr[m] + i Ci[m] of K(theta), m = 0..2H (a product
    # with the cos / sin tables: one BLAS call each)
    inv = 1.0 / nt
    Cr = (np.dot(CT, K) * inv).reshape((2 * H + 1, 6, 6))
    Ci = (np.dot(ST, K) * -inv).reshape((2 * H + 1, 6, 6))
    for k in range(H + 1):
        for l in range(H + 1):
            d = k - l
            sg = 1.0
            if d < 0:
                d = -d
                sg = -1.0  # C_{-m} = conj(C_m)
            s = k + l
            for c in range(6):
                for r in range(6):
                    amr = Cr[d, r, c]
                    ami = sg * Ci[d, r, c]
                    apr = Cr[s, r, c]
                    api = Ci[s, r, c]
                    if k == 0:
                        if l == 0:
                            A[r, c] = amr
                        else:
                            A[r, (2 * l - 1) * 6 + c] = apr
                            A[r, 2 * l * 6 + c] = -api
                    elif l == 0:
                        A[(2 * k - 1) * 6 + r, c] = 2.0 * amr
                        A[2 * k * 6 + r, c] = -2.0 * ami
                    else:
                        rc = (2 * k - 1) * 6 + r
                        rs = 2 * k * 6 + r
                        cc = (2 * l - 1) * 6 + c
                        cs = 2 * l * 6 + c
                        A[rc, cc] = amr + apr
                        A[rc, cs] = ami - api
                        A[rs, cc] = -(ami + api)
                        A[rs, cs] = amr - apr
    # mass and damping blocks (q' = Omega dq/dtheta)
    add_linear_blocks(A, M, C, omega, H)
    # dR/dOmega: -2 Omega k^2 M Z + C (d/dtheta Z) - dF
    for j in range(nb):
        k = (j + 1) // 2
        for r in range(6):
            zm = 0.0
            dz = 0.0
            for c in range(6):
                zm += M[r, c] * Z[j, c]
                if j > 0:
                    # d/dtheta: row 2k-1 <- k Z_{2k}, row 2k <- -k Z_{2k-1}
                    if j % 2 == 1:
                        dz += C[r, c] * k * Z[j + 1, c]
                    else:
                        dz -= C[r, c] * k * Z[j - 1, c]
            A[j * 6 + r, nn] = -2.0 * omega * k * k * zm + dz - dF[j, r]
    for c in range(nn + 1):
        for r in range(nn):
            if not np.isfinite(A[r, c]):
                return False
    return ok
