"""Linear analysis about an operating point: modes and exact linear transmissibility."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from .._validation import as_real_array
from ..model import DOF_NAMES, Excitation, System

__all__ = ["Modes", "modes", "LinearTransmissibility", "linear_transmissibility",
           "check_frequencies"]


def check_frequencies(omega, name="omega"):
    """Validate a frequency grid: 1-D, non-empty, finite, > 0."""
    w = as_real_array(name, omega)
    w = np.atleast_1d(w)
    if w.ndim != 1:
        raise ValueError(f"parameter '{name}' has shape {w.shape}: must be a 1-D grid")
    if w.size == 0:
        raise ValueError(f"parameter '{name}' is empty: must hold at least one frequency")
    if np.any(w <= 0):
        bad = float(w[w <= 0][0])
        raise ValueError(f"parameter '{name}' contains {bad!r}: every frequency must be > 0")
    return w


@dataclass(frozen=True, eq=False)
class Modes:
    """Undamped modes of a system linearised at ``q0``.

    Attributes
    ----------
    eigenvalues : ndarray (6,)
        ``omega^2`` of ``K phi = omega^2 M phi``, ascending [rad^2/s^2]. A negative value
        is a statically unstable direction.
    frequencies : ndarray (6,)
        Undamped natural angular frequencies ``sqrt(eigenvalue)`` [rad/s, or paper
        units]; for an unstable direction the value is ``-sqrt(-eigenvalue)`` (its
        divergence rate, shown negative) and :attr:`unstable` marks it.
    shapes : ndarray (6, 6)
        Mass-normalised mode shapes, column j for mode j.
    energy : ndarray (6, 6)
        Modal kinetic-energy distribution: ``energy[d, j]`` is the fraction of mode j's
        kinetic energy in coordinate d; each column sums to 1.
    q0 : ndarray (6,)
        The state the system was linearised at.
    """

    eigenvalues: np.ndarray
    frequencies: np.ndarray
    shapes: np.ndarray
    energy: np.ndarray
    q0: np.ndarray = field(default_factory=lambda: np.zeros(6))

    @property
    def unstable(self) -> np.ndarray:
        return self.eigenvalues < 0

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.frequencies / (2 * np.pi)

    @property
    def dominant(self) -> list[str]:
        """Name of the coordinate holding most kinetic energy, per mode."""
        return [DOF_NAMES[int(np.argmax(self.energy[:, j]))] for j in range(6)]

    def table(self, frequency_scale: float = 1.0, unit: str = "") -> str:
        """Plain-text mode table: frequency, dominant DOF, energy percentages."""
        head = f"{'mode':>4} {'freq' + (' [' + unit + ']' if unit else ''):>14} {'dominant':>8} " + " ".join(
            f"{d:>6}" for d in DOF_NAMES)
        lines = [head]
        for j in range(6):
            f = self.frequencies[j] * frequency_scale
            lines.append(
                f"{j + 1:>4} {f:>14.5g} {self.dominant[j]:>8} "
                + " ".join(f"{100 * self.energy[d, j]:>5.1f}%" for d in range(6))
            )
        return "\n".join(lines)

    def to_xarray(self):
        import xarray as xr

        return xr.Dataset(
            {
                "frequency": ("mode", self.frequencies),
                "eigenvalue": ("mode", self.eigenvalues),
                "shape": (("dof", "mode"), self.shapes),
                "energy_fraction": (("dof", "mode"), self.energy),
            },
            coords={"mode": np.arange(1, 7), "dof": list(DOF_NAMES)},
            attrs={"q0": self.q0.tolist()},
        )


def modes(system: System, q0=None) -> Modes:
    """Undamped natural frequencies, mode shapes and modal energy distribution.

    Parameters
    ----------
    system : System
    q0 : array_like (6,), optional
        Operating point to linearise at (default: the rest state). The tangent stiffness
        is the analytic ``dR/dq`` there, so a QZS isolator shows the stiffness of where
        it sits.

    Notes
    -----
    Generalized eigenproblem ``K phi = omega^2 M phi`` with ``M`` from paper Eq. (2) and
    ``K`` the tangent of Eq. (1). Kinetic-energy fractions
    ``e_dj = phi_dj (M phi_j)_d / (phi_j^T M phi_j)`` (the table mount designers use to
    judge decoupling); they may be slightly negative with products of inertia.
    """
    q0 = np.zeros(6) if q0 is None else as_real_array("q0", q0, (6,))
    K = system.tangent_stiffness(q0)
    K = 0.5 * (K + K.T)
    M = system.mass_matrix
    lam, phi = scipy.linalg.eigh(K, M)
    freq = np.sign(lam) * np.sqrt(np.abs(lam))
    Mphi = M @ phi
    energy = phi * Mphi / np.sum(phi * Mphi, axis=0, keepdims=True)
    return Modes(lam, freq, phi, energy, q0)


@dataclass(frozen=True, eq=False)
class LinearTransmissibility:
    """Exact frequency-response force transmissibility of the linearised system.

    Attributes
    ----------
    omega : ndarray (F,)
    db : ndarray (F, 3)
        ``T_v = 20 log10(|F_t,v| / |F_v|)`` for v = x, y, z [dB] (paper Eq. 12 for the
        linear system, where RMS ratios equal amplitude ratios). NaN where the
        excitation has no force component in that direction (no reference).
    response : ndarray (F, 6) complex
        Complex amplitudes of ``q``.
    transmitted : ndarray (F, 3) complex
        Complex amplitudes of the force on the foundation.
    """

    omega: np.ndarray
    db: np.ndarray
    response: np.ndarray
    transmitted: np.ndarray
    q0: np.ndarray

    def to_xarray(self):
        import xarray as xr

        return xr.Dataset(
            {"T": (("omega", "direction"), self.db, {"units": "dB"})},
            coords={"omega": self.omega, "direction": ["x", "y", "z"]},
            attrs={"method": "linear frequency response", "q0": self.q0.tolist()},
        )


def linear_transmissibility(system: System, excitation: Excitation, omega, q0=None
                            ) -> LinearTransmissibility:
    """Force transmissibility of the system linearised at ``q0`` (default: rest).

    Solves ``(-Omega^2 M + i Omega C + K) Q = A(Omega)`` and forms the transmitted force
    ``F_t = sum_i T_i^T (K_i + i Omega C_i) T_i G_i Q``. For a linear system this is the
    exact steady state every nonlinear solver must reproduce at small amplitude.
    """
    if not isinstance(excitation, Excitation):
        raise ValueError(f"parameter 'excitation' = {excitation!r}: must be a hslds.Excitation")
    w = check_frequencies(omega)
    q0 = np.zeros(6) if q0 is None else as_real_array("q0", q0, (6,))
    B, T, _, _, damp = system.arrays
    # local tangent stiffness per isolator axis at q0
    _, _, k_loc = _local_tangents(system, q0)
    Kt = np.einsum("naj,na,nal->jl", B, k_loc, B)
    C = system.damping_matrix
    M = system.mass_matrix
    # transmitted force operator pieces: sum_i T_i^T diag(.) B_i  (3, 6)
    Ak = np.einsum("nab,na,naj->bj", T, k_loc, B)
    Ac = np.einsum("nab,na,naj->bj", T, damp, B)
    A = excitation.amplitude_at(w)
    Q = np.empty((w.size, 6), dtype=complex)
    Ft = np.empty((w.size, 3), dtype=complex)
    for n, W in enumerate(w):
        D = -W * W * M + 1j * W * C + Kt
        Q[n] = np.linalg.solve(D, A[n])
        Ft[n] = (Ak + 1j * W * Ac) @ Q[n]
    ref = np.abs(A[:, :3])
    with np.errstate(divide="ignore", invalid="ignore"):
        db = np.where(ref > 0, 20 * np.log10(np.abs(Ft) / np.where(ref > 0, ref, 1.0)), np.nan)
    return LinearTransmissibility(w, db, Q, Ft, q0)


def _local_tangents(system: System, q0):
    from ..model import kernels

    B, T, kind, params, damp = system.arrays
    n = system.n_isolators
    u = np.empty((n, 3))
    f = np.empty((n, 3))
    k = np.empty((n, 3))
    kernels.local_isolator_forces(q0, np.zeros(6), B, kind, params, damp, u, f, k)
    return u, f, k
