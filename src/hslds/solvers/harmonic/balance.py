"""The harmonic-balance equations of ``M q'' + R(q, q') = F(t)`` (paper Eq. 1) by AFT.

The periodic orbit is ``q(t) = a_0 + sum_{k=1..H} (a_k cos k Omega t + b_k sin k Omega t)``
(the constant term ``a_0`` always included: asymmetric laws and static loads shift the
mean). Its coefficients are a ``(2H+1, 6)`` array ``Z`` (row 0 the mean, row ``2k-1`` the
cosine and row ``2k`` the sine coefficients of harmonic k), flattened harmonic-major for
the linear algebra. The balance

    R_hb(Z, Omega) = -Omega^2 k^2 M Z_k + P R(E Z, Omega E D Z) - F_ext = 0

evaluates the restoring force (isolator laws and damping) at ``N_t`` time samples with the
model's compiled kernels and projects it back onto the harmonics (alternating
frequency-time, AFT). The Jacobian is exact: the tangent stiffness ``dR/dq`` of the same
kernels at every sample, Fourier-transformed and assembled as a Galerkin matrix, plus the
damping matrix (the laws' damping is linear viscous).
"""

from __future__ import annotations

import math

import numpy as np

from ...model import Excitation, System
from . import _aft, floquet

__all__ = ["HarmonicBasis", "HarmonicProblem", "n_samples_for"]


def n_samples_for(H: int, factor: int = 4) -> int:
    """Time samples per period for H harmonics: the power of two above ``factor*H + 1``.

    ``factor = 4`` makes the balance of a cubic law exact (its force has harmonics up to
    3H, which alias onto harmonic ``N_t - 3H > H``); ``6`` makes the RMS of a cubic
    force exact (its square has harmonics up to 6H).
    """
    return max(16, 1 << math.ceil(math.log2(factor * H + 2)))


class HarmonicBasis:
    """Real Fourier basis of H harmonics sampled at ``n_t`` equally spaced phases.

    Attributes
    ----------
    H, n_t : int
    E : ndarray (n_t, 2H+1)
        Synthesis: ``q(theta_n) = E @ Z``.
    P : ndarray (2H+1, n_t)
        Projection (discrete Fourier coefficients): ``P @ E = I`` for ``n_t > 2H``.
    order : ndarray (2H+1,)
        Harmonic order k of each row (0, 1, 1, 2, 2, ...).
    """

    def __init__(self, H: int, n_t: int | None = None):
        if H < 0:
            raise ValueError(f"parameter 'harmonics' = {H}: must be >= 0")
        self.H = int(H)
        self.n_t = int(n_samples_for(H) if n_t is None else n_t)
        if self.n_t <= 2 * self.H:
            raise ValueError(f"n_t = {self.n_t} samples cannot resolve {H} harmonics")
        theta = 2 * np.pi * np.arange(self.n_t) / self.n_t
        k = np.arange(1, self.H + 1)
        E = np.empty((self.n_t, 2 * self.H + 1))
        E[:, 0] = 1.0
        E[:, 1::2] = np.cos(np.outer(theta, k))
        E[:, 2::2] = np.sin(np.outer(theta, k))
        self.E = E
        P = E.T * (2.0 / self.n_t)
        P[0] = 1.0 / self.n_t
        self.P = np.ascontiguousarray(P)
        self.order = np.concatenate([[0], np.repeat(k, 2)])
        # d/dtheta: a_k cos -> -k a_k sin, b_k sin -> k b_k cos
        D = np.zeros((2 * self.H + 1, 2 * self.H + 1))
        for kk in k:
            D[2 * kk - 1, 2 * kk] = kk
            D[2 * kk, 2 * kk - 1] = -kk
        self.D = D
        # cos, sin of m theta_n for m = 0..2H: the DFT of the tangent stiffness samples
        m = np.arange(2 * self.H + 1)
        self.CT = np.ascontiguousarray(np.cos(np.outer(m, theta)))
        self.ST = np.ascontiguousarray(np.sin(np.outer(m, theta)))

    @property
    def size(self) -> int:
        """Number of real coefficients per DOF, ``2H + 1``."""
        return 2 * self.H + 1

    def derivative(self, Z):
        """Coefficients of ``dq/dtheta`` (multiply by Omega for ``dq/dt``)."""
        out = np.zeros_like(Z)
        k = self.order[1::2][:, None]
        out[1::2] = k * Z[2::2]
        out[2::2] = -k * Z[1::2]
        return out


def resize(Z, H: int):
    """Coefficients ``Z`` (2H'+1, ...) truncated or zero-padded to H harmonics."""
    n = 2 * H + 1
    if Z.shape[0] >= n:
        return Z[:n].copy()
    out = np.zeros((n,) + Z.shape[1:])
    out[: Z.shape[0]] = Z
    return out


class HarmonicProblem:
    """The balance equations of one system under one excitation (any layout and laws).

    Parameters
    ----------
    system : System
    excitation : Excitation
    scale : float
        Factor on the excitation amplitude (the forcing-amplitude parameter).
    static_force : array_like (6,), optional
        Constant generalized force (a static load or preload) [N, N m]; its response
        is the mean ``a_0`` of the orbit.
    """

    def __init__(self, system: System, excitation: Excitation, scale: float = 1.0,
                 static_force=None):
        self.system = system
        self.excitation = excitation
        self.scale = float(scale)
        B, _, kind, params, damp = system.arrays
        self._arrays = (np.ascontiguousarray(B), np.ascontiguousarray(kind),
                        np.ascontiguousarray(params), np.ascontiguousarray(damp))
        self.M = np.ascontiguousarray(system.mass_matrix, dtype=float)
        self.C = np.ascontiguousarray(system.damping_matrix, dtype=float)
        self._blocks = {}
        self._floquet_arrays = None
        self.static_force = (np.zeros(6) if static_force is None
                             else np.asarray(static_force, dtype=float).reshape(6))

    # ---------------------------------------------------------------- forcing
    def forcing(self, omega: float, H: int):
        """Harmonic coefficients of the excitation, (2H+1, 6)."""
        F = np.zeros((2 * H + 1, 6))
        F[0] = self.static_force
        if H >= 1:
            A = self.scale * self.excitation.amplitude_at(omega)
            F[1] = A.real  # Re(A e^{i w t}) = Re A cos - Im A sin
            F[2] = -A.imag
        return F

    def forcing_derivative(self, omega: float, H: int):
        """d(forcing)/dOmega, (2H+1, 6) (non-zero for Omega-dependent excitations)."""
        F = np.zeros((2 * H + 1, 6))
        p = self.excitation.frequency_power
        if H >= 1 and p != 0.0:
            A = self.scale * self.excitation.amplitude * p * omega ** (p - 1.0)
            F[1] = A.real
            F[2] = -A.imag
        return F

    # ---------------------------------------------------------------- samples
    def samples(self, Z, omega: float, basis: HarmonicBasis):
        """State ``q``, ``q'`` at the basis's samples, each (n_t, 6)."""
        q = basis.E @ Z
        qd = omega * (basis.E @ basis.derivative(Z))
        return np.ascontiguousarray(q), np.ascontiguousarray(qd)

    def restoring_samples(self, Z, omega: float, basis: HarmonicBasis):
        """Restoring force ``R(q, q')`` (n_t, 6) at the samples (model kernels)."""
        out = np.empty((basis.n_t, 6))
        _aft.restoring_at_samples(np.ascontiguousarray(Z, dtype=float), float(omega),
                                  basis.E, *self._arrays, out)
        return out

    def _linear_part(self, Z, omega, basis):
        k2 = (basis.order.astype(float) ** 2)[:, None]
        return -(omega**2) * k2 * (Z @ self.M.T)

    def _balance(self, Z, omega, basis, A):
        """The compiled residual (and Jacobian into ``A`` unless it is None)."""
        H = basis.H
        R = np.empty((2 * H + 1, 6))
        jac = A is not None
        dF = self.forcing_derivative(omega, H) if jac else _NO_DF
        ok = _aft.balance(np.ascontiguousarray(Z, dtype=float), float(omega), basis.E,
                          basis.P, basis.CT, basis.ST, *self._arrays, self.M, self.C,
                          self.forcing(omega, H), dF, R, _NO_A if A is None else A, jac)
        return R, bool(ok)

    def residual(self, Z, omega: float, basis: HarmonicBasis):
        """Balance residual (2H+1, 6)."""
        return self._balance(Z, omega, basis, None)[0]

    def bordered_into(self, Z, omega: float, basis: HarmonicBasis, A):
        """Residual (2H+1, 6); ``A[:n, :n] = dR/dZ`` and ``A[:n, n] = dR/dOmega`` written
        into A ((n+1, n+1) or larger, any memory order). Returns (R, all finite)."""
        return self._balance(Z, omega, basis, A)

    def residual_jacobian(self, Z, omega: float, basis: HarmonicBasis):
        """Residual (2H+1, 6), Jacobian dR/dZ (n, n) and dR/dOmega (n,), n = 6(2H+1)."""
        n = 6 * basis.size
        A = np.empty((n + 1, n + 1), order="F")
        R, _ = self._balance(Z, omega, basis, A)
        return R, A[:n, :n], A[:n, n].copy()

    def linear_jacobian(self, omega: float, basis: HarmonicBasis):
        """The Z-independent part of the Jacobian: ``-Omega^2 k^2 M + Omega D (x) C``."""
        mass, damp = self._linear_blocks(basis)
        return -(omega**2) * mass + omega * damp

    def _linear_blocks(self, basis):
        key = (basis.H, basis.n_t)
        blocks = self._blocks.get(key)
        if blocks is None:
            k2 = basis.order.astype(float) ** 2
            blocks = self._blocks[key] = (np.kron(np.diag(k2), self.M),
                                          np.kron(basis.D, self.C))
        return blocks

    # ---------------------------------------------------------------- stability
    def floquet(self, Z, omega: float):
        """Floquet multipliers (12,) and exponents of the orbit Z (monodromy, :mod:`.floquet`)."""
        if self._floquet_arrays is None:
            # the kernel on the nonlinear axes only, the linear axes' constant stiffness
            # added (the time integrator's lowering: same kernel, exact split)
            from ..timeint.lowering import lower_rhs

            lo = lower_rhs(self.system)
            Minv = np.linalg.inv(self.M)
            self._floquet_arrays = ((lo.B, lo.kind, lo.params,
                                     np.ascontiguousarray(lo.L[:, :6])), Minv, Minv @ self.C)
        arrays, Minv, MinvC = self._floquet_arrays
        return floquet.floquet_multipliers(Z, omega, arrays, Minv, MinvC)

    # ---------------------------------------------------------------- outputs
    def transmitted_rms(self, Z, omega: float, H: int):
        """RMS over the orbit of the transmitted force (3,) (paper Eq. 13), all harmonics.

        Sampled finely enough that the mean square of a cubic law's force is exact.
        """
        basis = fine_basis(H)
        f = self.restoring_samples(resize(Z, H), omega, basis)
        return np.sqrt(np.mean(f[:, :3] ** 2, axis=0))

    def reference_rms(self, omega: float):
        """RMS of the excitation force per direction ``|F_v| / sqrt(2)`` (3,)."""
        A = self.scale * self.excitation.amplitude_at(omega)
        return np.abs(A[:3]) / math.sqrt(2.0)

    def transmissibility_db(self, Z, omega: float, H: int):
        """``T_v = 20 log10(RMS(F_tv)/RMS(F_v))`` (3,) [dB]; NaN where F_v = 0 (Eq. 12)."""
        rms = self.transmitted_rms(Z, omega, H)
        ref = self.reference_rms(omega)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(ref > 0, 20.0 * np.log10(rms / np.where(ref > 0, ref, 1.0)),
                            np.nan)

    def linear_guess(self, omega: float, H: int):
        """Coefficients of the linearised steady state at Omega (start of Newton)."""
        lin = self.system.linearised()
        Z = np.zeros((2 * H + 1, 6))
        if H >= 1:
            A = self.scale * self.excitation.amplitude_at(omega)
            try:
                Q = lin.frequency_response(A, omega)[0]
            except ValueError:
                Q = np.zeros(6, dtype=complex)
            Z[1] = Q.real
            Z[2] = -Q.imag
        if np.any(self.static_force):
            try:
                Z[0] = np.linalg.solve(lin.K, self.static_force)
            except np.linalg.LinAlgError:
                pass
        return Z


_FINE = {}
_NO_A = np.empty((0, 0), order="F")
_NO_DF = np.empty((0, 6))


def fine_basis(H: int) -> HarmonicBasis:
    """Basis for the RMS of the transmitted force: n_t above 6H (cached per H)."""
    b = _FINE.get(H)
    if b is None:
        b = _FINE[H] = HarmonicBasis(H, max(64, n_samples_for(H, 6)))
    return b
