"""What a study computes for a batch of designs: the evaluators.

Two levels, so that another analysis (harmonic balance) or another question (the
objectives of a design optimisation) plugs into the same chunked, stored, local-or-Dask
machinery (:func:`hslds.study.evaluate`):

*Design evaluators* map a list of designs (dicts of parameters) to arrays with the designs
on the leading axis. They declare their outputs (:class:`Output`), the coordinates of
their extra dimensions, the cost of a design in points (for the chunk size) and an
identity (a JSON-able dict: a store made by a different identity is refused).

- :class:`FrequencyResponse`: ``make_system(**design)`` and the excitation, then a
  *response method* over the frequency grid; what :func:`hslds.parameter_study` runs.
- :class:`Functions`: named callables ``f(**design) -> float``; the objectives and
  constraints of a design optimisation (issue 14).

*Response methods* map ``(systems, excitations, omega)`` to per-point arrays:

- :class:`TimeIntegration`: steady-state time integration, one call of the batched
  engine per block (``transmissibility_many``), bit for bit what
  :func:`hslds.transmissibility` returns for each system.
- harmonic balance: a class with the same three methods (``identity``, ``outputs``,
  ``evaluate``) calling ``hslds.harmonic_balance`` per system; see docs/study.md.
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from .._validation import check_frequencies, describe
from ..model import Excitation, System
from ..results import STATUS

__all__ = ["Output", "TimeIntegration", "FrequencyResponse", "Functions", "STATUS_CODES",
           "STUDY_MULTISTABILITY", "multistability_starts", "system_digest",
           "excitation_digest", "shared_system"]

#: status codes stored per point: index into this tuple (the result contract's
#: vocabulary, in its order); every store also records the names it was written with
STATUS_CODES = tuple(STATUS)
NOT_RUN = STATUS_CODES.index("not run")
FAILED = STATUS_CODES.index("failed")
DIRECTIONS = ("x", "y", "z")


@dataclass(frozen=True)
class Output:
    """One output of an evaluator: its dimensions after the design dimensions.

    ``fill`` marks "not computed" (NaN, or the code of "not run" for statuses).
    """

    dims: tuple
    dtype: str
    fill: object
    attrs: dict = field(default_factory=dict)


def _digest_bytes(*arrays) -> bytes:
    h = hashlib.blake2b(digest_size=8)
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.digest()


def system_digest(system: System) -> int:
    """A 64-bit fingerprint of everything the solvers read from a System (mass matrix,
    kinematics, force laws, damping): equal systems, equal digests."""
    B, T, kind, params, damp = system.arrays
    return int.from_bytes(_digest_bytes(system.mass_matrix, B, T, kind, params, damp), "little")


def excitation_digest(excitation: Excitation) -> int:
    """A 64-bit fingerprint of an excitation (complex amplitude, frequency power)."""
    return int.from_bytes(_digest_bytes(excitation.amplitude,
                                        np.array([excitation.frequency_power])), "little")


# ---------------------------------------------------------------------- time integration
#: the multistability modes a study takes (the engine's, less "auto": every design of a
#: study runs the same way, so its cost per point is known before it starts)
STUDY_MULTISTABILITY = ("off", "protocols", "perturbed")


def multistability_starts(protocol: str, mode: str) -> tuple:
    """Names of the starts each point is run from, the asked protocol first, in the order
    of :attr:`hslds.analysis.forced_response.Multistability.starts` (checked against
    every result)."""
    from ..results import PROTOCOLS

    if mode == "off":
        return (protocol,)
    starts = [protocol] + [p for p in ("rest", "sweep-up", "sweep-down") if p != protocol]
    if mode == "perturbed":
        if protocol != "linear":
            starts.append("linear")
        starts += ["left neighbour", "right neighbour"]
    assert all(s in PROTOCOLS or s.endswith("neighbour") for s in starts)
    return tuple(starts)


class TimeIntegration:
    """Steady-state time integration (:func:`hslds.transmissibility`) as a study's analysis.

    A block of designs is one call of the batched engine
    (:func:`hslds.analysis.forced_response.transmissibility_many`): every point of every
    design (and of every multistability start) in one compiled run, the set-up of each
    distinct System done once.

    Parameters
    ----------
    protocol : str
        One of ``"rest"``, ``"linear"``, ``"sweep-up"``, ``"sweep-down"``
        (:data:`hslds.results.PROTOCOLS`): how each point starts; ``T_db`` and the
        per-point evidence are this protocol's.
    solver : TimeIntegrator, optional
        Default :class:`hslds.solvers.timeint.DormandPrince853`.
    settings : SteadyStateSettings, optional
        ``**options`` override single fields (``tol_db=``, ``samples_per_period=``, ...).
    multistability : {"off", "protocols", "perturbed"}
        The engine's evidence of coexisting steady states
        (:data:`hslds.analysis.forced_response.MULTISTABILITY_MODES`). ``"off"``
        (default): one integration per point. ``"protocols"``: every point also from rest
        and along both sweeps (3 integrations per point, 4 for ``protocol="linear"``);
        ``"perturbed"`` 6. Adds the dimension ``start`` and ``T_db_start``,
        ``spread_db_start``, ``periodic_start``, ``multistable``, ``n_states``,
        ``T_db_worst``, ``T_db_best``. The engine's own default ``"auto"`` is refused
        here: it would triple a study's cost without saying so.

    Notes
    -----
    Paper Eq. (11)-(13); each point's result is that of ``hslds.transmissibility(system,
    excitation, omega, protocol, solver, settings=settings, multistability=mode)``, bit
    for bit (PHYSICS.md §3 for the steady-state evidence).
    """

    name = "time integration"

    def __init__(self, protocol="rest", solver=None, settings=None, *, multistability="off",
                 **options):
        from ..analysis.forced_response import settings_with
        from ..solvers.timeint import PROTOCOLS, TimeIntegrator, default_solver

        if not isinstance(protocol, str):
            raise ValueError(
                f"parameter 'protocol' = {protocol!r}: must be one of {tuple(PROTOCOLS)}; to "
                "run every point under several protocols use multistability='protocols' "
                "(T_db_start holds each protocol's T, T_db_worst the worst case)")
        if protocol not in PROTOCOLS:
            raise ValueError(f"parameter 'protocol' = {protocol!r}: must be one of "
                             f"{tuple(PROTOCOLS)}")
        if multistability not in STUDY_MULTISTABILITY:
            hint = (": a study runs every design the same way; choose 'off' (1 integration "
                    "per point) or 'protocols' (3: from rest and along both sweeps)"
                    if multistability == "auto" else "")
            raise ValueError(f"parameter 'multistability' = {multistability!r}: must be one "
                             f"of {STUDY_MULTISTABILITY}{hint}")
        solver = default_solver() if solver is None else solver
        if not isinstance(solver, TimeIntegrator):
            raise ValueError(f"parameter 'solver' = {solver!r}: must be DormandPrince853, "
                             "DormandPrince, Tsit5, RK4 or ScipyReference")
        settings = settings_with(settings, options)
        self.protocol = protocol
        self.multistability = multistability
        self.starts = multistability_starts(protocol, multistability)
        self.solver = solver
        self.settings = settings

    # ------------------------------------------------------------------ declaration
    @property
    def integrations_per_point(self) -> int:
        """Time integrations per frequency point (1, or the multistability starts)."""
        return len(self.starts)

    def identity(self) -> dict:
        from ..analysis.forced_response import MULTISTABILITY_DB

        out = {"method": self.name, "protocol": self.protocol,
               "multistability": self.multistability,
               "solver": {k: v for k, v in self.solver.describe().items()},
               "settings": {f.name: getattr(self.settings, f.name)
                            for f in fields(self.settings)}}
        if self.multistability != "off":
            out["multistability_db"] = MULTISTABILITY_DB
        return out

    def coords(self, omega) -> dict:
        c = {"omega": np.asarray(omega, dtype=float), "direction": np.array(DIRECTIONS)}
        if self.multistability != "off":
            c["start"] = np.array(self.starts)
        return c

    def points_per_system(self, omega) -> int:
        return int(np.size(omega))

    def outputs(self) -> dict:
        pt = ("omega",)
        out = {
            "T_db": Output((*pt, "direction"), "float64", np.nan,
                           {"units": "dB", "long_name": "force transmissibility (Eq. 12-13)"}),
            "spread_db": Output((*pt, "direction"), "float64", np.nan,
                                {"units": "dB",
                                 "long_name": "spread of T between RMS windows"}),
            "status": Output(pt, "uint8", NOT_RUN, {"long_name": "status of the point"}),
            "converged": Output(pt, "bool", False,
                                {"long_name": "periodic steady state reached"}),
            "periodic": Output(pt, "bool", False,
                               {"long_name": "stroboscopic map closes"}),
            "period": Output(pt, "int16", -1, {"long_name": "k of a period-k response "
                                               "(0: none found)"}),
            "aliasing_db": Output(pt, "float64", np.nan,
                                  {"units": "dB", "long_name": "T from even against odd "
                                   "samples of the final window"}),
            "transient_time": Output(pt, "float64", np.nan,
                                     {"units": "time", "long_name": "transient integrated "
                                      "before the first window"}),
            "window_time": Output(pt, "float64", np.nan,
                                  {"units": "time", "long_name": "RMS window length"}),
            "n_windows": Output(pt, "int16", -1, {"long_name": "RMS windows integrated"}),
            "steps": Output(pt, "int64", -1, {"long_name": "accepted integration steps"}),
            "rhs_evaluations": Output(pt, "int64", -1,
                                      {"long_name": "right-hand-side evaluations"}),
            "decay_rate": Output((), "float64", np.nan,
                                 {"units": "1/time", "long_name": "slowest decay rate of "
                                  "the system linearised at rest"}),
        }
        if self.multistability != "off":
            from ..analysis.forced_response import MULTISTABILITY_DB

            st = ("start", "omega")
            out.update({
                "T_db_start": Output((*st, "direction"), "float64", np.nan,
                                     {"units": "dB", "long_name": "T from each start"}),
                "spread_db_start": Output((*st, "direction"), "float64", np.nan,
                                          {"units": "dB", "long_name": "spread of T between "
                                           "RMS windows, each start"}),
                "periodic_start": Output(st, "bool", False,
                                         {"long_name": "periodic steady state, each start"}),
                "multistable": Output(pt, "bool", False,
                                      {"long_name": "another start reaches another steady "
                                       f"state (T differ > {MULTISTABILITY_DB} dB)"}),
                "n_states": Output(pt, "int8", -1,
                                   {"long_name": "distinct steady states found"}),
                "T_db_worst": Output((*pt, "direction"), "float64", np.nan,
                                     {"units": "dB", "long_name": "largest T over the "
                                      "starts"}),
                "T_db_best": Output((*pt, "direction"), "float64", np.nan,
                                    {"units": "dB", "long_name": "smallest T over the "
                                     "starts"}),
            })
        return out

    # ------------------------------------------------------------------ evaluation
    def run(self, systems, excitations, omega) -> list:
        """The engine on these systems: one :class:`TransmissibilityResult` each."""
        from ..analysis.forced_response import transmissibility_many

        return transmissibility_many(systems, excitations, omega, self.protocol, self.solver,
                                     settings=self.settings,
                                     multistability=self.multistability)

    def evaluate(self, systems, excitations, omega) -> dict:
        """Per-point arrays for each system, leading axis = systems (``None``: a design
        that could not be built, its points "failed")."""
        n = len(systems)
        spec = self.outputs()
        F, S = int(np.size(omega)), len(self.starts)
        sizes = {"omega": F, "direction": 3, "start": S}
        out = {k: np.full((n, *(sizes[d] for d in o.dims)), o.fill, dtype=o.dtype)
               for k, o in spec.items()}
        built = [i for i, s in enumerate(systems) if s is not None]
        out["status"][[i for i in range(n) if systems[i] is None]] = FAILED
        if not built:
            return out
        results = self.run([systems[i] for i in built], [excitations[i] for i in built],
                           omega)
        rows = np.array(built)

        def put(key, values):
            out[key][rows] = np.stack(values)

        put("T_db", [r.db for r in results])
        put("spread_db", [r.spread_db for r in results])
        put("status", [[STATUS_CODES.index(s) for s in r.statuses] for r in results])
        put("converged", [r.converged for r in results])
        put("periodic", [r.periodic for r in results])
        put("period", [r.period for r in results])
        put("aliasing_db", [r.aliasing_db for r in results])
        put("transient_time", [r.transient_time for r in results])
        put("window_time", [r.window_time for r in results])
        put("n_windows", [r.n_windows for r in results])
        put("steps", [r.steps for r in results])
        put("rhs_evaluations", [r.nfev for r in results])
        put("decay_rate", [r.run.decay.rate for r in results])
        if self.multistability != "off":
            ms = [r.multistability for r in results]
            for m in ms:
                if m is None or tuple(m.starts) != self.starts:
                    raise RuntimeError(f"the engine ran the starts "
                                       f"{None if m is None else m.starts}, the study "
                                       f"expected {self.starts}")
            put("T_db_start", [m.db for m in ms])
            put("spread_db_start", [m.spread_db for m in ms])
            put("periodic_start", [m.periodic for m in ms])
            put("multistable", [m.multistable for m in ms])
            put("n_states", [m.n_states for m in ms])
            put("T_db_worst", [m.db_max for m in ms])
            put("T_db_best", [m.db_min for m in ms])
        return out


# ------------------------------------------------------------------- design evaluators
def _callable_name(f) -> str:
    mod = getattr(f, "__module__", None) or type(f).__module__
    name = getattr(f, "__qualname__", None) or type(f).__qualname__
    return f"{mod}.{name}"


class FrequencyResponse:
    """Design evaluator: build each design's System and excitation, run a response method.

    Parameters
    ----------
    make_system : callable
        ``make_system(**design) -> hslds.System``; must be picklable for Dask (functions,
        lambdas and closures are, through cloudpickle).
    excitation : hslds.Excitation or callable
        The excitation, or ``excitation(**design) -> Excitation`` when it depends on the
        parameters.
    omega : array_like (F,)
        Excitation frequencies [rad/time unit], > 0.
    method : response method, optional
        Default :class:`TimeIntegration` (``protocol="rest"``).
    """

    def __init__(self, make_system: Callable, excitation, omega, method=None):
        if not callable(make_system):
            raise ValueError(f"parameter 'make_system' = {describe(make_system)}: must be a "
                             "callable make_system(**params) -> hslds.System")
        if not (isinstance(excitation, Excitation) or callable(excitation)):
            raise ValueError(f"parameter 'excitation' = {describe(excitation)}: must be a "
                             "hslds.Excitation or a callable excitation(**params)")
        self.make_system = make_system
        self.excitation = excitation
        self.omega = check_frequencies(omega)
        self.method = TimeIntegration() if method is None else method
        for attr in ("identity", "outputs", "evaluate", "coords"):
            if not callable(getattr(self.method, attr, None)):
                raise ValueError(f"parameter 'method' = {describe(self.method)}: a response "
                                 f"method needs identity(), outputs(), coords(omega) and "
                                 "evaluate(systems, excitations, omega)")

    # ------------------------------------------------------------------ declaration
    @property
    def points_per_design(self) -> int:
        f = getattr(self.method, "points_per_system", None)
        return int(f(self.omega)) if f else self.omega.size

    @property
    def integrations_per_point(self) -> int:
        """The method's cost of a point in time integrations (its multistability starts)."""
        return int(getattr(self.method, "integrations_per_point", 1))

    def coords(self) -> dict:
        return self.method.coords(self.omega)

    def outputs(self) -> dict:
        out = dict(self.method.outputs())
        out["system_digest"] = Output((), "uint64", 0, {"long_name": "64-bit fingerprint of "
                                                        "the design's System"})
        return out

    def build(self, design: dict):
        """The System and Excitation of one design (ValueError if it cannot be built)."""
        system = self.make_system(**design)
        if not isinstance(system, System):
            raise ValueError(f"make_system({_fmt_design(design)}) returned "
                             f"{describe(system)}: must return a hslds.System")
        exc = self.excitation(**design) if callable(self.excitation) else self.excitation
        if not isinstance(exc, Excitation):
            raise ValueError(f"excitation({_fmt_design(design)}) returned {describe(exc)}: "
                             "must return a hslds.Excitation")
        return system, exc

    def probe(self, design: dict) -> dict:
        """Identity entries from one design: the digests of its System and excitation."""
        system, exc = self.build(design)
        return {"system": f"{system_digest(system):016x}",
                "excitation": f"{excitation_digest(exc):016x}"}

    def identity(self) -> dict:
        exc = (self.excitation_identity() if isinstance(self.excitation, Excitation)
               else {"callable": True})
        return {"evaluator": "frequency response", "omega": self.omega.tolist(),
                "excitation": exc, "method": self.method.identity()}

    def excitation_identity(self) -> dict:
        e = self.excitation
        return {"amplitude_real": e.amplitude.real.tolist(),
                "amplitude_imag": e.amplitude.imag.tolist(),
                "frequency_power": float(e.frequency_power)}

    def provenance(self) -> dict:
        return {"make_system": _callable_name(self.make_system),
                "excitation": (repr(self.excitation) if isinstance(self.excitation, Excitation)
                               else _callable_name(self.excitation)),
                "method": getattr(self.method, "name", type(self.method).__name__)}

    # ------------------------------------------------------------------ evaluation
    def __call__(self, designs: list) -> tuple[dict, list]:
        """Arrays for ``designs`` (leading axis) and the messages of designs that failed.

        Designs whose Systems are equal (same fingerprint and arrays: a study over the
        excitation, say) share one System object, so that the engine's set-up of a
        System (linearisation, decay rate, lowering, cached on the object) runs once
        for all of them (:func:`shared_system`).
        """
        systems, excitations, errors, digests = [], [], [], []
        for d in designs:
            try:
                s, e = self.build(d)
            except ValueError as exc:  # a design outside the model's range: its points fail
                s, e = None, None
                errors.append(f"design {_fmt_design(d)}: {exc}")
            digest = 0 if s is None else system_digest(s)
            systems.append(None if s is None else shared_system(s, digest))
            excitations.append(e)
            digests.append(digest)
        out = self.method.evaluate(systems, excitations, self.omega)
        out["system_digest"] = np.array(digests, dtype=np.uint64)
        return out, errors


#: Systems built in this process by the latest designs, by fingerprint (least recently
#: used dropped first); a System with its engine set-up is a few tens of kB
SYSTEM_CACHE_SIZE = 256
_SYSTEMS: OrderedDict = OrderedDict()


def _same_system(a: System, b: System) -> bool:
    """Everything the engine reads of a System (and its labels) equal, exactly."""
    if a is b:
        return True
    if a.units != b.units or a.axes != b.axes:
        return False
    pairs = [(a.mass_matrix, b.mass_matrix), (a.damping_matrix, b.damping_matrix),
             *zip(a.arrays, b.arrays, strict=True)]
    return all(x.shape == y.shape and np.array_equal(x, y) for x, y in pairs)


def shared_system(system: System, digest: int | None = None) -> System:
    """An equal System built earlier in this process, or ``system`` (then remembered).

    Equal means the same fingerprint (:func:`system_digest`) and the same arrays, exactly:
    the engine gives the two the same bits, and its set-up (``design_of``: linearisation,
    decay rate, lowered arrays) is cached on the System object, so a shared System is
    set up once.
    """
    digest = system_digest(system) if digest is None else digest
    old = _SYSTEMS.get(digest)
    if old is not None and _same_system(old, system):
        _SYSTEMS.move_to_end(digest)
        return old
    _SYSTEMS[digest] = system
    _SYSTEMS.move_to_end(digest)
    while len(_SYSTEMS) > SYSTEM_CACHE_SIZE:
        _SYSTEMS.popitem(last=False)
    return system


def _fmt_design(design: dict) -> str:
    return ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                     for k, v in design.items())


class Functions:
    """Design evaluator: named scalar functions of the design, ``f(**design) -> float``.

    The objectives and constraints of a design optimisation evaluated through the same
    chunked local / Dask machinery as a parameter study (``hslds.study.evaluate``).

    Parameters
    ----------
    functions : mapping of name -> callable
        Each called as ``f(**design)``; must return a real number (NaN is refused with a
        message naming the function and the design; raise ValueError for an infeasible
        design, whose outputs become NaN and whose message is reported).
    identity : dict, optional
        What identifies these functions for a store (default: their qualified names).
    """

    points_per_design = 1

    def __init__(self, functions: Mapping, *, identity: dict | None = None):
        if not isinstance(functions, Mapping) or not functions:
            raise ValueError(f"parameter 'functions' = {describe(functions)}: must be a "
                             "non-empty dict of name -> callable")
        for k, f in functions.items():
            if not callable(f):
                raise ValueError(f"parameter 'functions[{k!r}]' = {describe(f)}: must be "
                                 "callable")
        self.functions = dict(functions)
        self._identity = identity

    def coords(self) -> dict:
        return {}

    def outputs(self) -> dict:
        return {k: Output((), "float64", np.nan, {"long_name": _callable_name(f)})
                for k, f in self.functions.items()}

    def identity(self) -> dict:
        return {"evaluator": "functions",
                "functions": self._identity or {k: _callable_name(f)
                                                for k, f in self.functions.items()}}

    def provenance(self) -> dict:
        return {k: _callable_name(f) for k, f in self.functions.items()}

    def probe(self, design: dict) -> dict:
        return {}

    def __call__(self, designs: list) -> tuple[dict, list]:
        out = {k: np.full(len(designs), np.nan) for k in self.functions}
        errors = []
        for i, d in enumerate(designs):
            for k, f in self.functions.items():
                try:
                    v = float(f(**d))
                except ValueError as exc:
                    errors.append(f"{k}({_fmt_design(d)}): {exc}")
                    continue
                if not math.isfinite(v):
                    raise ValueError(f"function {k!r} returned {v} at design "
                                     f"{_fmt_design(d)}: must be finite (raise ValueError "
                                     "for a design it cannot evaluate)")
                out[k][i] = v
        return out, errors
