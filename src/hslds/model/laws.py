"""Isolator force laws: the restoring force of one isolator along one of its own axes.

A law is a small Python object that knows its parameters; for the compiled solvers it
is lowered to an integer ``kind`` and a fixed-length parameter vector, and evaluated by
:func:`axis_force`, the single compiled dispatcher every solver (statics, time
integration, linearisation) calls. Adding a law means adding a
subclass here and one branch in :func:`axis_force`; no solver changes.

Laws are uncoupled per axis: the force along local axis ``a`` depends only on the
deflection along ``a`` (as in paper Eq. 1, where ``K_il`` and ``K_in`` are diagonal
in the isolator's own axes). Viscous damping is added separately by the system.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np

from .._validation import as_real_array, check_in_range, check_positive

__all__ = [
    "ForceLaw",
    "PolynomialLaw",
    "LinearLaw",
    "CubicLaw",
    "SnubberLaw",
    "ThreeSpringLaw",
    "HSLDSLaw",
    "hslds_coefficients",
    "hslds_law",
    "axis_force",
    "N_PARAMS",
]

#: length of the parameter vector of every compiled law (law_params_at and
#: other_law_force_p spell out these 8 entries)
N_PARAMS = 8
#: highest polynomial power a PolynomialLaw may have
MAX_POWER = N_PARAMS - 1

KIND_POLYNOMIAL = 0
KIND_SNUBBER = 1
KIND_THREE_SPRING = 2


@numba.njit(cache=True, fastmath=False, inline="always")
def cubic_force(p1, p2, p3, u):
    """``p1 u + p2 u^2 + p3 u^3`` in Horner form: the polynomial law of degree at most 3.

    The one expression of that law. For a degree below 3 (``p3 = 0``, and ``p2 = 0``)
    it gives exactly the shorter Horner forms of :func:`polynomial_force`, bit for bit
    (``0 u + 0 = 0``, ``0 u + p = p``), which is what lets the time integrator evaluate
    all such axes in one branch-free, vectorised loop
    (:func:`hslds.model.kernels.polynomial_block_sums`).
    """
    return ((p3 * u + p2) * u + p1) * u


@numba.njit(cache=True, fastmath=False, inline="always")
def polynomial_force(params, i, a, u):
    """Force and tangent of the polynomial law of entry ``(i, a)`` of the lowered array.

    ``params`` is the ``(N, 3, N_PARAMS)`` lowered parameter array; it is indexed in
    place, never sliced: a slice ``params[i, a]`` is an array view that numba builds
    (with reference counting) on every call, which tripled the cost of the force kernel.
    """
    # f = sum_k p[k] u^k (k = 1..deg), Horner form; tangent alongside. p[0] holds the
    # highest non-zero power deg (0: the zero law), so a linear or cubic law costs only
    # its own terms (this halves the kernel's cost for the paper's raft).
    deg = params[i, a, 0]
    # the cubic (the paper's law and its HSLDS relatives) and the linear spring written
    # out: a loop with a data-dependent trip count costs the kernel ~40 % more
    if deg == 3.0:
        p1 = params[i, a, 1]
        p2 = params[i, a, 2]
        p3 = params[i, a, 3]
        return cubic_force(p1, p2, p3, u), (3.0 * p3 * u + 2.0 * p2) * u + p1
    if deg == 1.0:
        return params[i, a, 1] * u, params[i, a, 1]
    f = 0.0
    df = 0.0
    for k in range(int(deg), 0, -1):
        df = df * u + f
        f = f * u + params[i, a, k]
    return f * u, f + u * df


@numba.njit(cache=True, inline="always")
def law_params_at(params, i, a):
    """The ``N_PARAMS`` lowered parameters ``params[i, a, :]`` as a tuple (no array view)."""
    return (params[i, a, 0], params[i, a, 1], params[i, a, 2], params[i, a, 3],
            params[i, a, 4], params[i, a, 5], params[i, a, 6], params[i, a, 7])


@numba.njit(cache=True, inline="always")
def other_law_force_p(kind, p, u):
    """Force and tangent of the non-polynomial laws; ``p`` the parameter tuple (compiled).

    The model kernels evaluate polynomial axes in a tight first pass and these laws in a
    second pass only when a system has such laws. Inlined, on a tuple of scalars: an
    array view or a call that may raise in that pass makes numba keep the reference
    counting of every array argument of the kernel, ~150 ns per kernel call even when
    the pass never runs. Callers compile with ``error_model="numpy"`` so the division
    below has no raise path either (its divisor is positive for every valid law).
    """
    if kind == KIND_SNUBBER:
        # p: [0]=k1, [1]=k3, [2]=gap, [3]=k_snubber
        f = p[0] * u + p[1] * u * u * u
        df = p[0] + 3.0 * p[1] * u * u
        over = abs(u) - p[2]
        if over > 0.0:
            f += p[3] * over * (1.0 if u > 0.0 else -1.0)
            df += p[3]
        return f, df
    # KIND_THREE_SPRING; p: [0]=k_v, [1]=alpha (oblique/vertical), [2]=l,
    # [3]=s2=(1-l^2)/h^2
    kv = p[0]
    al = p[1]
    l = p[2]
    s2 = p[3]
    r = s2 * u * u + l * l
    inv = 1.0 / math.sqrt(r)
    f = kv * u * (1.0 + 2.0 * al * (1.0 - inv))
    df = kv * (1.0 + 2.0 * al * (1.0 - inv + s2 * u * u * inv / r))
    return f, df


@numba.njit(cache=True, inline="always")
def axis_force(kind, params, i, a, u):
    """Force and tangent stiffness of the law of isolator ``i``, local axis ``a`` (compiled).

    Parameters
    ----------
    kind : int
        Law code (``KIND_*``) of that entry.
    params : ndarray, shape (N, 3, N_PARAMS)
        Lowered parameters of all isolators (``System.arrays``); a single law's vector
        ``p`` is evaluated as ``axis_force(kind, p.reshape(1, 1, -1), 0, 0, u)``.
    i, a : int
        Isolator and local axis.
    u : float
        Deflection along the axis [m, or paper length units].

    Returns
    -------
    f, k : float
        Force [N] and tangent stiffness df/du [N/m].
    """
    if kind == KIND_POLYNOMIAL:
        return polynomial_force(params, i, a, u)
    return other_law_force_p(kind, law_params_at(params, i, a), u)


class ForceLaw:
    """Base class of isolator force laws along one axis.

    Subclasses provide :meth:`lower` (kind code and parameter vector for the compiled
    dispatcher :func:`axis_force`) and :meth:`force_reference` (a plain NumPy
    evaluation used as the independent reference path in tests). ``restrains`` says
    whether the law resists deflection at all (used to detect unrestrained rigid-body
    directions); ``is_linear`` whether the force is linear in the deflection.
    """

    kind: int = -1

    def lower(self) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def force_reference(self, u):  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def restrains(self) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def is_linear(self) -> bool:
        return False

    @property
    def linear_stiffness(self) -> float:
        """Tangent stiffness at zero deflection [N/m]."""
        return float(axis_force(self.kind, self.lower().reshape(1, 1, -1), 0, 0, 0.0)[1])

    def __call__(self, u):
        """Force and tangent stiffness at deflection(s) ``u`` (compiled path)."""
        u = np.asarray(u, dtype=float)
        p = self.lower().reshape(1, 1, -1)
        f = np.empty_like(u)
        k = np.empty_like(u)
        for idx in np.ndindex(u.shape):
            f[idx], k[idx] = axis_force(self.kind, p, 0, 0, float(u[idx]))
        return f, k


@dataclass(frozen=True)
class PolynomialLaw(ForceLaw):
    """``f(u) = sum_k c_k u^k`` for k = 1 .. 7 (no constant term: zero force at rest).

    Parameters
    ----------
    coefficients : sequence of float
        ``c_1, c_2, ...`` [N/m, N/m^2, ...]; at most 7.
    """

    coefficients: tuple = (1.0,)
    kind = KIND_POLYNOMIAL

    def __post_init__(self):
        c = as_real_array("coefficients", self.coefficients, (None,))
        if c.size == 0 or c.size > MAX_POWER:
            raise ValueError(
                f"parameter 'coefficients' has {c.size} entries: must have 1 to {MAX_POWER}"
            )
        object.__setattr__(self, "coefficients", tuple(float(x) for x in c))

    def lower(self):
        # [0] = highest non-zero power (Horner starts there), [1..7] = c_1..c_7
        p = np.zeros(N_PARAMS)
        p[1 : 1 + len(self.coefficients)] = self.coefficients
        nonzero = [n for n, c in enumerate(self.coefficients, start=1) if c != 0.0]
        p[0] = float(max(nonzero, default=0))
        return p

    def force_reference(self, u):
        u = np.asarray(u, dtype=float)
        f = np.zeros_like(u)
        k = np.zeros_like(u)
        for n, c in enumerate(self.coefficients, start=1):
            f = f + c * u**n
            k = k + n * c * u ** (n - 1)
        return f, k

    @property
    def restrains(self):
        return any(c != 0.0 for c in self.coefficients)

    @property
    def is_linear(self):
        return all(c == 0.0 for c in self.coefficients[1:])


def LinearLaw(k: float) -> PolynomialLaw:
    """Linear spring ``f = k u`` [k in N/m]."""
    return PolynomialLaw((float(as_real_array("k", k, ())),))


def CubicLaw(k1: float, k3: float) -> PolynomialLaw:
    """Duffing spring ``f = k1 u + k3 u^3`` (paper Eq. 1 with diagonal K_il, K_in)."""
    return PolynomialLaw(
        (float(as_real_array("k1", k1, ())), 0.0, float(as_real_array("k3", k3, ())))
    )


@dataclass(frozen=True)
class SnubberLaw(ForceLaw):
    """Cubic spring plus a linear snubber (end stop) beyond a free gap.

    ``f = k1 u + k3 u^3 + k_snubber (|u| - gap) sign(u)`` for ``|u| > gap``.
    """

    k1: float
    k3: float = 0.0
    gap: float = 1.0
    k_snubber: float = 0.0
    kind = KIND_SNUBBER

    def __post_init__(self):
        for name in ("k1", "k3"):
            as_real_array(name, getattr(self, name), ())
        check_positive("gap", self.gap)
        check_positive("k_snubber", self.k_snubber, allow_zero=True)

    def lower(self):
        p = np.zeros(N_PARAMS)
        p[:4] = (self.k1, self.k3, self.gap, self.k_snubber)
        return p

    def force_reference(self, u):
        u = np.asarray(u, dtype=float)
        over = np.maximum(np.abs(u) - self.gap, 0.0)
        f = self.k1 * u + self.k3 * u**3 + self.k_snubber * over * np.sign(u)
        k = self.k1 + 3 * self.k3 * u**2 + self.k_snubber * (over > 0)
        return f, k

    @property
    def restrains(self):
        return self.k1 != 0 or self.k3 != 0 or self.k_snubber != 0


@dataclass(frozen=True)
class ThreeSpringLaw(ForceLaw):
    """Exact force of the three-spring QZS mechanism (vertical + two oblique springs).

    ``f(u) = k_v u [1 + 2 alpha (1 - 1/sqrt((1 - l^2)(u/h)^2 + l^2))]``, with ``l`` the
    compression factor of the oblique springs at the rated load (compressed length /
    free length), ``alpha`` the oblique-to-vertical stiffness ratio and ``h`` the length
    unit ``L0 sqrt(1 - l^2)``. Its Taylor expansion to cubic order is the paper's law
    (:func:`hslds_coefficients`).

    Notes
    -----
    Li, Shuai & Ma (2024), Sci. Rep. 14:8212, text after Eq. (2) and Table 1 (refs. 34,
    35 there); PHYSICS.md section 1.
    """

    k_v: float = 1.0
    l_hat: float = 2.0 / 3.0
    alpha: float = 1.0
    h: float = 1.0
    kind = KIND_THREE_SPRING

    def __post_init__(self):
        check_positive("k_v", self.k_v)
        check_in_range("l_hat", self.l_hat, 0.0, 1.0, low_open=True)
        check_positive("alpha", self.alpha, allow_zero=True)
        check_positive("h", self.h)

    def lower(self):
        p = np.zeros(N_PARAMS)
        p[:4] = (self.k_v, self.alpha, self.l_hat, (1 - self.l_hat**2) / self.h**2)
        return p

    def force_reference(self, u):
        u = np.asarray(u, dtype=float)
        s2 = (1 - self.l_hat**2) / self.h**2
        r = s2 * u**2 + self.l_hat**2
        f = self.k_v * u * (1 + 2 * self.alpha * (1 - r**-0.5))
        k = self.k_v * (1 + 2 * self.alpha * (1 - r**-0.5 + s2 * u**2 * r**-1.5))
        return f, k

    @property
    def restrains(self):
        return True


def hslds_coefficients(l_hat: float, stiffness_ratio: float = 1.0) -> tuple[float, float]:
    """Linear and cubic stiffness of the paper's HSLDS isolator from the compression factor.

    Parameters
    ----------
    l_hat : float
        Compression factor (compressed / free length of the oblique springs), in (0, 1].
        ``2/3`` gives quasi-zero stiffness, ``1`` the equivalent linear system (ELS).
    stiffness_ratio : float
        Oblique-to-vertical spring stiffness ratio ``alpha`` (1 in the paper).

    Returns
    -------
    k_lz, k_nz : float
        Dimensionless ``k_lz = 1 - 2 alpha (1 - l)/l`` and ``k_nz = alpha (1 - l^2)/l^3``
        (normalised by the vertical static stiffness ``k_z`` and the length ``l_c``).

    Notes
    -----
    Li, Shuai & Ma (2024), text after Eq. (2), garbled in the published text;
    PHYSICS.md section 1 gives the form used here. With ``alpha = 1``: QZS at
    ``l = 2/3`` (``k_lz = 0``, ``k_nz = 1.875``); ``l = 0.667`` gives ``k_lz = 0.0015``.
    """
    l = check_in_range("l_hat", l_hat, 0.0, 1.0, low_open=True)
    a = check_positive("stiffness_ratio", stiffness_ratio, allow_zero=True)
    # k_lz = 1 - 2 a (1 - l)/l written as (l (1 + 2 a) - 2 a)/l: the same number, but the
    # float nearest 2/3 then gives k_lz = 0 exactly instead of -2.2e-16 (a spurious
    # negative stiffness at QZS)
    return (l * (1.0 + 2.0 * a) - 2.0 * a) / l, a * (1.0 - l * l) / l**3


@dataclass(frozen=True)
class HSLDSLaw(PolynomialLaw):
    """The paper's cubic HSLDS law (a PolynomialLaw) that remembers its mechanism.

    Built by :func:`hslds_law`; the extra fields say which three-spring mechanism the
    cubic is the Taylor expansion of, so that its range of validity can be checked
    against the exact law (:meth:`exact`, :meth:`validity_deflection`). The force is the
    polynomial's: the compiled solvers see a PolynomialLaw.
    """

    l_hat: float = 2.0 / 3.0
    k_z: float = 1.0
    length: float = 1.0
    stiffness_ratio: float = 1.0

    def exact(self) -> ThreeSpringLaw:
        """The exact three-spring law this cubic expands (same rated-point stiffness)."""
        return ThreeSpringLaw(self.k_z, self.l_hat, self.stiffness_ratio, self.length)

    def validity_deflection(self, tolerance: float = 0.05) -> float:
        """Smallest ``|u|`` [m] at which the cubic and the exact law differ by more than
        ``tolerance`` of the exact force (``inf`` if they never do, as for the ELS)."""
        return self.length * _cubic_validity(self.l_hat, self.stiffness_ratio, tolerance)


@functools.lru_cache(maxsize=256)
def _cubic_validity(l_hat: float, alpha: float, tolerance: float) -> float:
    """``|u| / h`` where the cubic HSLDS law leaves ``tolerance`` of the exact one."""
    law = hslds_law(l_hat, 1.0, 1.0, alpha)

    def error(u):
        f_cubic = law.force_reference(u)[0]
        f_exact = law.exact().force_reference(u)[0]
        return np.abs(f_cubic - f_exact) - tolerance * np.abs(f_exact)

    u = np.geomspace(1e-6, 1e3, 2000)
    bad = np.flatnonzero(error(u) > 0)
    if bad.size == 0:
        return math.inf
    if bad[0] == 0:
        return 0.0
    lo, hi = float(u[bad[0] - 1]), float(u[bad[0]])
    for _ in range(60):  # bisection to round-off
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if error(mid) <= 0 else (lo, mid)
    return lo


def hslds_law(l_hat: float, k_z: float = 1.0, length: float = 1.0,
              stiffness_ratio: float = 1.0) -> HSLDSLaw:
    """The paper's cubic HSLDS law, dimensional: ``f = k_z (k_lz u + k_nz u^3 / length^2)``.

    ``k_z`` is the static (rated-load) stiffness [N/m] and ``length`` the length unit
    ``l_c`` [m] that makes ``k_nz`` dimensionless (paper: ``k_nz_hat = k_nz l_c^2 / k_z``).
    The result is a PolynomialLaw (:class:`HSLDSLaw`) that also knows the exact
    three-spring law it expands.
    """
    k_lz, k_nz = hslds_coefficients(l_hat, stiffness_ratio)
    k_z = check_positive("k_z", k_z)
    length = check_positive("length", length)
    return HSLDSLaw((k_z * k_lz, 0.0, k_z * k_nz / length**2), float(l_hat), k_z, length,
                    float(stiffness_ratio))
