"""The default solver reaches the steady state of a tight integration where the raft is bistable.

Issue 10 item 1. The QZS raft (paper Table 1, l_hat = 0.667 and 0.7) has coexisting
steady states near its jumps, so the transient decides which one a run reaches. At
every point below the default solver (:class:`DormandPrince853`) must land on the attractor that
SciPy's DOP853 at rtol 1e-10 reaches *from the same initial state*: from rest, or, along
a sweep, from the state carried from the previous point of the default's own sweep
(given to the reference through ``initial=``).

Each point lies within 0.003 in Omega of a jump of the protocol (the test checks that:
one step of at most 0.003 further on, the default lands on the other branch, > 3 dB
away), and the tight reference itself is robust there: DOP853 at rtol 1e-10 and 1e-12
agree to 1e-8 dB at every point (measured when the points were chosen; the relaxed
transient of the old default missed the resonant branch by 9-35 dB at four of them).

The same holds for the opt-in contraction-gated relaxation (``DormandPrince(
contraction_gate=True)``, issue 10), run at every point too. At most points near the
folds the stroboscopic state contracts more slowly than the linearised decay rate and
the gate stays shut; at the case marked "gate kept" it opened next to a jump and its
relaxed run was kept, so that it tests the relaxation itself (the test checks that).
"""

import numpy as np
import pytest

from hslds.paper import eccentric_excitation, standard_system, vertical_excitation
from hslds.solvers.timeint import DormandPrince, ScipyReference, _core, steady_state

REFERENCE = ScipyReference("DOP853", rtol=1e-10, atol=1e-12)
#: the alternative steady state at every point is > 3 dB away (up to 35 dB); the default's
#: accuracy target is 0.01 dB (measured: 0.005 dB at most at these points)
SAME_ATTRACTOR_DB = 0.01
#: jumps: the other branch is at least this far away in T
JUMP_DB = 3.0
#: the opt-in gated relaxation, as measured: on the Dormand-Prince 5(4) pair, and that
#: pair at the uniform tolerance, the run it must reproduce where the gate does not act
GATED = DormandPrince(contraction_gate=True)
UNGATED = DormandPrince()


def _T(run):
    i = np.arange(run.omega.size)
    rms = run.window_rms[i, np.maximum(run.n_windows - 1, 0)]
    ref = run.excitation_rms
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ref > 0, 20 * np.log10(rms / np.where(ref > 0, ref, 1)), np.nan)


def _arange(a, b, step):
    return np.round(np.arange(a, b, step), 6)


#: (id, l_hat, excitation, protocol, grid, next point beyond the jump). For the sweeps the
#: grid leads to the tested point, its last entry; T_z of the branch at the tested point
#: and across the jump (DOP853, measured) in the comment.
CASES = [
    # issue 10's example region: resonant branch from rest (+12.44 dB; relaxed -8.65),
    # basin edge at 0.3219, lower branch -9.4 dB beyond it
    ("vertical 0.667 rest", 0.667, "vertical", "rest", [0.320], 0.3225),
    # the resonant branch sweeping up to its fold at 0.4475 (+18.02 dB; relaxed -17.1)
    ("vertical 0.667 sweep-up", 0.667, "vertical", "sweep-up",
     np.r_[_arange(0.25, 0.43, 0.01), _arange(0.43, 0.4465, 0.001)], 0.4485),
    # the isolating branch sweeping down to its fold at 0.313 (-6.32 dB; +10 dB beyond)
    ("vertical 0.667 sweep-down", 0.667, "vertical", "sweep-down",
     _arange(0.36, 0.3135, -0.002), 0.312),
    # from rest, basin edge at 0.4782 (+17.46 dB; relaxed +8.58)
    ("vertical 0.7 rest", 0.7, "vertical", "rest", [0.477], 0.4795),
    # the resonant branch to its fold at 0.5135 (+18.80 dB)
    ("vertical 0.7 sweep-up", 0.7, "vertical", "sweep-up",
     np.r_[_arange(0.25, 0.50, 0.01), _arange(0.50, 0.5125, 0.001)], 0.515),
    # eccentric, after the non-periodic window: the branch at T_z -5.5 dB to its jump at
    # 0.6845 (to -17.9 dB, period 2); the relaxed default jumped at 0.681 (12 dB off)
    ("eccentric 0.667 sweep-up", 0.667, "eccentric", "sweep-up",
     np.r_[_arange(0.25, 0.675, 0.005), _arange(0.675, 0.6825, 0.001)], 0.685),
    # eccentric from rest: T_z +14.29 dB, jump to the non-periodic window at 0.4725
    ("eccentric 0.667 rest", 0.667, "eccentric", "rest", [0.471], 0.4735),
    # eccentric l_hat 0.7 from rest: T_z +16.21 dB, jump at 0.5425 (to +5.1 dB)
    ("eccentric 0.7 rest", 0.7, "eccentric", "rest", [0.541], 0.5435),
    # eccentric l_hat 0.7 sweeping up: T_z +19.35 dB, fold at 0.6265 (to -0.5 dB)
    ("eccentric 0.7 sweep-up", 0.7, "eccentric", "sweep-up",
     np.r_[_arange(0.25, 0.62, 0.005), _arange(0.62, 0.6265, 0.001)], 0.629),
    # eccentric l_hat 0.667 sweeping up in steps of 0.0025, the resonant branch (T_z
    # +18.10 dB) to its jump at 0.58 (to +0.2 dB; the relaxed transient is on that one)
    ("eccentric 0.667 sweep-up 0.0025", 0.667, "eccentric", "sweep-up",
     _arange(0.25, 0.5776, 0.0025), 0.58),
    # gate kept: eccentric l_hat 0.7, steps of 0.0025, T_z +19.37 dB, jump at 0.6275
    ("eccentric 0.7 sweep-up, gate kept", 0.7, "eccentric", "sweep-up",
     _arange(0.25, 0.6251, 0.0025), 0.6275),
    # eccentric sweeping down: l_hat 0.667 to 0.6225 (T_z -10.83 dB, -6.62 beyond 0.62)
    # and l_hat 0.7 to 0.535 (T_z +6.98 dB, +15.82 beyond 0.5325)
    ("eccentric 0.667 sweep-down", 0.667, "eccentric", "sweep-down",
     _arange(0.75, 0.6224, -0.0025), 0.62),
    ("eccentric 0.7 sweep-down", 0.7, "eccentric", "sweep-down",
     _arange(0.75, 0.5349, -0.0025), 0.5325),
]


#: closer still, where the Dormand-Prince 5(4) default before DOP853 failed (measured:
#: 0.016 dB off at 0.4776, 0.011 dB at 0.5135, not settled at 0.6265 where the reference
#: had); checked for the default only. (Not here: 0.6845 on the eccentric l_hat 0.667
#: sweep up, where the passage by the jump is so slow that both runs end at the edge of
#: the window budget, the status hanging on 1e-6 dB of residual; the default is 0.004 dB
#: from the reference there, and transmissibility continues it with more windows.)
CLOSER = [
    # from rest, 0.0006 below the basin edge at 0.4782 (+17.4 dB)
    ("vertical 0.7 rest, 0.0006 from the edge", 0.7, "vertical", "rest", [0.4776], 0.4795),
    # sweeping up onto the fold at 0.5135 itself
    ("vertical 0.7 sweep-up to the fold", 0.7, "vertical", "sweep-up",
     np.r_[_arange(0.25, 0.50, 0.01), _arange(0.50, 0.5136, 0.0005)], 0.515),
    # eccentric l_hat 0.7, sweeping up onto the fold at 0.6265
    ("eccentric 0.7 sweep-up to the fold", 0.7, "eccentric", "sweep-up",
     np.r_[_arange(0.25, 0.62, 0.005), _arange(0.62, 0.62651, 0.0005)], 0.629),
]


def _setup(l_hat, excitation):
    if excitation == "vertical":
        return standard_system(l_hat=l_hat), vertical_excitation()
    return standard_system(l_hat=l_hat, H_z=1.0), eccentric_excitation()


_RUNS = ([(c, g) for c in CASES for g in (False, True)] + [(c, False) for c in CLOSER])


@pytest.mark.slow
@pytest.mark.parametrize("case, gated", _RUNS,
                         ids=[f"{c[0]}-{'gated' if g else 'default'}" for c, g in _RUNS])
def test_default_reaches_the_attractor_of_a_tight_integration(case, gated):
    _, l_hat, excitation, protocol, grid, beyond = case
    system, exc = _setup(l_hat, excitation)
    grid = np.asarray(grid, dtype=float)
    default = GATED if gated else None  # None: the library's default solver
    run = steady_state(system, exc, grid, protocol=protocol, solver=default)
    visit = np.argsort(grid) if protocol != "sweep-down" else np.argsort(-grid)
    k = visit[-1]  # the tested point, visited last
    w = grid[k:k + 1]
    if protocol == "rest":
        ref = steady_state(system, exc, w, solver=REFERENCE)
        start = np.zeros(12)
    else:
        start = run.y_end[visit[-2]]  # the state the default carried into the point
        ref = steady_state(system, exc, w, protocol=protocol, initial=start, solver=REFERENCE)
    assert run.status[k] == 0 and ref.status[0] == 0
    if gated and "gate kept" in case[0]:
        assert run.extra["contraction_gate"][k] == _core.GATE_KEPT
    if not gated:
        assert run.extra["contraction_gate"][k] == _core.GATE_NEVER
    t_default, t_ref = _T(run)[k], _T(ref)[0]
    assert np.nanmax(np.abs(t_default - t_ref)) <= SAME_ATTRACTOR_DB, (t_default, t_ref)

    # the point is hard: at most 0.003 further on (from rest, or from the tested point's
    # final state along the sweep) the default reaches the other branch
    assert abs(beyond - w[0]) <= 0.003 + 1e-12
    if protocol == "rest":
        nxt = steady_state(system, exc, [beyond], solver=default)
    else:
        nxt = steady_state(system, exc, [beyond], protocol=protocol, initial=run.y_end[k],
                           solver=default)
    assert np.nanmax(np.abs(_T(nxt)[0] - t_default)) > JUMP_DB


def test_a_relaxed_transient_reaches_another_attractor():
    # why the default integrates the transient at its full tolerance: loosened during the
    # transient (up to 100x), the same solver leaves the resonant branch that a tight
    # integration from rest reaches (issue 10: -8.65 dB against +12.44 dB at Omega 0.32)
    system, exc = _setup(0.667, "vertical")
    w = [0.320]
    safe = _T(steady_state(system, exc, w))[0, 2]
    relaxed = _T(steady_state(system, exc, w, solver=DormandPrince(relax_transient=True)))[0, 2]
    assert safe > 12.0 and relaxed < -8.0


def test_a_rolled_back_gate_gives_the_run_without_it_bit_for_bit():
    # the vertical raft from rest at Omega 1.8397: the gate opens, a later block grows and
    # the point goes back to the gate's state; from there it runs at the uniform
    # tolerance, so everything but the work done is that of the ungated run
    system, exc = _setup(0.667, "vertical")
    w = [0.05 + 91 * 2.95 / 150]
    gated = steady_state(system, exc, w, solver=GATED)
    uniform = steady_state(system, exc, w, solver=UNGATED)
    assert gated.extra["contraction_gate"][0] == _core.GATE_ROLLED_BACK
    assert uniform.extra["contraction_gate"][0] == _core.GATE_NEVER
    for key in ("status", "n_windows", "period", "window_rms", "samples", "isolator_rms",
                "peak_deflection", "strobe", "state_rms", "residual_db", "strobe_distance",
                "y_end", "t_end"):
        assert np.array_equal(getattr(gated, key), getattr(uniform, key), equal_nan=True), key
    assert gated.steps[0] > uniform.steps[0]  # the relaxed part was done in vain


@pytest.mark.slow
@pytest.mark.parametrize("protocol", ["rest", "sweep-up"])
def test_the_gate_changes_no_result_of_the_eccentric_sweep(protocol):
    # the paper's eccentric raft over Omega 0.05-3: with the gate T is that of the same
    # pair at the uniform tolerance throughout to within the default's accuracy, the
    # gate was kept at some points, and it saved steps
    system, exc = _setup(0.667, "eccentric")
    w = np.linspace(0.05, 3.0, 40)
    gated = steady_state(system, exc, w, protocol=protocol, solver=GATED)
    uniform = steady_state(system, exc, w, protocol=protocol, solver=UNGATED)
    assert np.array_equal(gated.status, uniform.status)
    assert np.nanmax(np.abs(_T(gated) - _T(uniform))) <= 0.005
    assert np.sum(gated.extra["contraction_gate"] == _core.GATE_KEPT) >= 0.2 * w.size
    assert gated.steps.sum() < uniform.steps.sum()


def test_the_gate_stays_shut_where_the_strobed_state_stalls():
    # a design off the paper's (l_hat 0.755, H_z 0.423), vertical force, sweeping up to
    # Omega 0.65 just past a jump: the strobed state contracts twice, then stalls; a gate
    # opened there (after two shrinking blocks, as first tried) let the relaxed run's
    # windows agree by chance while the state still moved, 0.038 dB from DOP853 (the
    # uniform run: 1e-4 dB). With three shrinking blocks in a row required it stays shut
    system = standard_system(l_hat=0.7552483009189674, H_z=0.42332644897257565)
    exc = vertical_excitation()
    w = np.linspace(0.05, 3.0, 60)[:13]
    assert abs(w[-1] - 0.65) < 1e-12
    start = steady_state(system, exc, w[:-1], protocol="sweep-up").y_end[-1]
    gated = steady_state(system, exc, w[-1:], protocol="sweep-up", initial=start, solver=GATED)
    ref = steady_state(system, exc, w[-1:], protocol="sweep-up", initial=start, solver=REFERENCE)
    assert gated.extra["contraction_gate"][0] != _core.GATE_KEPT
    assert np.nanmax(np.abs(_T(gated)[0] - _T(ref)[0])) <= SAME_ATTRACTOR_DB
