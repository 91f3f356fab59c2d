"""One isolator of paper Eq. (1): position, orientation, force laws and damping."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validation import as_real_array
from .laws import ForceLaw, PolynomialLaw

__all__ = ["Isolator", "orientation_from_euler"]

AXES = ("x", "y", "z")


def _check_rotation(R) -> np.ndarray:
    R = as_real_array("orientation", R, (3, 3))
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-10) or np.linalg.det(R) < 0:
        raise ValueError(
            f"parameter 'orientation' = {np.array2string(R, precision=4)}: must be a proper "
            "rotation matrix (orthonormal, determinant +1)"
        )
    return R


def orientation_from_euler(angles_deg, sequence: str = "xyz") -> np.ndarray:
    """Orientation ``T_i`` (global-to-isolator rotation) from Euler angles in degrees.

    Parameters
    ----------
    angles_deg : array_like, shape (3,)
        Rotation angles [deg] about the axes named in ``sequence``, applied in order.
    sequence : str
        Three axis letters: lower case ``"xyz"`` for rotations about the fixed global
        axes (extrinsic), upper case ``"XYZ"`` for rotations about the moving axes
        (intrinsic), as in :meth:`scipy.spatial.transform.Rotation.from_euler`.

    Returns
    -------
    ndarray, shape (3, 3)
        ``T = R^T`` where ``R`` rotates the global axes onto the isolator's axes: row k
        of ``T`` is the isolator's k-th axis in global coordinates, and a global vector
        ``v`` has local components ``T v``. Example: ``(0, 30, 0)`` tilts the
        isolator's z axis by 30 degrees towards +x.

    Notes
    -----
    ``T_i`` of paper Eq. (1) (``C_i = T_i^T diag(c) T_i``, likewise ``K_il``, ``K_in``).
    """
    from scipy.spatial.transform import Rotation

    a = as_real_array("angles_deg", angles_deg, (3,))
    if (not isinstance(sequence, str) or len(sequence) != 3
            or not (set(sequence) <= set("xyz") or set(sequence) <= set("XYZ"))
            or sequence[0] == sequence[1] or sequence[1] == sequence[2]):
        raise ValueError(
            f"parameter 'sequence' = {sequence!r}: must be three axis letters, all lower "
            "case (extrinsic, e.g. 'xyz', 'zxz') or all upper case (intrinsic, e.g. 'XYZ'), "
            "no axis twice in a row"
        )
    R = Rotation.from_euler(sequence, a, degrees=True).as_matrix()
    T = np.ascontiguousarray(R.T)
    # snap round-off so that e.g. 90-degree rotations give exact zeros and ones
    T[np.abs(T) < 1e-15] = 0.0
    return T


@dataclass(frozen=True, eq=False)
class Isolator:
    """An isolator whose upper end is attached to the body at ``position``.

    Parameters
    ----------
    position : array_like, shape (3,)
        Upper end relative to the centre of gravity, global axes [m].
    k_linear : array_like, shape (3,)
        Linear stiffness along the isolator's own x, y, z axes [N/m].
    k_cubic : array_like, shape (3,)
        Cubic stiffness [N/m^3]; the force law is ``k_linear u + k_cubic u^3``.
    damping : array_like, shape (3,)
        Viscous damping along the isolator's axes [N s/m].
    orientation : array_like, shape (3, 3), optional
        Rotation matrix ``T_i`` of paper Eq. (1) from global to isolator axes
        (identity by default).
    laws : sequence of 3 ForceLaw, optional
        Any force laws for the three local axes; replaces ``k_linear``/``k_cubic``
        (then ``k_linear`` holds each law's tangent stiffness at rest and ``k_cubic``
        zeros).

    Notes
    -----
    Li, Shuai & Ma (2024), Eq. (1): the local deflection is ``u = T_i G_i q``, the local
    force ``f = K_l u + K_n u^3 + C du`` and the force on the body ``-T_i^T f``.
    """

    position: np.ndarray
    k_linear: np.ndarray | None = None
    k_cubic: np.ndarray = (0.0, 0.0, 0.0)
    damping: np.ndarray = (0.0, 0.0, 0.0)
    orientation: np.ndarray | None = None
    laws: tuple = field(default=None)

    def __post_init__(self):
        pos = as_real_array("position", self.position, (3,))
        damp = as_real_array("damping", self.damping, (3,))
        if np.any(damp < 0):
            raise ValueError(f"parameter 'damping' = {damp.tolist()}: must be >= 0 on every axis")
        R = np.eye(3) if self.orientation is None else _check_rotation(self.orientation)
        if self.laws is None:
            if self.k_linear is None:
                raise ValueError("parameter 'k_linear' is missing: give k_linear or laws")
            kl = as_real_array("k_linear", self.k_linear, (3,))
            kc = as_real_array("k_cubic", self.k_cubic, (3,))
            laws = tuple(
                PolynomialLaw((float(kl[a]), 0.0, float(kc[a]))) if kc[a] != 0
                else PolynomialLaw((float(kl[a]),))
                for a in range(3)
            )
        else:
            if self.k_linear is not None or np.any(np.asarray(self.k_cubic) != 0):
                raise ValueError(
                    f"parameters 'laws' and 'k_linear'/'k_cubic' = {self.k_linear!r}/"
                    f"{self.k_cubic!r} both given: give either laws or the stiffnesses"
                )
            laws = tuple(self.laws)
            if len(laws) != 3 or not all(isinstance(w, ForceLaw) for w in laws):
                raise ValueError(
                    f"parameter 'laws' = {self.laws!r}: must be three ForceLaw objects (x, y, z)"
                )
            kl = np.array([w.linear_stiffness for w in laws])
            kc = np.zeros(3)
        for name, arr in (("position", pos), ("damping", damp), ("orientation", R)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "k_linear", kl)
        object.__setattr__(self, "k_cubic", kc)
        object.__setattr__(self, "laws", laws)

    @property
    def kinematic_matrix(self) -> np.ndarray:
        """``G_i`` of paper Eq. (1), shape (3, 6): global deflection = ``G_i q``."""
        ax, ay, az = self.position
        S = np.array([[0.0, az, -ay], [-az, 0.0, ax], [ay, -ax, 0.0]])
        return np.hstack([np.eye(3), S])
