"""Many systems in one compiled run, and the multistability evidence of every result.

``transmissibility_many`` / ``steady_state_many`` must give, bit for bit, what
``transmissibility`` / ``steady_state`` give on each system alone (issue 13: a parameter
study equals direct calls). The multistability check (issue 10 item 2) runs every point
from the other protocols too: its alternatives must be those protocols' own results,
bit for bit, and where they differ the result must say so.
"""

import numpy as np
import pytest

import hslds
from hslds.analysis.forced_response import transmissibility_many
from hslds.model import Isolator, PolynomialLaw, RigidBody, System
from hslds.paper import eccentric_excitation, standard_system, vertical_excitation
from hslds.results import Interrupted
from hslds.solvers.timeint import RK4, steady_state, steady_state_many

KEYS = ("db", "spread_db", "isolator_rms", "peak_deflection", "aliasing_db", "period",
        "steps", "nfev")


def _same(a, b):
    for k in KEYS:
        assert np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True), k
    assert a.statuses == b.statuses
    assert np.array_equal(a.run.y_end, b.run.y_end, equal_nan=True)
    assert np.array_equal(a.run.samples, b.run.samples, equal_nan=True)


def _designs():
    return [standard_system(l_hat=l, H_z=h, D_r=d)
            for l, h, d in ((0.667, 1.0, 0.5), (0.7, 0.5, 0.5), (0.8, 1.0, 0.25),
                            (0.9, 0.0, 0.75), (1.0, 1.0, 0.5))]


@pytest.mark.parametrize("protocol", ["rest", "sweep-up", "sweep-down"])
def test_many_systems_equal_each_system_alone_bit_for_bit(protocol):
    systems = _designs()
    exc = eccentric_excitation()
    w = np.array([0.3, 0.55, 0.9, 1.4, 2.5])
    many = transmissibility_many(systems, exc, w, protocol, multistability="off")
    assert len(many) == len(systems)
    for s, m in zip(systems, many, strict=True):
        _same(m, hslds.transmissibility(s, exc, w, protocol, multistability="off"))


def test_many_with_per_system_excitations_grids_and_shapes():
    # per-system excitations and grids, and systems of other array shapes (4 isolators,
    # all linear) in the same call: they run as another stacked group
    body = RigidBody(2.0, np.diag([1.0, 1.5, 2.0]))
    pos = [(0.5, 0.4, -0.1), (-0.5, 0.4, -0.1), (-0.5, -0.4, -0.1), (0.5, -0.4, -0.1)]
    lin = System(body, [Isolator(p, laws=(PolynomialLaw((1.0,)),) * 3,
                                 damping=(0.05,) * 3) for p in pos])
    systems = [standard_system(0.8), lin, standard_system(0.667)]
    excs = [vertical_excitation(), hslds.Excitation(force=(0.1, 0.0, 0.2)),
            eccentric_excitation()]
    grids = [np.array([0.5, 1.2]), np.array([0.4, 0.8, 1.6]), np.array([0.9])]
    runs = steady_state_many(systems, excs, grids, solver=RK4(32))
    for s, e, w, r in zip(systems, excs, grids, runs, strict=True):
        alone = steady_state(s, e, w, solver=RK4(32))
        assert np.array_equal(alone.window_rms, r.window_rms, equal_nan=True)
        assert np.array_equal(alone.peak_deflection, r.peak_deflection, equal_nan=True)
    with pytest.raises(ValueError, match="'excitations'"):
        steady_state_many(systems, excs[:2], grids)
    with pytest.raises(ValueError, match="'omega'"):
        steady_state_many(systems, excs, grids[:2])
    with pytest.raises(ValueError, match=r"'omega'"):
        steady_state_many(systems, excs, [np.array([0.5, -1.0]), grids[1], grids[2]])


def test_many_interrupted_keeps_the_points_done():
    systems = _designs()[:3]
    w = np.linspace(0.5, 2.0, 6)

    def stop(done, total):
        if done >= 6:
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as info:
        transmissibility_many(systems, eccentric_excitation(), w, multistability="off",
                              chunk_size=6, progress=stop)
    part = info.value.partial
    assert len(part) == 3
    # the first chunk (the first system's six points) ran, the rest did not
    assert "not run" not in part[0].statuses and np.all(np.isfinite(part[0].db[:, 2]))
    for p in part[1:]:
        assert p.status == "interrupted" and set(p.statuses) == {"not run"}


# ----------------------------------------------------------------- multistability
def test_multistability_finds_the_other_branch_and_its_alternatives_are_the_protocols():
    # QZS raft, vertical excitation: from rest the resonant branch ends at 0.3219, the
    # sweep up follows it to its fold at 0.4475 (+16 dB at 0.40 against -15.8 from rest)
    raft, exc = standard_system(0.667), vertical_excitation()
    w = np.array([0.25, 0.30, 0.35, 0.40, 0.50])
    T = hslds.transmissibility(raft, exc, w)  # default: multistability="auto" -> protocols
    ms = T.multistability
    assert ms is not None and ms.mode == "protocols"
    assert ms.starts == ("rest", "sweep-up", "sweep-down")
    # the alternatives are the protocols' own results, bit for bit
    for k, p in enumerate(ms.starts):
        alone = hslds.transmissibility(raft, exc, w, p, multistability="off")
        assert np.array_equal(ms.db[k], alone.db, equal_nan=True), p
    assert np.array_equal(T.db, ms.db[0], equal_nan=True)  # the asked protocol's T
    assert list(T.multistable) == [False, False, True, True, False]
    assert np.all(T.db_worst[2:4, 2] > 13.0) and np.all(T.db[2:4, 2] < -10.0)
    z = T.db[:, 2]
    assert np.all(T.db_best[:, 2] <= z) and np.all(T.db_worst[:, 2] >= z)
    assert np.all(np.isnan(T.db_worst[:, :2]))  # no x, y force: no T, in any start
    assert any("multistable" in s and "0.35" in s for s in T.warnings)
    ds = T.to_xarray()
    assert ds["T_start"].dims == ("start", "omega", "direction")
    assert list(ds["multistable"].values) == list(T.multistable)
    assert np.array_equal(ds["T_worst"].values, T.db_worst, equal_nan=True)
    assert ds.attrs["multistability"] == "protocols"


def test_multistability_is_off_for_a_linear_system_and_on_request():
    els = standard_system(1.0)
    w = np.array([0.8, 1.4])
    assert hslds.transmissibility(els, vertical_excitation(), w).multistability is None
    off = hslds.transmissibility(standard_system(0.667), vertical_excitation(), w,
                                 multistability="off")
    assert off.multistability is None and not off.multistable.any()
    assert np.array_equal(off.db_worst, off.db, equal_nan=True)
    with pytest.raises(ValueError, match="'multistability'"):
        hslds.transmissibility(els, vertical_excitation(), w, multistability="yes")


def test_perturbed_starts_include_the_linear_state_and_the_neighbours():
    raft, exc = standard_system(0.667), vertical_excitation()
    w = np.array([0.30, 0.34, 0.38])
    T = hslds.transmissibility(raft, exc, w, multistability="perturbed")
    ms = T.multistability
    assert ms.starts == ("rest", "sweep-up", "sweep-down", "linear", "left neighbour",
                         "right neighbour")
    assert ms.db.shape == (6, 3, 3) and ms.n_states.max() >= 2
    # the left neighbour of Omega 0.34 starts from 0.30's final state (resonant branch)
    # and stays on the resonant branch there, as the sweep up does
    assert abs(ms.db[4, 1, 2] - ms.db[1, 1, 2]) < 0.05
    assert T.multistable[1]
