"""Every public result follows the one result contract of :mod:`hslds.results`.

The test walks :attr:`hslds.results.Result.registry` (every subclass ever defined), so a
new result type without a factory here fails the test until it is covered.
"""

from __future__ import annotations

import importlib
import pkgutil

import numpy as np
import pytest
import xarray as xr
from matplotlib.axes import Axes

import hslds
from hslds.paper import eccentric_excitation, standard_system, vertical_excitation
from hslds.results import STATUS, SUCCESS_STATUSES, Result


def _import_everything():
    """Import every hslds module so that every Result subclass is registered."""
    for mod in pkgutil.walk_packages(hslds.__path__, "hslds."):
        if mod.name.startswith("hslds.cli"):
            continue
        importlib.import_module(mod.name)


_import_everything()


def _modes():
    return hslds.modes(standard_system(0.8))


def _linear():
    return hslds.linear_transmissibility(standard_system(0.8), eccentric_excitation(),
                                         np.linspace(0.2, 3, 12))


def _statics():
    return hslds.static_equilibrium(standard_system(0.8), [0.01, 0, 0.02, 0, 0, 0])


def _statics_beyond_stroke():
    return hslds.static_equilibrium(standard_system(0.8), [0, 0, 0.5, 0, 0, 0], stroke=0.1)


def _swing_curve():
    from hslds.analysis.swing import swing_equilibria

    return swing_equilibria(standard_system(0.8), 1.0, roll=[0.0, 10.0, 20.0])


def _inclination():
    from hslds.analysis.inclination import inclination_check

    return inclination_check(standard_system(0.8), {"deflection": 0.5, "force": 10.0},
                             rules="LR", rated_load=1.0)


def _swing_response():
    from hslds.paper import swing_response

    return swing_response("roll", [5.0, 20.0], 1.0, 0.8)


def _transmissibility():
    return hslds.transmissibility(standard_system(0.8), vertical_excitation(),
                                  np.array([0.5, 1.2, 2.0]))


def _study():
    from hslds.study import parameter_study

    return parameter_study(lambda l_hat: standard_system(l_hat), {"l_hat": [0.8, 0.9]},
                           vertical_excitation(), np.array([0.5, 1.2]), progress=False)


def _onset():
    from hslds.analysis.onset import onset_frequency

    raft, exc = standard_system(1.0), vertical_excitation()
    grid = hslds.transmissibility(raft, exc, np.array([1.3, 1.5]))
    return onset_frequency(raft, exc, grid, refinements=1, points=2)


def _onset_no_crossing():
    from hslds.analysis.onset import onset_frequency

    raft, exc = standard_system(1.0), vertical_excitation()
    return onset_frequency(raft, exc, hslds.transmissibility(raft, exc, np.array([1.6, 2.0])))


def _harmonic_balance():
    return hslds.harmonic_balance(standard_system(0.8), vertical_excitation(), (0.8, 1.6),
                                  at=[1.0])


def _shooting():
    return hslds.shooting(standard_system(1.0), vertical_excitation(), 1.2)


def _design_front():
    from hslds.design import onset_frequency, optimize_design

    return optimize_design({"l_hat": (0.7, 1.0)}, {"onset": onset_frequency()}, budget=12,
                           population=12)


FACTORIES = {
    "OnsetFrequency": [_onset, _onset_no_crossing],
    "Modes": [_modes],
    "LinearTransmissibility": [_linear],
    "StaticEquilibrium": [_statics, _statics_beyond_stroke],
    "SwingCurve": [_swing_curve],
    "InclinationCheck": [_inclination],
    "SwingResponse": [_swing_response],
    "TransmissibilityResult": [_transmissibility],
    "StudyResult": [_study],
    "HarmonicBalanceResult": [_harmonic_balance],
    "ShootingResult": [_shooting],
    "DesignFront": [_design_front],
}


def _public_results():
    return [c for c in Result.registry
            if c.__module__.startswith("hslds.") and not c.__name__.startswith("_")]


def test_every_public_result_has_a_factory():
    missing = [f"{c.__module__}.{c.__name__}" for c in _public_results()
               if c.__name__ not in FACTORIES]
    assert not missing, f"result classes without a contract test factory: {missing}"
    # the core analyses are all results
    for cls in (hslds.analysis.linear.Modes, hslds.analysis.linear.LinearTransmissibility,
                hslds.solvers.statics.StaticEquilibrium):
        assert issubclass(cls, Result)


def _cases():
    out = []
    for cls in _public_results():
        for make in FACTORIES.get(cls.__name__, []):
            out.append(pytest.param(make, id=f"{cls.__name__}-{make.__name__}"))
    return out


@pytest.mark.parametrize("make", _cases())
def test_result_contract(make):
    res = make()
    assert isinstance(res, Result)
    # status: one vocabulary, one spelling; success follows from it
    assert isinstance(res.status, str) and res.status in STATUS, res.status
    assert isinstance(res.success, bool)
    assert res.success == (res.status in SUCCESS_STATUSES)
    if hasattr(res, "statuses"):
        assert all(s in STATUS for s in res.statuses), res.statuses
    assert isinstance(res.message, str) and res.message
    assert isinstance(res.warnings, tuple) and all(isinstance(w, str) for w in res.warnings)
    assert isinstance(res.stats, dict) and "elapsed_s" in res.stats
    assert res.stats["elapsed_s"] >= 0
    # the Dataset carries the contract fields
    ds = res.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds.attrs["status"] == res.status and ds.attrs["success"] == int(res.success)
    assert ds.attrs["message"] == res.message
    assert ds.attrs["warnings"] == "\n".join(res.warnings)
    # plot draws on the axes it is given and returns them; makes its own otherwise
    ax = res.plot()
    assert isinstance(ax, Axes)
    from hslds.plotting import new_axes

    _, ax2 = new_axes()
    assert res.plot(ax=ax2) is ax2
    html = res._repr_html_()
    assert isinstance(html, str) and res.status in html


def test_contract_reports_failures_honestly():
    # an equilibrium beyond the stroke is not a success and says why
    res = _statics_beyond_stroke()
    assert res.status == "beyond stroke" and not res.success
    assert any("stroke" in w for w in res.warnings)
    # a swing curve with one angle beyond the stroke is partial, not converged
    from hslds.analysis.swing import swing_equilibria

    curve = swing_equilibria(standard_system(0.8), 1.0, roll=[0.0, 60.0], stroke=0.3)
    assert curve.statuses[0] == "converged" and curve.statuses[1] != "converged"
    assert curve.status == "partial" and not curve.success and curve.warnings


def test_linear_and_nonlinear_plots_overlay_with_the_same_keywords():
    from hslds.plotting import new_axes

    s = standard_system(0.8)
    w = np.linspace(0.3, 2.5, 8)
    lin = hslds.linear_transmissibility(s, vertical_excitation(), w)
    nl = hslds.transmissibility(s, vertical_excitation(), w)
    _, ax = new_axes()
    kw = dict(directions=["z"], xscale="log", frequency_scale=2.0, unit="Hz", label="case")
    assert lin.plot(ax=ax, **kw) is ax
    assert nl.plot(ax=ax, **kw) is ax
    assert ax.get_xscale() == "log" and "Hz" in ax.get_xlabel()
    drawn = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == w.size]
    assert len(drawn) >= 2
    for ln in drawn:
        assert np.allclose(ln.get_xdata(), 2.0 * w)


def test_analysis_entry_points_are_the_functions_not_modules():
    # issue 9.3: `hslds.analysis.transmissibility` is the function, not the module
    import types

    import hslds.analysis as analysis

    for name in ("transmissibility", "transmissibility_many", "harmonic_balance",
                 "onset_frequency", "inclination_check"):
        entry = getattr(analysis, name)
        assert callable(entry) and not isinstance(entry, types.ModuleType), name
    assert analysis.transmissibility is hslds.transmissibility
    assert analysis.harmonic_balance is hslds.harmonic_balance
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        analysis.nonsense  # noqa: B018
