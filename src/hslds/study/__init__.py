"""Parameter studies: transmissibility maps over designs, chunked, resumable, local or Dask.

Layer 3 (an analysis): depends on the model, the solvers and the other analyses only.

:func:`parameter_study` is the entry point (also ``hslds.parameter_study``); the pieces:

``designs``     :class:`Grid` (cartesian product), :class:`Samples`, :func:`sobol`,
                :func:`latin_hypercube`
``evaluators``  what is computed per block of designs: :class:`FrequencyResponse` with a
                response method (:class:`TimeIntegration`, harmonic balance later), or
                :class:`Functions` (objectives of an optimisation)
``store``       memory or a Zarr store, block by block, with completion markers
``run``         :func:`evaluate`: the blocks, locally or on Dask
``result``      :class:`StudyResult` (the result contract) and the maps
"""

from __future__ import annotations

from .designs import Grid, Samples, as_design_space, latin_hypercube, sobol
from .evaluators import (
    STATUS_CODES,
    FrequencyResponse,
    Functions,
    Output,
    TimeIntegration,
    excitation_digest,
    multistability_starts,
    shared_system,
    system_digest,
)
from .result import QUANTITIES, StudyResult, reduce_transmissibility
from .run import DEFAULT_POINTS_PER_BLOCK, evaluate

__all__ = [
    "parameter_study", "open_study", "evaluate",
    "Grid", "Samples", "sobol", "latin_hypercube", "as_design_space",
    "FrequencyResponse", "TimeIntegration", "Functions", "Output", "STATUS_CODES",
    "system_digest", "excitation_digest", "shared_system", "multistability_starts",
    "StudyResult", "reduce_transmissibility", "QUANTITIES", "DEFAULT_POINTS_PER_BLOCK",
]


def parameter_study(make_system, params, excitation, omega, *, protocol="rest",
                    multistability="off", store=None, scheduler=None, chunk=None,
                    progress=True, solver=None, settings=None, method=None, attrs=None,
                    **options) -> StudyResult:
    """Force transmissibility over a grid or a table of designs crossed with frequencies.

    Parameters
    ----------
    make_system : callable
        ``make_system(**design) -> hslds.System``, e.g.
        ``lambda l_hat, H_z: standard_system(l_hat, H_z)``. For Dask it must be
        picklable (module functions, lambdas and closures are, via cloudpickle).
    params : dict of array_like, Samples or pandas.DataFrame
        A dict is a grid: the cartesian product, one dimension per parameter in the
        order given. A table of samples (:func:`sobol`, :func:`latin_hypercube`,
        :class:`Samples`) has the dimension ``sample``.
    excitation : hslds.Excitation or callable
        Or ``excitation(**design) -> Excitation`` when the excitation depends on the
        parameters (amplitude, point of application).
    omega : array_like (F,)
        Excitation frequencies [rad/time unit], > 0.
    protocol : str
        ``"rest"`` (default), ``"linear"``, ``"sweep-up"``, ``"sweep-down"``: how each
        point starts (:data:`hslds.results.PROTOCOLS`).
    multistability : {"off", "protocols", "perturbed"}
        The engine's evidence of coexisting steady states, at a stated cost per point:
        ``"off"`` (default) one time integration per point; ``"protocols"`` every point
        also from rest and along both sweeps (3 integrations per point, 4 with
        ``protocol="linear"``); ``"perturbed"`` also from the linear steady state and
        both neighbours' final states (6). Adds the dimension ``start`` and
        ``T_db_start``, ``spread_db_start``, ``periodic_start``, ``multistable``,
        ``n_states``, ``T_db_worst``, ``T_db_best``. (``hslds.transmissibility``
        defaults to ``"auto"``, which is ``"protocols"`` for a nonlinear system; a study
        asks for it explicitly, so that it never triples its cost unannounced.)
    store : path, optional
        A Zarr store (directory) written block by block. The same call with the same
        store resumes (only blocks without a completion marker are computed); a store
        made by a different study is refused, the difference named.
    scheduler : None, "local", str or dask.distributed.Client
        ``None``: this process, the compiled engine on all cores (no Dask). ``"local"``:
        a Dask LocalCluster (one single-threaded worker process per core), closed
        afterwards. An address (``"tcp://host:8786"``) or a Client: that cluster.
    chunk : int or dict, optional
        Points per block (rounded to whole designs; a block holds every frequency of its
        designs), or designs per block per parameter (``{"l_hat": 1, "H_z": 10}``).
        Default: :data:`DEFAULT_POINTS_PER_BLOCK` time integrations (divided by the
        multistability starts), and on Dask small enough that every worker gets
        several blocks. A block is the unit of work, of storage and of resumption;
        memory is bounded by it.
    progress : bool or callable
        A progress bar with ETA (tqdm), or ``progress(n_done, n_total)`` after each block.
    solver, settings, **options
        The time integration: :class:`hslds.solvers.timeint.DormandPrince853` (default),
        ``DormandPrince``, ``Tsit5``, ``RK4`` or ``ScipyReference``; :class:`SteadyStateSettings` and single fields
        (``tol_db=``, ``samples_per_period=``, ...), as for :func:`hslds.transmissibility`.
    method : response method, optional
        Another analysis instead of time integration (an object with ``identity()``,
        ``outputs()``, ``coords(omega)``, ``evaluate(systems, excitations, omega)``);
        ``protocol``, ``multistability``, ``solver``, ``settings`` and ``options`` must
        then be left out.
    attrs : dict, optional
        Provenance attributes for the Dataset and the store (a title, the study file).

    Returns
    -------
    StudyResult
        ``.data`` is the :class:`xarray.Dataset`: ``T_db`` with dims (the parameter
        names, or ``sample``), ``omega``, ``direction``; per-point evidence (status,
        converged, periodic, period, spread_db, aliasing_db, transient and window,
        counters); provenance in the attributes.

    Raises
    ------
    ValueError
        Bad input, before any integration (the first and last designs are built and
        checked first).
    hslds.results.Interrupted
        On Ctrl-C: ``.partial`` holds the completed blocks (which are also in the store).

    Notes
    -----
    Each block of designs is one call of the batched engine
    (:func:`hslds.analysis.forced_response.transmissibility_many`). Each point equals
    ``hslds.transmissibility(make_system(**design), excitation, omega, protocol, solver,
    settings=settings, multistability=multistability)`` bit for bit, whatever the
    scheduler and the blocks (PHYSICS.md §3 for the steady-state evidence; paper Eq. 12-13
    for T).
    """
    if method is None:
        method = TimeIntegration(protocol, solver, settings, multistability=multistability,
                                 **options)
    elif (protocol != "rest" or multistability != "off" or solver is not None
          or settings is not None or options):
        raise ValueError("parameter 'method' given together with protocol, multistability, "
                         "solver, settings or time-integration options: configure the "
                         "method object instead")
    evaluator = FrequencyResponse(make_system, excitation, omega, method)
    return evaluate(evaluator, params, store=store, scheduler=scheduler, chunk=chunk,
                    progress=progress, attrs=attrs)


def open_study(store) -> StudyResult:
    """The study in a Zarr store (complete or not) as a :class:`StudyResult`, lazily loaded."""
    import os

    from .store import IDENTITY_ATTR, open_store_dataset

    if not os.path.isdir(os.fspath(store)):
        raise ValueError(f"parameter 'store' = {os.fspath(store)!r}: no such study store")
    ds = open_store_dataset(store)
    if IDENTITY_ATTR not in ds.attrs:
        raise ValueError(f"parameter 'store' = {os.fspath(store)!r}: not a hslds study store")
    import json

    last = json.loads(ds.attrs.get("hslds_study_last_run", "{}"))
    return StudyResult(ds, stats=last, store=store)
