"""Ready-made objectives and constraints of a raft design: ``f(**design) -> float``.

Every factory returns a :class:`DesignFunction`: a picklable callable (a module-level
class, so it ships to worker processes and Dask workers) that builds the system with
``make_system(**design)`` (default :func:`hslds.paper.standard_system`, whose keywords are
``l_hat``, ``H_z``, ``D_r``, ``xi``) and returns one number in the system's units.
Objectives are minimised; a constraint is feasible where it is ``<= 0``
(:func:`at_most`, :func:`at_least` turn any objective into one).

A design the analysis cannot evaluate (an integration that failed, a swing case without
an equilibrium for a deflection objective) raises ``ValueError``; the optimiser records
the message and treats the design as infeasible. Nothing returns NaN.

The expensive analyses (an inclination check, a frequency response) are shared: the
objectives and constraints of one design that need the same analysis compute it once
(a small per-process cache keyed by the design and the analysis settings).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from .._validation import check_frequencies, describe
from ..model import Excitation, System

__all__ = [
    "DesignFunction",
    "band_transmissibility",
    "onset_frequency",
    "swing_deflection",
    "isolator_utilisation",
    "inclination_margin",
    "stroke",
    "natural_frequencies_outside",
    "at_most",
    "at_least",
    "paper_system",
]

_DIRS = ("x", "y", "z")


def paper_system(l_hat: float = 0.667, H_z: float = 1.0, D_r: float = 0.5, xi: float = 0.06,
                 stiffness_ratio: float = 1.0) -> System:
    """The paper's raft (:func:`hslds.paper.standard_system`), the default ``make_system``.

    Notes
    -----
    Li, Shuai & Ma (2024), Table 1 and Eq. (11); the defaults are the paper's QZS design
    (l_hat 0.667) at Table 1's H_z and D_r with xi = 0.06 (Fig. 6).
    """
    from ..paper import standard_system

    return standard_system(l_hat, H_z, D_r, xi, stiffness_ratio=stiffness_ratio)


def _callable_name(f) -> str:
    mod = getattr(f, "__module__", None) or ""
    name = getattr(f, "__qualname__", None) or type(f).__qualname__
    return f"{mod}.{name}" if mod else name


# ------------------------------------------------------------------------- cache
class _Cache:
    """A small per-process LRU of analysis results shared by a design's functions."""

    def __init__(self, size: int = 64):
        self.size = size
        self.data: OrderedDict = OrderedDict()
        self.lock = threading.Lock()

    def get(self, key, compute):
        with self.lock:
            if key in self.data:
                self.data.move_to_end(key)
                return self.data[key]
        value = compute()
        with self.lock:
            self.data[key] = value
            while len(self.data) > self.size:
                self.data.popitem(last=False)
        return value

    def clear(self):
        with self.lock:
            self.data.clear()


_CACHE = _Cache()


def _maker_key(make_system) -> tuple:
    # the name for readability, the id because two lambdas share a name
    return (_callable_name(make_system), id(make_system))


def _design_key(design: Mapping) -> tuple:
    return tuple(sorted((k, repr(v)) for k, v in design.items()))


def _fmt(design: Mapping) -> str:
    return ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v!r}"
                     for k, v in design.items())


# ------------------------------------------------------------------------- base
class DesignFunction:
    """A named scalar function of the design variables, ``f(**design) -> float``.

    Attributes
    ----------
    name : str
        Short label (used as the objective's or constraint's name, and on plots).
    unit : str
        Unit of the value (the system's units).
    make_system : callable
        ``make_system(**design) -> System``.
    """

    name: str = "f"
    unit: str = ""
    kind: str = "objective"

    def __init__(self, make_system: Callable | None = None):
        make_system = paper_system if make_system is None else make_system
        if not callable(make_system):
            raise ValueError(f"parameter 'make_system' = {describe(make_system)}: must be a "
                             "callable make_system(**design) -> hslds.System")
        self.make_system = make_system

    # what the subclass computes
    def evaluate(self, system: System, design: dict) -> float:  # pragma: no cover
        raise NotImplementedError

    def settings(self) -> dict:
        """JSON-able settings (part of :meth:`identity`)."""
        return {}

    def identity(self) -> dict:
        """What identifies this function in a state file (a rerun must match it)."""
        return {"function": type(self).__name__, "name": self.name,
                "make_system": _callable_name(self.make_system), **self.settings()}

    def system(self, design: dict) -> System:
        key = ("system", _maker_key(self.make_system), _design_key(design))
        sys_ = _CACHE.get(key, lambda: self.make_system(**design))
        if not isinstance(sys_, System):
            raise ValueError(f"make_system({_fmt(design)}) returned {describe(sys_)}: must "
                             "be a hslds.System")
        return sys_

    @property
    def unit_system(self) -> str:
        """``"paper"`` or ``"SI"``: the units of the systems ``make_system`` builds."""
        if self.make_system is paper_system or getattr(self.make_system, "__name__", "") \
                == "standard_system":
            return "paper"
        doc = getattr(self.make_system, "doc", None)
        if isinstance(doc, dict):
            return "paper" if doc.get("units") == "paper" else "SI"
        return ""

    def _unit(self, quantity: str) -> str:
        return {"paper": {"length": "l_c", "frequency": "Omega"},
                "SI": {"length": "m", "frequency": "rad/s"}}.get(
            self.unit_system, {}).get(quantity, quantity)

    def __call__(self, **design) -> float:
        value = float(self.evaluate(self.system(design), design))
        if not math.isfinite(value):
            raise ValueError(f"{self.name} is {value} at {_fmt(design)}")
        return value

    def __repr__(self):
        return f"<{type(self).__name__} {self.name!r} [{self.unit}]>"


def _excitation(excitation, design):
    exc = excitation(**design) if callable(excitation) and not isinstance(
        excitation, Excitation) else excitation
    if not isinstance(exc, Excitation):
        raise ValueError(f"the excitation is {describe(exc)}: must be a hslds.Excitation or "
                         "a callable excitation(**design) -> Excitation")
    return exc


def _excitation_identity(excitation) -> str:
    if isinstance(excitation, Excitation):
        a = np.asarray(excitation.amplitude)
        return (f"amplitude={np.array2string(a, precision=17, separator=',')}, "
                f"frequency_power={excitation.frequency_power}")
    return _callable_name(excitation)


def _directions(directions) -> tuple:
    d = tuple(directions) if isinstance(directions, str) else tuple(directions)
    if not d or any(v not in _DIRS for v in d) or len(set(d)) != len(d):
        raise ValueError(f"parameter 'directions' = {directions!r}: must be distinct "
                         "directions from 'x', 'y', 'z'")
    return d


def _band(band, name="band") -> tuple:
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ValueError(f"parameter '{name}' = {describe(band)}: must be (low, high) "
                         "frequencies") from None
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"parameter '{name}' = ({lo}, {hi}): must satisfy 0 < low < high "
                         "< inf [the system's angular-frequency unit]")
    return lo, hi


def _band_grid(band, points) -> np.ndarray:
    """``points`` equally spaced frequencies over ``band`` (an integer >= 2)."""
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
        raise ValueError(f"parameter 'points' = {points!r}: must be an integer >= 2")
    return np.linspace(band[0], band[1], int(points))


def _protocols(protocols) -> tuple:
    """One protocol name or several, as a non-empty tuple of known names."""
    protocols = (protocols,) if isinstance(protocols, str) else tuple(protocols)
    if not protocols or any(p not in PROTOCOL_NAMES for p in protocols):
        raise ValueError(f"parameter 'protocols' = {protocols!r}: must be protocols from "
                         f"{PROTOCOL_NAMES}")
    return protocols


# ------------------------------------------------------------------ transmissibility
PROTOCOL_NAMES = ("rest", "linear", "sweep-up", "sweep-down")


class BandTransmissibility(DesignFunction):
    """Max or mean of T [dB] over an operating band; see :func:`band_transmissibility`."""

    unit = "dB"

    def __init__(self, band, excitation, directions, statistic, points, method, protocols,
                 make_system, time_options):
        super().__init__(make_system)
        self.band = _band(band)
        self.directions = _directions(directions)
        if statistic not in ("max", "mean"):
            raise ValueError(f"parameter 'statistic' = {statistic!r}: must be 'max' or 'mean'")
        self.statistic = statistic
        self.omega = _band_grid(self.band, points)
        if method not in ("time", "linear", "hb"):
            raise ValueError(f"parameter 'method' = {method!r}: must be 'time' (time "
                             "integration), 'linear' or 'hb' (harmonic balance)")
        self.method = method
        protocols = _protocols(protocols)
        if method != "time" and protocols != ("rest",):
            raise ValueError(f"parameter 'protocols' = {protocols!r} with method {method!r}: "
                             "protocols apply to time integration only")
        if method == "hb":
            import importlib.util

            if importlib.util.find_spec("hslds.solvers.harmonic") is None:
                raise ValueError("parameter 'method' = 'hb': harmonic balance "
                                 "(hslds.harmonic_balance) is not available in this version")
        self.protocols = protocols
        self.excitation = excitation
        self.time_options = dict(time_options)
        dirs = "".join(self.directions)
        self.name = (f"T_{dirs} {statistic} {self.band[0]:g}-{self.band[1]:g}")

    def settings(self):
        return {"band": list(self.band), "directions": list(self.directions),
                "statistic": self.statistic, "points": int(self.omega.size),
                "method": self.method, "protocols": list(self.protocols),
                "excitation": _excitation_identity(self.excitation),
                "time_options": {k: repr(v) for k, v in sorted(self.time_options.items())}}

    def curve(self, design: dict) -> np.ndarray:
        """Worst-case T [dB] over the protocols at each band point, (points, 3)."""
        system = self.system(design)
        exc = _excitation(self.excitation, design)
        shared = {k: v for k, v in self.settings().items()
                  if k not in ("statistic", "directions")}
        key = ("T", _maker_key(self.make_system), _design_key(design), repr(shared))
        return _CACHE.get(key, lambda: self._curve(system, exc, design))

    def _curve(self, system, exc, design):
        if self.method == "linear":
            from ..analysis.linear import linear_transmissibility

            return np.asarray(linear_transmissibility(system, exc, self.omega).db)
        if self.method == "hb":  # pragma: no cover - enabled when harmonic balance lands
            return _hb_worst_case(system, exc, self.omega)
        worst = np.full((self.omega.size, 3), -np.inf)
        for protocol in self.protocols:
            db, _ = _time_response(self, system, exc, design, self.omega, protocol,
                                   self.excitation, self.time_options)
            worst = np.maximum(worst, db)
        return worst

    def evaluate(self, system, design):
        db = self.curve(design)
        cols = [_DIRS.index(d) for d in self.directions]
        vals = db[:, cols]
        if not np.all(np.isfinite(vals)):
            raise ValueError(f"{self.name}: T is not finite in directions {self.directions} "
                             f"at {_fmt(design)} (the excitation has no force component "
                             "there, or points failed)")
        return float(vals.max() if self.statistic == "max" else vals.mean())


def _time_response(fn, system, exc, design, omega, protocol, excitation, time_options):
    """One protocol's steady-state time integration of a design over ``omega``, shared by
    the functions that need it (band transmissibility, stroke): ``(T [dB], peak
    deflection (F, N, 3))``, T at non-periodic points the top of its window spread.

    Cached per design, frequencies, protocol, excitation and options, so that a stroke
    over the band of a transmissibility objective costs no further integration.
    """
    from ..analysis.forced_response import transmissibility

    exc_key = (_excitation_identity(excitation),
               None if isinstance(excitation, Excitation) else id(excitation))
    key = ("time response", _maker_key(fn.make_system), _design_key(design),
           np.asarray(omega, float).tobytes(), protocol, exc_key,
           repr(sorted((k, repr(v)) for k, v in time_options.items())))

    def run():
        T = transmissibility(system, exc, omega, protocol=protocol, multistability="off",
                             **time_options)
        db = _upper_db(T, _DIRS, design, protocol)
        return db, np.asarray(T.peak_deflection, dtype=float)

    return _CACHE.get(key, run)


def _point_statuses(T) -> list:
    st = getattr(T, "statuses", None)
    if st is None:
        st = T.status
    return [st] * len(T.omega) if isinstance(st, str) else list(st)


def _upper_db(T, directions, design, protocol) -> np.ndarray:
    """T [dB] of one time-integration result, at non-periodic points the upper end of the
    window-to-window spread (T is known only to it there, PHYSICS.md §3); failed points
    raise ValueError."""
    st = _point_statuses(T)
    bad = [(float(w), s) for w, s in zip(T.omega, st, strict=True)
           if s not in ("converged", "completed", "not periodic", "not converged",
                        "under-resolved", "beyond validity")]
    db = np.array(T.db, dtype=float)
    if bad:
        raise ValueError(f"time integration ({protocol}) failed at {_fmt(design)}: "
                         + ", ".join(f"Omega {w:.4g}: {s}" for w, s in bad[:3]))
    spread = np.nan_to_num(np.asarray(getattr(T, "spread_db", np.zeros_like(db)), float))
    periodic = np.asarray(getattr(T, "periodic", np.ones(db.shape[0], bool)), bool)
    return np.where(periodic[:, None], db, db + spread)


def _hb_worst_case(system, exc, omega):  # pragma: no cover - enabled when HB lands
    import hslds

    res = hslds.harmonic_balance(system, exc, (float(omega[0]), float(omega[-1])), at=omega)
    out = np.full((omega.size, 3), -np.inf)
    for k, w in enumerate(omega):
        on = np.isclose(res.omega, w, rtol=0, atol=1e-12 * max(1.0, w)) & res.stable
        if not on.any():
            raise ValueError(f"harmonic balance found no stable branch at Omega {w:.6g}")
        out[k] = np.nanmax(res.db[on], axis=0)
    return out


def band_transmissibility(band, *, excitation=None, directions=("z",), statistic="max",
                          points: int = 12, method: str = "time", protocols=("rest",),
                          make_system=None, **time_options) -> BandTransmissibility:
    """Objective: max or mean force transmissibility over an operating band [dB].

    Parameters
    ----------
    band : (low, high)
        Operating band [the system's angular-frequency unit; Omega for paper units].
    excitation : Excitation or callable, optional
        Default the paper's eccentric excitation (Eq. 15); a callable
        ``excitation(**design)`` when it depends on the design.
    directions : str or sequence of "x", "y", "z"
        Directions whose T counts (the largest over them, or the mean over all of them).
    statistic : {"max", "mean"}
        ``"max"``: the largest T over the band points and directions; ``"mean"``: the mean
        of T [dB] over them (the study's "band-mean").
    points : int
        Uniformly spaced frequencies over the band, ends included.
    method : {"time", "linear", "hb"}
        ``"time"``: steady-state time integration (:func:`hslds.transmissibility`);
        ``"linear"``: the system linearised at rest (:func:`hslds.linear_transmissibility`,
        exact for linear isolators, cheap); ``"hb"``: harmonic balance, the worst case over
        the stable branches at each point (when ``hslds.harmonic_balance`` is available).
    protocols : str or sequence
        Time integration: the worst case over these protocols at each point
        (``"rest"``, ``"sweep-up"``, ``"sweep-down"``, ``"linear"``): where the raft is
        multistable the highest steady state reached counts.
    make_system : callable, optional
        ``make_system(**design) -> System`` (default :func:`paper_system`).
    **time_options
        Passed to :func:`hslds.transmissibility` (``tol_db=``, ``solver=``, ...).

    Notes
    -----
    ``T_v = 20 log10(RMS F_tv / RMS F_v)`` (paper Eq. 12-13). At points whose response is
    not periodic (PHYSICS.md §3) T is taken at the upper end of its window-to-window
    spread, a conservative value; points where the integration failed make the design
    unevaluable (ValueError).
    """
    from ..paper import eccentric_excitation

    exc = eccentric_excitation() if excitation is None else excitation
    return BandTransmissibility(band, exc, directions, statistic, points, method, protocols,
                                make_system, time_options)


# ------------------------------------------------------------------ onset
class IsolationOnset(DesignFunction):
    """The frequency where T falls through ``level_db``; see :func:`onset_frequency`."""

    @property
    def unit(self):
        return self._unit("frequency")

    def __init__(self, excitation, direction, grid, level_db, method, protocol, make_system,
                 time_options):
        super().__init__(make_system)
        if direction not in _DIRS:
            raise ValueError(f"parameter 'direction' = {direction!r}: must be 'x', 'y' or 'z'")
        self.direction = direction
        self.grid = check_frequencies(grid, "grid")
        if self.grid.size < 2 or np.any(np.diff(self.grid) <= 0):
            raise ValueError("parameter 'grid': must be at least two increasing frequencies")
        self.level_db = float(level_db)
        if method not in ("linear", "time"):
            raise ValueError(f"parameter 'method' = {method!r}: must be 'linear' or 'time'")
        self.method = method
        if protocol not in PROTOCOL_NAMES:
            raise ValueError(f"parameter 'protocol' = {protocol!r}: must be one of "
                             f"{PROTOCOL_NAMES}")
        self.protocol = protocol
        self.excitation = excitation
        self.time_options = dict(time_options)
        self.name = f"onset T_{direction} {self.level_db:g} dB ({method})"

    def settings(self):
        return {"direction": self.direction, "grid": [float(w) for w in self.grid],
                "level_db": self.level_db, "method": self.method, "protocol": self.protocol,
                "excitation": _excitation_identity(self.excitation),
                "time_options": {k: repr(v) for k, v in sorted(self.time_options.items())}}

    def evaluate(self, system, design):
        exc = _excitation(self.excitation, design)
        d = _DIRS.index(self.direction)
        if self.method == "linear":
            from scipy.optimize import brentq

            from ..analysis.linear import linear_transmissibility

            def T(w):
                return float(linear_transmissibility(system, exc, [w]).db[0, d]) - self.level_db

            db = linear_transmissibility(system, exc, self.grid).db[:, d] - self.level_db
            i = _last_down_crossing(db)
            if i is None:
                raise ValueError(f"{self.name}: T_{self.direction} does not fall through "
                                 f"{self.level_db:g} dB on the grid {self.grid[0]:g}-"
                                 f"{self.grid[-1]:g} at {_fmt(design)}")
            if db[i + 1] == 0.0:
                return float(self.grid[i + 1])
            # exact linear T: the root to round-off (brentq on the closed-form solve)
            return float(brentq(T, self.grid[i], self.grid[i + 1], xtol=1e-15, rtol=1e-15))
        from ..analysis.forced_response import transmissibility

        try:
            from ..analysis.onset import onset_frequency as refine
        except ImportError:  # pragma: no cover - before the onset module landed
            refine = None
        res = transmissibility(system, exc, self.grid, protocol=self.protocol,
                               multistability="off", **self.time_options)
        if refine is not None:
            on = refine(system, exc, res, direction=self.direction, level_db=self.level_db)
            if not np.isfinite(on.onset):
                raise ValueError(f"{self.name}: no crossing at {_fmt(design)} ({on.message})")
            return float(on.onset)
        db = np.asarray(res.db)[:, d] - self.level_db  # pragma: no cover
        i = _last_down_crossing(db)  # pragma: no cover
        if i is None:  # pragma: no cover
            raise ValueError(f"{self.name}: no crossing on the grid at {_fmt(design)}")
        w0, w1 = self.grid[i], self.grid[i + 1]  # pragma: no cover
        return float(w0 + (w1 - w0) * db[i] / (db[i] - db[i + 1]))  # pragma: no cover


def _last_down_crossing(y):
    """Index i of the last crossing y[i] >= 0 > y[i+1] along the grid, or None."""
    ok = np.isfinite(y)
    hits = [i for i in range(len(y) - 1) if ok[i] and ok[i + 1] and y[i] >= 0 > y[i + 1]]
    return hits[-1] if hits else None


def onset_frequency(*, excitation=None, direction="z", grid=None, level_db: float = 0.0,
                    method: str = "linear", protocol: str = "rest", make_system=None,
                    **time_options) -> IsolationOnset:
    """Objective: the isolation onset, where T falls through ``level_db`` (0 dB).

    The last crossing from ``T >= level`` to ``T < level`` along the grid (above it the
    raft isolates), refined: for ``method="linear"`` by Brent's method on the exact
    linear T (to round-off), for ``method="time"`` by
    :func:`hslds.analysis.onset.onset_frequency` (time integration with the given
    protocol: for a QZS raft the onset is a jump and depends on it, PHYSICS.md §3).

    Parameters
    ----------
    excitation : Excitation or callable, optional
        Default the paper's vertical excitation (Eq. 14).
    direction : {"x", "y", "z"}
    grid : array_like, optional
        Increasing frequencies bracketing the onset (default ``linspace(0.02, 3, 150)``,
        the paper's Omega range).
    level_db : float
    method : {"linear", "time"}
    protocol : str
        Time integration's protocol (``"rest"``, ``"sweep-up"``, ...).

    Notes
    -----
    For the paper's raft under Eq. (14) the linear onset is ``sqrt(2 k_lz)`` exactly
    (``|k + i w c| = |k - w^2 + i w c|`` at ``w^2 = 2 k``, whatever the damping; PHYSICS.md
    §3), ``k_lz = 1 - 2 (1 - l_hat) / l_hat``.
    """
    from ..paper import vertical_excitation

    exc = vertical_excitation() if excitation is None else excitation
    grid = np.linspace(0.02, 3.0, 150) if grid is None else grid
    return IsolationOnset(exc, direction, grid, level_db, method, protocol, make_system,
                          time_options)


# ------------------------------------------------------------------ inclinations
class _Inclination(DesignFunction):
    """Shared part of the functions built on :func:`hslds.inclination_check`."""

    def __init__(self, limits, rules, rated_load, heel_axis, sequence, make_system):
        super().__init__(make_system)
        from ..analysis.inclination import _as_limits, _as_rules
        from ..model.limits import IsolatorLimits

        self.limits = IsolatorLimits(allowed_deflection=np.inf) if limits is None else \
            _as_limits(limits)
        self.rule_sets = _as_rules(rules)
        self.rules = rules
        if rated_load is None:
            if getattr(self.limits, "rated_load", None) is None:
                raise ValueError("parameter 'rated_load' is missing: give the weight carried "
                                 "at rated load (the paper's dimensionless G, e.g. 1.0), or "
                                 "limits with each isolator's rated_load")
            # a configuration's limits carry the rated load per isolator (hslds check)
            self.rated_load = None
        else:
            self.rated_load = float(rated_load)
            if not (self.rated_load > 0 and math.isfinite(self.rated_load)):
                raise ValueError(f"parameter 'rated_load' = {rated_load!r}: must be > 0")
        self.heel_axis = heel_axis
        self.sequence = sequence
        self.rule_keys = "+".join(r.key for r in self.rule_sets)

    def settings(self):
        return {"limits": repr(self.limits), "rules": [r.key for r in self.rule_sets],
                "rated_load": self.rated_load, "heel_axis": self.heel_axis,
                "sequence": self.sequence}

    def check(self, design: dict):
        """The :class:`~hslds.analysis.inclination.InclinationCheck` of a design (cached)."""
        system = self.system(design)
        key = ("inclination", _maker_key(self.make_system), _design_key(design),
               repr(_Inclination.settings(self)))

        def run():
            from ..analysis.inclination import inclination_check

            return inclination_check(system, self.limits, rules=self.rule_sets,
                                     rated_load=self.rated_load, heel_axis=self.heel_axis,
                                     sequence=self.sequence)

        return _CACHE.get(key, run)


def _axes(axes) -> list:
    a = (axes,) if isinstance(axes, str) else tuple(axes)
    if len(a) == 1 and len(a[0]) > 1 and set(a[0]) <= set(_DIRS):
        a = tuple(a[0])
    if not a or any(v not in _DIRS for v in a):
        raise ValueError(f"parameter 'axes' = {axes!r}: must be axes from 'x', 'y', 'z'")
    return [_DIRS.index(v) for v in a]


class SwingDeflection(_Inclination):
    """Largest isolator deflection over a rule set's inclinations; see
    :func:`swing_deflection`."""

    @property
    def unit(self):
        return self._unit("length")

    def __init__(self, rules, rated_load, axes, heel_axis, sequence, make_system, limits=None):
        super().__init__(limits, rules, rated_load, heel_axis, sequence, make_system)
        self.axes = _axes(axes)
        self.name = f"swing u_{''.join(_DIRS[a] for a in self.axes)} ({self.rule_keys})"

    def settings(self):
        return {**super().settings(), "axes": [_DIRS[a] for a in self.axes]}

    def evaluate(self, system, design):
        chk = self.check(design)
        # an equilibrium beyond the stroke is still the equilibrium (its deflection is real)
        bad = [c.name for k, (_, c) in enumerate(chk.cases)
               if not ((chk.converged[k] or chk.statuses[k] == "beyond stroke")
                       and chk.stable[k])]
        if bad:
            raise ValueError(f"{self.name}: no stable equilibrium for {', '.join(bad[:3])} at "
                             f"{_fmt(design)}")
        return float(np.abs(chk.deflections[:, :, self.axes]).max())


def swing_deflection(rules="LR", rated_load=None, *, axes="z", limits=None, heel_axis=None,
                     sequence="roll-pitch", make_system=None) -> SwingDeflection:
    """Objective: the largest static isolator deflection under a rule set's inclinations.

    Every inclination case of ``rules`` (e.g. Lloyd's Register: heel 15 deg static,
    22.5 deg rolling, trim 5 / 7.5 deg, combined) is solved with the full model's statics
    (:func:`hslds.inclination_check`, the consistent full-model statics of PHYSICS.md §2,
    not the paper's reduced Eq. 3-4); the value is the largest ``|deflection|`` along
    ``axes`` of any isolator in any case [the system's length unit].

    Parameters
    ----------
    rules : str, RuleSet or sequence
        Keys of :data:`hslds.analysis.inclination.RULE_SETS` (``"LR"``, ``"DNV"``, ...).
    rated_load : float
        Weight carried at rated load (paper: ``G``, 1 or 10; SI: [N]).
    axes : str or sequence
        Isolator axes that count (default ``"z"``, the HSLDS axis: the lateral springs of
        the paper's raft are linear and fixed, PHYSICS.md §1).
    limits : IsolatorLimits or dict, optional
        Give the limits of the design's :func:`inclination_margin` to share its
        inclination check (one per design instead of two); an equilibrium beyond the
        stroke still counts with its deflection.
    """
    return SwingDeflection(rules, rated_load, axes, heel_axis, sequence, make_system, limits)


class IsolatorUtilisation(_Inclination):
    """Largest utilisation of any isolator limit over the rule cases; see
    :func:`isolator_utilisation`."""

    unit = "1"

    def __init__(self, limits, rules, rated_load, heel_axis, sequence, make_system,
                 margin=False):
        if limits is None:
            raise ValueError("parameter 'limits' is missing: give IsolatorLimits or a dict "
                             "{'deflection': ..., 'force': ...}")
        super().__init__(limits, rules, rated_load, heel_axis, sequence, make_system)
        self.margin = bool(margin)
        self.name = (f"inclination check {self.rule_keys}" if self.margin
                     else f"utilisation ({self.rule_keys})")

    def settings(self):
        return {**super().settings(), "margin": self.margin}

    def evaluate(self, system, design):
        chk = self.check(design)
        per_case = chk.utilisation.max(axis=-1)
        ok = chk.converged & chk.stable
        if self.margin:
            # a case without a stable equilibrium within the stroke fails outright: count it
            # as at least twice the limit, so that it can never look feasible
            per_case = np.where(ok, per_case, np.maximum(np.nan_to_num(per_case, nan=2.0), 2.0))
            return float(per_case.max() - 1.0)
        if not ok.all():
            bad = [c.name for k, (_, c) in enumerate(chk.cases) if not ok[k]]
            raise ValueError(f"{self.name}: no stable equilibrium within the stroke for "
                             f"{', '.join(bad[:3])} at {_fmt(design)}")
        return float(per_case.max())


def isolator_utilisation(limits, rules="LR", rated_load=None, *, heel_axis=None,
                         sequence="roll-pitch", make_system=None) -> IsolatorUtilisation:
    """Objective: the largest utilisation ``|deflection| / allowed`` or ``|force| /
    allowed`` of any isolator in any inclination case of ``rules`` (full-model statics).

    ``limits`` as for :func:`hslds.inclination_check` (IsolatorLimits or a dict). A case
    without a stable equilibrium within the stroke makes the design unevaluable.
    """
    return IsolatorUtilisation(limits, rules, rated_load, heel_axis, sequence, make_system)


def inclination_margin(limits, rules="LR", rated_load=None, *, heel_axis=None,
                       sequence="roll-pitch", make_system=None) -> IsolatorUtilisation:
    """Constraint: the rule set's inclination check passes (``<= 0``).

    The value is ``max utilisation - 1`` over every case, isolator, axis and limit of
    :func:`hslds.inclination_check` (negative: the margin left); a case without a stable
    equilibrium within the stroke counts as utilisation 2 (value >= 1, infeasible). A
    design is feasible exactly when ``inclination_check(...).passed`` (PHYSICS.md §2,
    full-model statics).
    """
    return IsolatorUtilisation(limits, rules, rated_load, heel_axis, sequence, make_system,
                               margin=True)


class Stroke(_Inclination):
    """Static swing deflection plus the dynamic peak deflection over a band; see
    :func:`stroke`."""

    @property
    def unit(self):
        return self._unit("length")

    def __init__(self, band, excitation, points, rules, rated_load, axes, heel_axis, sequence,
                 make_system, method="time", protocols=("rest",), time_options=None):
        super().__init__(None, rules, rated_load, heel_axis, sequence, make_system)
        self.band = _band(band)
        self.omega = _band_grid(self.band, points)
        self.excitation = excitation
        self.axes = _axes(axes)
        if method not in ("time", "linear"):
            raise ValueError(f"parameter 'method' = {method!r}: must be 'time' (the peak "
                             "deflection of the steady-state time integration) or 'linear' "
                             "(the amplitude of the system linearised at rest)")
        self.method = method
        protocols = _protocols(protocols)
        self.time_options = dict(time_options or {})
        if method == "linear" and (protocols != ("rest",) or self.time_options):
            raise ValueError(f"parameter 'protocols' = {protocols!r} or time-integration "
                             "options with method 'linear': they apply to method 'time' only")
        self.protocols = protocols
        self.name = f"stroke u_{''.join(_DIRS[a] for a in self.axes)} ({self.rule_keys})"

    def settings(self):
        return {**super().settings(), "band": list(self.band), "points": int(self.omega.size),
                "excitation": _excitation_identity(self.excitation),
                "axes": [_DIRS[a] for a in self.axes], "method": self.method,
                "protocols": list(self.protocols),
                "time_options": {k: repr(v) for k, v in sorted(self.time_options.items())}}

    def static(self, design: dict) -> np.ndarray:
        """Largest static deflection over the rule cases, per isolator and axis (N, 3)."""
        chk = self.check(design)
        if not np.all(chk.converged & chk.stable):
            raise ValueError(f"{self.name}: a rule case has no stable equilibrium at "
                             f"{_fmt(design)}")
        return np.abs(chk.deflections).max(axis=0)

    def dynamic(self, design: dict) -> np.ndarray:
        """Largest vibration deflection over the band, per isolator and axis (N, 3): the
        peak of the steady state (worst over the protocols), or the linear amplitude."""
        system = self.system(design)
        exc = _excitation(self.excitation, design)
        if self.method == "linear":
            lin = system.linearised()
            Q = lin.frequency_response(exc.amplitude_at(self.omega), self.omega)
            B = system.arrays[0]
            return np.abs(np.einsum("naj,fj->fna", B, Q)).max(axis=0)
        worst = np.zeros((system.n_isolators, 3))
        for protocol in self.protocols:
            _, peak = _time_response(self, system, exc, design, self.omega, protocol,
                                     self.excitation, self.time_options)
            if not np.all(np.isfinite(peak)):  # pragma: no cover - failed points raise
                raise ValueError(f"{self.name}: no peak deflection ({protocol}) at "
                                 f"{_fmt(design)}")
            worst = np.maximum(worst, peak.max(axis=0))
        return worst

    def evaluate(self, system, design):
        total = self.static(design) + self.dynamic(design)
        return float(total[:, self.axes].max())


def stroke(band, *, excitation=None, points: int = 24, rules="LR", rated_load=None,
           axes="z", heel_axis=None, sequence="roll-pitch", method: str = "time",
           protocols=("rest",), make_system=None, **time_options) -> Stroke:
    """Objective: the travel an isolator needs, static swing offset plus vibration.

    Per isolator and axis: the largest static deflection over the inclination cases of
    ``rules`` (full-model statics, :func:`hslds.inclination_check`) plus the largest
    peak deflection of the vibration over the band; the value is the largest sum over
    isolators and ``axes`` [length]. Use ``at_most(stroke(...), allowed)`` as a
    constraint.

    Parameters
    ----------
    band : (low, high)
        The operating band [the system's angular-frequency unit; Omega for paper units].
    excitation : Excitation or callable, optional
        Default the paper's eccentric excitation (Eq. 15).
    points : int
        Uniformly spaced frequencies over the band, ends included.
    rules, rated_load, heel_axis, sequence
        The inclination cases, as :func:`swing_deflection`.
    axes : str or sequence
        Isolator axes that count (default ``"z"``).
    method : {"time", "linear"}
        ``"time"`` (default): the peak isolator deflection of the steady-state time
        integration (``TransmissibilityResult.peak_deflection``, the nonlinear response,
        the engine ``hslds transmissibility`` checks against the ``[limits]``), the
        largest over ``protocols``: ``points`` integrations per protocol and design,
        shared with a :func:`band_transmissibility` of the same band, points, protocols,
        excitation and options (then free). ``"linear"``: the amplitude of the system
        linearised at rest, ``|T_i G_i Q(omega)|``: no integration (about 1 ms per
        design), but away from the linear regime (a QZS raft near its resonance, a jump
        between branches) it misses the nonlinear peak in either direction.
    protocols : str or sequence
        Time integration: the worst case over these starts (``"rest"``, ``"sweep-up"``,
        ``"sweep-down"``, ``"linear"``); ``"rest"`` (default) is what ``hslds
        transmissibility`` runs.
    make_system : callable, optional
    **time_options
        Passed to :func:`hslds.transmissibility` (``tol_db=``, ...).

    Notes
    -----
    The dynamic part is the steady state about the level equilibrium added to the
    largest static offset of the rule cases (PHYSICS.md §2-3); the response about an
    inclined equilibrium, where the HSLDS law's stiffness differs, is not integrated.
    The peak is the largest sampled ``|deflection|`` over the final RMS window (at a
    non-periodic point, that window's).
    """
    from ..paper import eccentric_excitation

    exc = eccentric_excitation() if excitation is None else excitation
    return Stroke(band, exc, points, rules, rated_load, axes, heel_axis, sequence, make_system,
                  method=method, protocols=protocols, time_options=time_options)


class FrequenciesOutside(DesignFunction):
    """Natural frequencies kept out of a band; see :func:`natural_frequencies_outside`."""

    kind = "constraint"

    def __init__(self, band, margin, make_system):
        super().__init__(make_system)
        self.band = _band(band)
        self.margin_fraction = float(margin)
        if not 0 <= self.margin_fraction < 1:
            raise ValueError(f"parameter 'margin' = {margin!r}: must be in [0, 1)")
        self.name = f"modes outside {self.band[0]:g}-{self.band[1]:g}"

    @property
    def unit(self):
        return self._unit("frequency")

    def settings(self):
        return {"band": list(self.band), "margin": self.margin_fraction}

    def evaluate(self, system, design):
        f = np.abs(system.linearised().frequencies)
        lo = self.band[0] * (1 - self.margin_fraction)
        hi = self.band[1] * (1 + self.margin_fraction)
        # how far each mode lies inside the widened band (negative: outside)
        return float(np.max(np.minimum(f - lo, hi - f)))


def natural_frequencies_outside(band, *, margin: float = 0.0,
                                make_system=None) -> FrequenciesOutside:
    """Constraint: no undamped natural frequency (at rest) inside ``band`` (``<= 0``).

    The value is the largest ``min(f - low, high - f)`` over the six modes of the system
    linearised at rest (:meth:`hslds.System.linearised`), with the band widened by the
    fraction ``margin`` on each side: positive when a mode lies inside (by that much),
    negative when every mode is outside [frequency unit].
    """
    return FrequenciesOutside(band, margin, make_system)


# ------------------------------------------------------------------ bounds as constraints
class Bound(DesignFunction):
    """``sign * (f - limit)``: a function turned into a constraint (``<= 0`` feasible)."""

    kind = "constraint"

    def __init__(self, function, limit, sign):
        if not callable(function):
            raise ValueError(f"parameter 'function' = {describe(function)}: must be callable")
        limit = float(limit)
        if not math.isfinite(limit):
            raise ValueError(f"parameter 'limit' = {limit!r}: must be finite")
        self.function, self.limit, self.sign = function, limit, sign
        self.make_system = getattr(function, "make_system", None)
        base = getattr(function, "name", getattr(function, "__name__", "f"))
        self.name = f"{base} {'<=' if sign > 0 else '>='} {limit:g}"
        self.unit = getattr(function, "unit", "")

    def identity(self):
        inner = self.function.identity() if hasattr(self.function, "identity") else \
            {"function": _callable_name(self.function)}
        return {"function": "Bound", "name": self.name, "limit": self.limit,
                "sign": self.sign, "of": inner}

    def __call__(self, **design):
        return self.sign * (float(self.function(**design)) - self.limit)


def at_most(function, limit) -> Bound:
    """Constraint ``function(**design) <= limit`` (value ``f - limit``)."""
    return Bound(function, limit, +1.0)


def at_least(function, limit) -> Bound:
    """Constraint ``function(**design) >= limit`` (value ``limit - f``)."""
    return Bound(function, limit, -1.0)


def named_functions(functions, what: str) -> dict:
    """``{name: callable}`` from a dict or a sequence of callables (names from ``.name``
    or ``__name__``, made unique)."""
    if functions is None:
        return {}
    if isinstance(functions, Mapping):
        out = dict(functions)
    elif callable(functions):
        out = {getattr(functions, "name", getattr(functions, "__name__", what)): functions}
    elif isinstance(functions, Sequence) and not isinstance(functions, str):
        out = {}
        for k, f in enumerate(functions):
            base = getattr(f, "name", getattr(f, "__name__", f"{what} {k + 1}"))
            name, n = base, 2
            while name in out:
                name, n = f"{base} ({n})", n + 1
            out[name] = f
    else:
        raise ValueError(f"parameter '{what}s' = {describe(functions)}: must be a dict of "
                         "name -> callable or a sequence of callables")
    for k, f in out.items():
        if not isinstance(k, str) or not k:
            raise ValueError(f"{what} name {k!r}: must be a non-empty string")
        if not callable(f):
            raise ValueError(f"{what} {k!r} = {describe(f)}: must be callable f(**design)")
    return out


def function_identity(f) -> dict:
    """What identifies a function for a state file."""
    if hasattr(f, "identity") and callable(f.identity):
        return f.identity()
    return {"function": _callable_name(f)}
