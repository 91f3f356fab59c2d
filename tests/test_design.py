"""Design optimisation (issue 14): fronts checked against closed forms, grids and the rules.

Cheap objectives only (the linear onset, exact statics, the linear band transmissibility):
the expensive nonlinear front is in docs/design.md and examples/optimize_paper_raft.toml.
"""

import itertools
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import hslds
from hslds.analysis.inclination import inclination_check
from hslds.design import (
    ConfigTemplate,
    DesignFunction,
    Integer,
    band_transmissibility,
    evaluate_population,
    inclination_margin,
    natural_frequencies_outside,
    non_dominated,
    onset_frequency,
    optimize_design,
    swing_deflection,
)
from hslds.model.laws import hslds_coefficients
from hslds.paper import standard_system
from hslds.results import Interrupted
from hslds.solvers.statics import static_equilibrium

# ------------------------------------------------------------------ closed-form problem
#: vertical load (paper units, 8 k_z l_c) of the one-variable problem: small enough that
#: the exact static deflection falls monotonically as l_hat rises (u^2 < 2 l^2 / (3 - l^2)
#: along the whole range), so the front is the whole curve l_hat in [0.7, 1]
LOAD = 0.1
L_BOUNDS = (0.7, 1.0)


class VerticalDeflection(DesignFunction):
    """|z| of the full 6-DOF raft's static equilibrium under a vertical load (numerical
    statics: the trust-region solver of hslds.static_equilibrium)."""

    name = "u_z"
    unit = "l_c"

    def __init__(self, load):
        super().__init__()
        self.load = load

    def settings(self):
        return {"load": self.load}

    def evaluate(self, system, design):
        sol = static_equilibrium(system, [0.0, 0.0, -self.load, 0.0, 0.0, 0.0])
        assert sol.converged
        return abs(float(sol.q[2]))


def closed_form(l_hat):
    """(linear onset, static deflection) of the paper raft under LOAD, in closed form.

    Onset: sqrt(2 k_lz) (PHYSICS.md §3: |k + i w c| = |k - w^2 + i w c| at w^2 = 2k).
    Deflection: the real root of k_lz u + k_nz u^3 = LOAD (PHYSICS.md §2, full model,
    load share 1: the eight isolators' stiffness sums to 1 in paper units), by Cardano.
    """
    k1, k3 = hslds_coefficients(l_hat)
    onset = math.sqrt(2.0 * k1)
    if k3 == 0.0:
        return onset, LOAD / k1
    p, q = k1 / k3, -LOAD / k3
    d = math.sqrt(q * q / 4 + p**3 / 27)
    u = np.cbrt(-q / 2 + d) + np.cbrt(-q / 2 - d)
    return onset, float(u)


@pytest.fixture(scope="module")
def one_variable_front():
    objs = {"onset": onset_frequency(), "u_z": VerticalDeflection(LOAD)}
    return optimize_design({"l_hat": L_BOUNDS}, objs, seed=2, budget=240, population=24,
                           references=None)


def test_one_variable_front_matches_the_closed_form(one_variable_front):
    res = one_variable_front
    assert res.success and res.status == "completed"
    assert len(res.designs) >= 100  # monotone trade-off: every design is on the front
    l_vals = np.array([d["l_hat"] for d in res.designs])
    exact = np.array([closed_form(v) for v in l_vals])
    # each objective value against its closed form: the onset by root finding on the full
    # 6-DOF linear FRF (round-off), the deflection by the numerical statics (rtol 1e-12)
    np.testing.assert_allclose(res.objectives[:, 0], exact[:, 0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res.objectives[:, 1], exact[:, 1], rtol=1e-9)
    # the front recovers the closed-form curve: every point of a dense sampling of the
    # exact front lies within 3 % (objectives scaled to [0, 1]) of a front point, 0.5 % on
    # average (the inverted generational distance), and the front reaches both ends of
    # the box to 0.005 in l_hat
    curve = np.array([closed_form(v) for v in np.linspace(*L_BOUNDS, 2001)])
    lo, hi = curve.min(axis=0), curve.max(axis=0)
    scaled_front = (res.objectives - lo) / (hi - lo)
    scaled_curve = (curve - lo) / (hi - lo)
    dist = np.min(np.linalg.norm(scaled_curve[:, None, :] - scaled_front[None], axis=2),
                  axis=1)
    assert dist.max() < 0.03 and dist.mean() < 0.005, (dist.max(), dist.mean())
    assert l_vals.min() - L_BOUNDS[0] < 0.005 and L_BOUNDS[1] - l_vals.max() < 0.005
    # the exact front is a trade-off: onset rises and deflection falls with l_hat
    o = np.argsort(l_vals)
    assert np.all(np.diff(res.objectives[o, 0]) > 0) and np.all(np.diff(res.objectives[o, 1]) < 0)


def test_same_seed_same_run_and_other_seed_other_run():
    objs = {"onset": onset_frequency(), "T": band_transmissibility((1.25, 2.5), method="linear",
                                                                    points=8)}
    var = {"l_hat": (0.7, 1.0), "H_z": (0.0, 1.5)}
    a = optimize_design(var, objs, seed=5, budget=48, population=12, references=None)
    b = optimize_design(var, objs, seed=5, budget=48, population=12, references=None)
    c = optimize_design(var, objs, seed=6, budget=48, population=12, references=None)
    assert a.evaluated["designs"] == b.evaluated["designs"]
    np.testing.assert_array_equal(a.evaluated["objectives"], b.evaluated["objectives"])
    assert a.evaluated["designs"] != c.evaluated["designs"]


def test_scheduler_does_not_change_the_answer():
    # time integration in this process first (its OpenMP threads must not be forked)
    objs = {"T": band_transmissibility((1.25, 2.5), directions="z", points=16),
            "u_z": VerticalDeflection(LOAD)}
    var = {"l_hat": L_BOUNDS}
    objs["T"](l_hat=0.85)  # the engine's OpenMP threads start in this process
    b = optimize_design(var, objs, seed=1, budget=24, population=12, references=None,
                        scheduler=2)
    a = optimize_design(var, objs, seed=1, budget=24, population=12, references=None)
    assert a.evaluated["designs"] == b.evaluated["designs"]
    np.testing.assert_array_equal(a.evaluated["objectives"], b.evaluated["objectives"])


class _Interrupting:
    """Raises KeyboardInterrupt at its n-th call (a Ctrl-C mid-generation)."""

    name = "onset"

    def __init__(self, n):
        self.inner = onset_frequency()
        self.calls = 0
        self.n = n

    def identity(self):
        return self.inner.identity()

    def __call__(self, **design):
        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return self.inner(**design)


def test_resume_continues_and_equals_an_uninterrupted_run(tmp_path):
    var = {"l_hat": (0.7, 1.0), "H_z": (0.0, 1.5)}
    T = band_transmissibility((1.25, 2.5), method="linear", points=8)
    full = optimize_design(var, {"onset": onset_frequency(), "T": T}, seed=4, budget=60,
                           population=12, references=None)
    state = tmp_path / "state.json"
    # a finished shorter run, then the same call with a larger budget extends it
    short = optimize_design(var, {"onset": onset_frequency(), "T": T}, seed=4, budget=24,
                            population=12, references=None, state=state)
    assert short.n_evaluations == 24
    # interrupted in the middle of the fourth generation (call 12 * 1 + 6 after resuming)
    flaky = _Interrupting(18)
    with pytest.raises(Interrupted) as exc:
        optimize_design(var, {"onset": flaky, "T": T}, seed=4, budget=60, population=12,
                        references=None, state=state)
    partial = exc.value.partial
    assert partial.status == "interrupted" and not partial.success
    assert partial.n_evaluations == 24 + 12 + 5  # the completed designs are kept
    saved = json.loads(state.read_text())
    assert len(saved["generations"]) == 3 and len(saved["pending"]["done"]) == 5
    counter = _Interrupting(10**9)
    resumed = optimize_design(var, {"onset": counter, "T": T}, seed=4, budget=60,
                              population=12, references=None, state=state)
    assert counter.calls == 60 - 24 - 12 - 5  # nothing computed twice
    assert resumed.evaluated["designs"] == full.evaluated["designs"]
    np.testing.assert_array_equal(resumed.evaluated["objectives"], full.evaluated["objectives"])
    assert resumed.stats["resumed_evaluations"] == 36


def test_state_file_of_another_problem_is_refused(tmp_path):
    state = tmp_path / "s.json"
    objs = {"onset": onset_frequency()}
    optimize_design({"l_hat": (0.7, 1.0)}, objs, budget=12, population=12, state=state,
                    references=None)
    with pytest.raises(ValueError, match="different optimisation.*seed"):
        optimize_design({"l_hat": (0.7, 1.0)}, objs, budget=12, population=12, state=state,
                        seed=9, references=None)
    with pytest.raises(ValueError, match="variables.l_hat.high"):
        optimize_design({"l_hat": (0.7, 0.9)}, objs, budget=12, population=12, state=state,
                        references=None)


# ------------------------------------------------------------------ the paper raft, linear
#: paper units (l_c, 8 k_z l_c); the vertical deflection binds near QZS at G = 1, the
#: forces (examples/paper_raft.toml's) do not
LIMITS = {"deflection": [0.5, 0.5, 0.25], "force": [0.1, 0.1, 0.25]}
BAND = (1.25, 2.5)
VARIABLES = {"l_hat": (0.7, 1.0), "H_z": (0.0, 1.5), "D_r": (0.25, 1.0)}


def _paper_problem():
    T = band_transmissibility(BAND, directions="z", method="linear", points=12)
    S = swing_deflection("LR", rated_load=1.0, limits=LIMITS)
    C = inclination_margin(LIMITS, "LR", rated_load=1.0)
    return {"T_z max": T, "swing u_z": S}, {"LR check": C}


@pytest.fixture(scope="module")
def paper_front():
    objs, cons = _paper_problem()
    return optimize_design(VARIABLES, objs, cons, seed=3, budget=600, population=40)


def test_no_grid_design_dominates_the_front(paper_front):
    res = paper_front
    assert res.status == "completed" and len(res.designs) >= 20
    assert np.all(res.feasible) and np.all(res.constraints <= 0)
    objs, cons = _paper_problem()
    grid = [dict(zip(VARIABLES, v, strict=True)) for v in itertools.product(
        np.linspace(0.7, 1.0, 6), np.linspace(0.0, 1.5, 4), np.linspace(0.25, 1.0, 4))]
    vals, errs = evaluate_population({**objs, **cons}, grid)
    assert not any(errs)
    feas = vals["LR check"] <= 0
    assert 0 < feas.sum() < len(grid)  # the constraint is active on this grid
    Fg = np.c_[vals["T_z max"], vals["swing u_z"]][feas]
    # a grid design dominates a front design "beyond tolerance" when it is better in both
    # objectives by more than 0.1 dB and 2 % of the front's deflection range (measured
    # at this budget and seed: the largest such lead is 0.007 dB and 0.7 %)
    span = np.ptp(res.objectives[:, 1])
    tol = np.array([0.1, 0.02 * span])
    for f in res.objectives:
        assert not np.any(np.all(Fg < f - tol, axis=1)), f
    # and the front's own points are mutually non-dominated
    assert len(non_dominated(res.objectives)) == len(res.designs)


def test_every_front_design_passes_the_inclination_check_on_its_own(paper_front):
    for d in paper_front.designs:
        chk = inclination_check(standard_system(**d), LIMITS, rules="LR", rated_load=1.0)
        assert chk.passed, (d, chk.message)
    # and the constraint is what keeps the QZS end out: the paper's QZS design fails
    qzs = paper_front.references["paper QZS (l̂ 0.667)"]
    assert not qzs["feasible"] and not qzs["inside"]
    assert inclination_check(standard_system(0.667), LIMITS, rules="LR",
                             rated_load=1.0).passed is False


def test_result_contract_plot_best_and_xarray(paper_front):
    res = paper_front
    assert isinstance(res, hslds.results.Result)
    assert res.message and isinstance(res.warnings, tuple)
    assert res.stats["evaluations"] == 600 and res.stats["elapsed_s"] > 0
    assert res.hypervolume.shape == (15,) and np.all(np.diff(res.hypervolume) >= -1e-12)
    ax = res.plot(highlight=res.best())
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "Pareto front" in labels and sum("paper" in t for t in labels) == 4
    i_iso = res.best([1, 0])
    i_swing = res.best([0, 1])
    assert i_iso == int(np.argmin(res.objectives[:, 0]))
    assert i_swing == int(np.argmin(res.objectives[:, 1]))
    with pytest.raises(ValueError, match="weights"):
        res.best([1, -1])
    ds = res.to_xarray()
    assert ds.sizes["front"] == len(res.designs) and ds.sizes["evaluation"] == 600
    assert ds.attrs["status"] == "completed"
    assert "<table>" in res._repr_html_()


def test_to_config_is_read_back_by_load_config_and_the_cli(paper_front, tmp_path):
    from click.testing import CliRunner

    from hslds.cli import main

    i = paper_front.best()
    path = paper_front.to_config(i, tmp_path / "best.toml")
    cfg = hslds.load_config(path)
    d = paper_front.designs[i]
    ref = standard_system(**d)
    np.testing.assert_array_equal(cfg.system.arrays[0], ref.arrays[0])
    np.testing.assert_array_equal(cfg.system.arrays[3], ref.arrays[3])
    doc = tomllib.loads(path.read_text())
    assert doc["limits"]["allowed_deflection"] == LIMITS["deflection"]
    assert doc["limits"]["allowed_force"] == LIMITS["force"]
    assert doc["limits"]["rated_load"] == 1.0 / 8
    r = CliRunner().invoke(main, ["check", str(path)])
    assert r.exit_code == 0, r.output
    assert "PASS" in r.output


# ------------------------------------------------------------------ pieces
def test_integer_variable_and_frequency_band_constraint():
    # the xi grid 0.02, 0.04, ..., 0.12 as an integer; the vertical mode sqrt(k_lz) must stay
    # out of the band 0.75-0.95, which cuts l_hat into two feasible intervals
    def make(l_hat, xi_step):
        return standard_system(l_hat, xi=0.02 * xi_step)

    objs = {"onset": onset_frequency(make_system=make)}
    cons = {"modes": natural_frequencies_outside((0.75, 0.95), make_system=make)}
    res = optimize_design({"l_hat": (0.7, 1.0), "xi_step": Integer(1, 6)}, objs, cons,
                          seed=0, budget=48, population=12)
    steps = {d["xi_step"] for d in res.evaluated["designs"]}
    assert steps <= set(range(1, 7)) and all(isinstance(s, int) for s in steps)
    for d, ok in zip(res.evaluated["designs"], res.evaluated["feasible"], strict=True):
        f = np.abs(make(**d).linearised().frequencies)
        assert ok == bool(np.all((f < 0.75) | (f > 0.95)))
    assert res.references == {}  # not the paper's keywords: no reference designs


def test_unevaluable_designs_are_infeasible_not_nan():
    def sometimes(l_hat):
        if l_hat > 0.9:
            raise ValueError("outside this test's model")
        return l_hat

    res = optimize_design({"l_hat": (0.7, 1.0)}, {"f": sometimes}, budget=24, population=12,
                          references=None)
    errs = [e for e in res.evaluated["errors"] if e]
    assert errs and "outside this test's model" in errs[0]
    bad = np.array([e is not None for e in res.evaluated["errors"]])
    assert not np.any(res.evaluated["feasible"][bad])
    assert np.all(np.isnan(res.evaluated["objectives"][bad]))
    assert any("could not be evaluated" in w for w in res.warnings)
    assert res.designs[0]["l_hat"] == min(d["l_hat"] for d in res.evaluated["designs"])


def test_config_template_paths(tmp_path):
    from pathlib import Path

    base = Path(__file__).parents[1] / "examples" / "diesel_genset_20t.toml"
    t = ConfigTemplate(base, {"l_hat": "isolator_models.hslds_25kN.law.z.l_hat",
                              "c_z": "isolator_models.hslds_25kN.damping.2"})
    sys_ = t(l_hat=0.9, c_z=9000.0)
    cfg0 = hslds.load_config(base)
    assert sys_.n_isolators == cfg0.system.n_isolators
    out = t.write({"l_hat": 0.9, "c_z": 9000.0}, tmp_path / "g.toml")
    doc = tomllib.loads(out.read_text())
    assert doc["isolator_models"]["hslds_25kN"]["law"]["z"]["l_hat"] == 0.9
    assert doc["isolator_models"]["hslds_25kN"]["damping"][2] == 9000.0
    np.testing.assert_array_equal(hslds.load_config(out).system.arrays[3], sys_.arrays[3])


@pytest.mark.parametrize("kwargs, match", [
    ({"variables": {}}, "variables"),
    ({"variables": {"l_hat": (1.0, 0.7)}}, "low must be < high"),
    ({"variables": {"l hat": (0.7, 1.0)}}, "identifier"),
    ({"objectives": {}}, "objectives"),
    ({"budget": 0}, "budget"),
    ({"budget": 10, "population": 12}, "budget"),
    ({"seed": -1}, "seed"),
    ({"scheduler": "nowhere"}, None),
    ({"references": "book"}, "references"),
])
def test_bad_input_is_refused_before_work(kwargs, match):
    args = {"variables": {"l_hat": (0.7, 1.0)}, "objectives": {"onset": onset_frequency()},
            "budget": 24, "population": 12}
    args.update(kwargs)
    variables, objectives = args.pop("variables"), args.pop("objectives")
    with pytest.raises((ValueError, OSError)) if match is None else \
            pytest.raises(ValueError, match=match):
        optimize_design(variables, objectives, **args)


def test_factories_refuse_bad_settings():
    with pytest.raises(ValueError, match="band"):
        band_transmissibility((2.0, 1.0))
    with pytest.raises(ValueError, match="statistic"):
        band_transmissibility((1.0, 2.0), statistic="median")
    with pytest.raises(ValueError, match="rated_load"):
        swing_deflection("LR")
    with pytest.raises(ValueError, match="rules"):
        swing_deflection("ABS", rated_load=1.0)
    with pytest.raises(ValueError, match="limits"):
        inclination_margin(None, rated_load=1.0)


def test_evaluate_population_records_errors_per_design():
    def f(x):
        if x < 0:
            raise ValueError("negative")
        return x

    vals, errs = evaluate_population({"f": f}, [{"x": 1.0}, {"x": -1.0}])
    assert vals["f"][0] == 1.0 and np.isnan(vals["f"][1])
    assert errs[0] is None and "negative" in errs[1]


def test_dask_through_the_study_machinery_gives_the_same_run(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    objs = {"onset": onset_frequency(), "u_z": VerticalDeflection(LOAD)}
    var = {"l_hat": L_BOUNDS, "xi": (0.02, 0.1)}
    a = optimize_design(var, objs, seed=1, budget=24, population=12, references=None)
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    try:
        with distributed.Client(cluster) as client:
            b = optimize_design(var, objs, seed=1, budget=24, population=12,
                                references=None, scheduler=client,
                                state=tmp_path / "state.json")
    finally:
        cluster.close()
    assert a.evaluated["designs"] == b.evaluated["designs"]
    np.testing.assert_array_equal(a.evaluated["objectives"], b.evaluated["objectives"])
    # the generation stores were folded into the state file and removed
    assert not list(tmp_path.glob("*.zarr"))


def test_the_functions_pickle_for_worker_processes():
    import pickle

    from hslds.design.problem import load_problem

    prob = load_problem(Path(__file__).parents[1] / "examples" / "optimize_paper_raft.toml")
    design = {"l_hat": 0.8, "H_z": 1.0, "D_r": 0.5}
    for f in [*prob.objectives.values(), *prob.constraints.values(),
              *_paper_problem()[0].values(), *_paper_problem()[1].values()]:
        g = pickle.loads(pickle.dumps(f))
        assert g(**design) == f(**design)


SLOW_SCRIPT = '''
import sys
import time

from hslds.design import band_transmissibility, onset_frequency, optimize_design


class Slow:
    """The linear onset, slowed down so that a kill lands mid-run."""

    name = "onset"

    def __init__(self):
        self.inner = onset_frequency()

    def identity(self):
        return {"function": "Slow", **self.inner.identity()}

    def __call__(self, **design):
        time.sleep(0.03)
        return self.inner(**design)


VARIABLES = {"l_hat": (0.7, 1.0), "H_z": (0.0, 1.5)}


def functions():
    return {"onset": Slow(), "T": band_transmissibility((1.25, 2.5), method="linear",
                                                      points=8)}


if __name__ == "__main__":
    optimize_design(VARIABLES, functions(), seed=4, budget=120, population=12,
                    references=None, state=sys.argv[1])
'''


def test_sigkill_loses_at_most_the_generation_in_flight(tmp_path):
    import importlib.util
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "slow_opt.py"
    script.write_text(SLOW_SCRIPT)
    state = tmp_path / "state.json"
    proc = subprocess.Popen([sys.executable, str(script), str(state)])
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if state.exists() and len(json.loads(state.read_text())["generations"]) >= 3:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the run ended before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    saved = json.loads(state.read_text())  # whole: written atomically
    n_saved = sum(len(g["errors"]) for g in saved["generations"])
    assert 36 <= n_saved < 120
    spec = importlib.util.spec_from_file_location("slow_opt", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    fns = mod.functions()
    resumed = optimize_design(mod.VARIABLES, fns, seed=4, budget=120, population=12,
                              references=None, state=state)
    assert resumed.stats["resumed_evaluations"] == n_saved
    full = optimize_design(mod.VARIABLES, mod.functions(), seed=4, budget=120,
                           population=12, references=None)
    assert resumed.evaluated["designs"] == full.evaluated["designs"]
    np.testing.assert_array_equal(resumed.evaluated["objectives"], full.evaluated["objectives"])


def test_harmonic_balance_band_objective_agrees_with_time_integration():
    # worst case over the stable HB branch points at each band frequency against the worst
    # case over the time-integration protocols (weakly nonlinear raft, no jump in the band)
    hb = band_transmissibility((1.25, 2.5), directions="z", points=6, method="hb")
    ti = band_transmissibility((1.25, 2.5), directions="z", points=6,
                               protocols=("rest", "sweep-up", "sweep-down"))
    for l_hat in (0.8, 1.0):
        assert abs(hb(l_hat=l_hat) - ti(l_hat=l_hat)) < 0.01


def test_stroke_is_the_swing_offset_plus_the_closed_form_vibration_amplitude():
    from hslds.design import isolator_utilisation, stroke
    from hslds.paper import vertical_excitation

    band = (1.25, 2.5)
    s = stroke(band, excitation=vertical_excitation(), points=24, rules="LR", rated_load=1.0,
               method="linear")
    sw = swing_deflection("LR", rated_load=1.0)
    # ELS under Eq. (14): every isolator moves with z alone, |Q_z| = f_z / |1 - w^2 + i xi w|
    # (paper units, m = 1, k = 1, c = xi = 0.06; PHYSICS.md §1), largest at the band's
    # lower end of the grid
    w = np.linspace(*band, 24)
    amp = np.max(0.01 / np.abs(1 - w**2 + 1j * 0.06 * w))
    assert s(l_hat=1.0) == pytest.approx(sw(l_hat=1.0) + amp, rel=1e-12)
    # the default, the nonlinear peak of the time integration: the ELS is linear (k_nz = 0
    # at l_hat = 1, PHYSICS.md §1), so its peak is the closed-form amplitude, seen through
    # the samples of the final window (S per period: at least amp cos(pi / S)) and the
    # steady-state tolerance (0.01 dB, 0.12 %)
    nl = stroke(band, excitation=vertical_excitation(), points=24, rules="LR", rated_load=1.0)
    T = hslds.transmissibility(standard_system(1.0), vertical_excitation(), w,
                               multistability="off")
    S = int(np.min(T.run.samples_per_period))
    dyn = nl(l_hat=1.0) - sw(l_hat=1.0)
    assert amp * math.cos(math.pi / S) * (1 - 2e-3) <= dyn <= amp * (1 + 2e-3), (dyn, amp, S)
    u = isolator_utilisation(LIMITS, "LR", rated_load=1.0)
    chk = inclination_check(standard_system(0.8), LIMITS, rules="LR", rated_load=1.0)
    assert u(l_hat=0.8) == float(chk.utilisation.max())
    assert inclination_margin(LIMITS, "LR", rated_load=1.0)(l_hat=0.8) == pytest.approx(
        float(chk.utilisation.max()) - 1.0, abs=0)


def test_stroke_takes_the_nonlinear_peak_deflection_where_the_linear_amplitude_is_wrong():
    # near the resonance of a raft towards QZS (l_hat 0.7, Omega 0.4-0.7) the hardening
    # cubic law limits the amplitude: the linearised amplitude is far from the nonlinear
    # peak, which is what hslds transmissibility checks against the [limits]
    from hslds.design import stroke
    from hslds.paper import eccentric_excitation

    band, n = (0.4, 0.7), 7
    kw = {"excitation": eccentric_excitation(), "points": n, "rules": "LR",
          "rated_load": 1.0}
    nl = stroke(band, protocols=("rest", "sweep-up"), **kw)
    lin = stroke(band, method="linear", **kw)
    design = {"l_hat": 0.7, "H_z": 0.0, "D_r": 0.94}
    system = standard_system(0.7, 0.0, 0.94)
    chk = inclination_check(system, {"deflection": 10.0}, rules="LR", rated_load=1.0)
    static_z = np.abs(chk.deflections[:, :, 2]).max(axis=0)
    w = np.linspace(*band, n)
    # second route: the peak deflections of direct transmissibility calls, both protocols
    peak_z = np.max([hslds.transmissibility(system, eccentric_excitation(), w, protocol=p,
                                            multistability="off").peak_deflection[:, :, 2]
                     for p in ("rest", "sweep-up")], axis=(0, 1))
    assert nl(**design) == float((static_z + peak_z).max())
    # the linear amplitude overestimates it here by more than half the swing offset
    assert lin(**design) - nl(**design) > 0.5 * static_z.max()
    # the sweep up reaches the higher branch: more than from rest alone
    rest = stroke(band, **kw)
    assert nl(**design) > rest(**design)
    with pytest.raises(ValueError, match="method"):
        stroke(band, method="hb", **kw)
    with pytest.raises(ValueError, match="protocols"):
        stroke(band, method="linear", protocols=("sweep-up",), **kw)
