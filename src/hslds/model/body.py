"""The rigid body (raft plus machinery) of paper Eq. (1)-(2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_real_array, check_positive

__all__ = ["RigidBody", "check_principal_moments"]


def check_principal_moments(J) -> None:
    """Raise ValueError when no body has the principal moments of the (symmetric,
    positive definite) inertia tensor ``J``: each must be at most the sum of the other
    two, since ``I1 + I2 - I3 = 2 int r3^2 dm >= 0`` (a flat plate has equality)."""
    eig = np.linalg.eigvalsh(0.5 * (np.asarray(J, dtype=float) + np.asarray(J, dtype=float).T))
    if eig[0] + eig[1] < eig[2] * (1.0 - 1e-9):
        raise ValueError(
            f"parameter 'inertia' has principal moments {np.array2string(eig, precision=4)}: "
            f"no body has them ({eig[0]:.4g} + {eig[1]:.4g} < {eig[2]:.4g}); each principal "
            "moment must be at most the sum of the other two")


@dataclass(frozen=True, eq=False)
class RigidBody:
    """A rigid body: mass and inertia tensor about its centre of gravity.

    Parameters
    ----------
    mass : float
        Mass ``m`` [kg] (or 1 in the paper's units), > 0.
    inertia : array_like, shape (3, 3)
        Inertia tensor about the centre of gravity [kg m^2]: the lower-right block of
        paper Eq. (2), ``[[Ixx, -Ixy, -Ixz], [-Iyx, Iyy, -Iyz], [-Izx, -Izy, Izz]]``,
        symmetric positive definite, with each principal moment at most the sum of the
        other two (as every mass distribution has). A length-3 vector is read as the
        diagonal.

    Notes
    -----
    Li, Shuai & Ma (2024), Eq. (2). Use :meth:`from_moments` to give the products of
    inertia ``Ixy = ∫ x y dm`` with the sign convention of Eq. (2).
    """

    mass: float
    inertia: np.ndarray

    def __post_init__(self):
        m = check_positive("mass", self.mass)
        J = as_real_array("inertia", self.inertia)
        if J.shape == (3,):
            J = np.diag(J)
        if J.shape != (3, 3):
            raise ValueError(
                f"parameter 'inertia' has shape {J.shape}: must be (3, 3) or the diagonal (3,)"
            )
        scale = max(np.max(np.abs(J)), np.finfo(float).tiny)
        if not np.allclose(J, J.T, rtol=0, atol=1e-12 * scale):
            raise ValueError(
                f"parameter 'inertia' = {np.array2string(J, precision=4)}: must be symmetric"
            )
        J = 0.5 * (J + J.T)
        eig = np.linalg.eigvalsh(J)
        if eig[0] <= 1e-12 * scale:
            raise ValueError(
                f"parameter 'inertia' has eigenvalues {np.array2string(eig, precision=4)}: "
                "must be positive definite (all principal moments > 0)"
            )
        check_principal_moments(J)
        J.setflags(write=False)
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "inertia", J)

    @classmethod
    def from_moments(cls, mass, Ixx, Iyy, Izz, Ixy=0.0, Ixz=0.0, Iyz=0.0):
        """Build from moments and products of inertia (paper Eq. 2 sign convention)."""
        J = np.array([[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]], dtype=float)
        return cls(mass, J)

    @property
    def mass_matrix(self) -> np.ndarray:
        """The 6x6 mass matrix of paper Eq. (2)."""
        M = np.zeros((6, 6))
        M[:3, :3] = self.mass * np.eye(3)
        M[3:, 3:] = self.inertia
        return M
