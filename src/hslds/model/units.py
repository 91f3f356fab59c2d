"""The paper's dimensionless units and their SI equivalents.

Li, Shuai & Ma (2024), text after Eq. (2): ``omega_n = sqrt(N k_z / m)``,
``tau = omega_n t``, ``Omega = omega / omega_n``, lengths by ``l_c``, angles by 1 rad,
forces by ``N k_z l_c``, moments by ``N k_z l_c^2`` (N = 8 in the paper).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import check_positive

__all__ = ["PaperUnits"]


@dataclass(frozen=True)
class PaperUnits:
    """Scales between SI quantities and the paper's dimensionless ones.

    Parameters
    ----------
    mass : float
        Total suspended mass ``m`` [kg].
    k_z : float
        Static (rated-load) vertical stiffness of one isolator [N/m].
    l_c : float
        Length unit: half the raft length [m].
    n_isolators : int
        ``N`` in ``omega_n = sqrt(N k_z / m)`` (8 in the paper).
    """

    mass: float
    k_z: float
    l_c: float
    n_isolators: int = 8

    def __post_init__(self):
        check_positive("mass", self.mass)
        check_positive("k_z", self.k_z)
        check_positive("l_c", self.l_c)
        n = self.n_isolators
        if (isinstance(n, bool) or not isinstance(n, (int, np.integer, float, np.floating))
                or not np.isfinite(n) or int(n) != n or n < 1):
            raise ValueError(
                f"parameter 'n_isolators' = {self.n_isolators!r}: must be a positive integer"
            )

    @property
    def omega_n(self) -> float:
        """Reference angular frequency ``sqrt(N k_z / m)`` [rad/s]."""
        return float(np.sqrt(self.n_isolators * self.k_z / self.mass))

    @property
    def force_scale(self) -> float:
        """``N k_z l_c`` [N]."""
        return self.n_isolators * self.k_z * self.l_c

    @property
    def moment_scale(self) -> float:
        """``N k_z l_c^2`` [N m]."""
        return self.n_isolators * self.k_z * self.l_c**2

    def frequency_hz(self, Omega):
        """Dimensionless ``Omega`` to frequency [Hz]."""
        return np.asarray(Omega) * self.omega_n / (2 * np.pi)

    def Omega_from_hz(self, f_hz):
        """Frequency [Hz] to dimensionless ``Omega``."""
        return 2 * np.pi * np.asarray(f_hz) / self.omega_n

    def time_s(self, tau):
        """Dimensionless time ``tau`` to seconds."""
        return np.asarray(tau) / self.omega_n

    def length_m(self, x_hat):
        """Dimensionless length to metres."""
        return np.asarray(x_hat) * self.l_c

    def length_hat(self, x_m):
        """Metres to dimensionless length."""
        return np.asarray(x_m) / self.l_c

    def force_n(self, f_hat):
        """Dimensionless force to newtons."""
        return np.asarray(f_hat) * self.force_scale

    def force_hat(self, f_n):
        """Newtons to dimensionless force."""
        return np.asarray(f_n) / self.force_scale

    def moment_nm(self, m_hat):
        return np.asarray(m_hat) * self.moment_scale

    def moment_hat(self, m_nm):
        return np.asarray(m_nm) / self.moment_scale

    def generalized_force_hat(self, F_si):
        """SI 6-vector ``(Fx, Fy, Fz, Mx, My, Mz)`` to paper units."""
        F = np.asarray(F_si, dtype=complex if np.iscomplexobj(F_si) else float)
        out = F.copy()
        out[..., :3] = F[..., :3] / self.force_scale
        out[..., 3:] = F[..., 3:] / self.moment_scale
        return out

    def state_si(self, q_hat):
        """Paper-unit state ``q`` (..., 6) to SI (translations [m], angles [rad])."""
        q = np.array(q_hat, dtype=float, copy=True)
        q[..., :3] *= self.l_c
        return q
