"""Harmonic excitation of the body: forces and moments at the centre of gravity."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_real_array, check_in_range, check_positive

__all__ = ["Excitation"]


@dataclass(frozen=True, eq=False)
class Excitation:
    """Harmonic generalized force ``F(t) = Re(A e^{i Omega t}) * Omega**frequency_power``.

    Parameters
    ----------
    force : array_like, shape (3,)
        Amplitudes ``(Fx, Fy, Fz)`` of ``F cos(Omega t)`` at the centre of gravity [N].
    moment : array_like, shape (3,)
        Amplitudes ``(Mx, My, Mz)`` [N m].

    Notes
    -----
    The complex amplitude ``A`` (6,) is stored in :attr:`amplitude`; real inputs mean
    cosine excitation, as in paper Eq. (14)-(15). ``frequency_power = 2`` gives an
    excitation growing with ``Omega**2`` (rotating unbalance).
    """

    force: np.ndarray = (0.0, 0.0, 0.0)
    moment: np.ndarray = (0.0, 0.0, 0.0)
    frequency_power: float = 0.0
    _amplitude: np.ndarray | None = None

    def __post_init__(self):
        if self._amplitude is None:
            F = as_real_array("force", self.force, (3,))
            Mo = as_real_array("moment", self.moment, (3,))
            amp = np.concatenate([F, Mo]).astype(complex)
        else:
            amp = np.asarray(self._amplitude, dtype=complex)
            if amp.shape != (6,) or not np.all(np.isfinite(amp)):
                raise ValueError(
                    f"parameter 'amplitude' = {amp!r}: must be 6 finite complex amplitudes"
                )
        if not np.any(amp != 0):
            raise ValueError(
                "parameters 'force' and 'moment' are all zero: the excitation must have "
                "at least one non-zero component"
            )
        check_positive("frequency_power", self.frequency_power, allow_zero=True)
        amp.setflags(write=False)
        object.__setattr__(self, "_amplitude", amp)
        object.__setattr__(self, "force", amp[:3].real.copy())
        object.__setattr__(self, "moment", amp[3:].real.copy())

    @property
    def amplitude(self) -> np.ndarray:
        """Complex 6-vector amplitude ``A`` (at ``Omega = 1`` if ``frequency_power > 0``)."""
        return self._amplitude

    def amplitude_at(self, omega):
        """Complex amplitude at frequency (array) ``omega``, shape (..., 6)."""
        omega = np.asarray(omega, dtype=float)
        return self._amplitude * (omega[..., None] ** self.frequency_power)

    @property
    def force_magnitude(self) -> np.ndarray:
        """|F_v| of each force direction (3,): the reference of ``T_v`` (paper Eq. 12)."""
        return np.abs(self._amplitude[:3])

    @classmethod
    def at_point(cls, force, point):
        """Force ``force`` applied at ``point`` relative to the centre of gravity.

        The moments are ``M = s x F`` (paper Eq. 15): ``Mx = sy Fz - sz Fy``,
        ``My = sz Fx - sx Fz``, ``Mz = sx Fy - sy Fx``.
        """
        F = as_real_array("force", force, (3,))
        s = as_real_array("point", point, (3,))
        return cls(force=F, moment=np.cross(s, F))

    @classmethod
    def rotating_unbalance(cls, unbalance, axis="x", point=(0.0, 0.0, 0.0), phase_deg=0.0):
        """Rotating unbalance ``m_e e`` [kg m] on a shaft along ``axis`` through ``point``.

        The force ``m_e e Omega^2`` rotates in the plane normal to the shaft; for
        ``axis="x"``: ``F = m_e e Omega^2 (0, cos(Omega t), sin(Omega t))``. Omega is in
        rad/s (or paper units) and the returned excitation has ``frequency_power = 2``.
        """
        me = check_positive("unbalance", unbalance)
        if axis not in ("x", "y", "z"):
            raise ValueError(f"parameter 'axis' = {axis!r}: must be 'x', 'y' or 'z'")
        ph = np.deg2rad(check_in_range("phase_deg", phase_deg, -360.0, 360.0))
        a = "xyz".index(axis)
        b, c = (a + 1) % 3, (a + 2) % 3
        F = np.zeros(3, dtype=complex)
        F[b] = me * np.exp(1j * ph)
        F[c] = -1j * me * np.exp(1j * ph)  # Re(-i e^{iwt}) = sin(wt)
        s = as_real_array("point", point, (3,))
        Mo = np.cross(s.astype(complex), F)
        return cls(frequency_power=2.0, _amplitude=np.concatenate([F, Mo]))

    def __repr__(self):
        return (f"Excitation(force={np.round(self.amplitude[:3], 6).tolist()}, "
                f"moment={np.round(self.amplitude[3:], 6).tolist()}, "
                f"frequency_power={self.frequency_power:g})")
