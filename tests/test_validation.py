"""Bad input: each is a ValueError naming the parameter, the value and what is allowed."""

import re

import numpy as np
import pytest

import hslds
from hslds import (
    Excitation,
    Isolator,
    PaperUnits,
    PolynomialLaw,
    RigidBody,
    SnubberLaw,
    System,
    ThreeSpringLaw,
    hslds_coefficients,
    hslds_law,
)
from hslds.paper import standard_system, standard_system_si, vertical_excitation

BODY = RigidBody(1.0, np.eye(3))
CORNERS = [(1, 1, -0.1), (-1, 1, -0.1), (1, -1, -0.1), (-1, -1, -0.1)]


def good_isolators():
    return [Isolator(p, (1.0, 1.0, 1.0)) for p in CORNERS]


def raises(fn, *patterns):
    """fn() raises ValueError whose message contains every regex pattern."""
    with pytest.raises(ValueError) as info:
        fn()
    msg = str(info.value)
    for p in patterns:
        assert re.search(p, msg), f"{p!r} not in {msg!r}"
    return msg


# ---------------------------------------------------------------- body
@pytest.mark.parametrize("mass", [0.0, -3.0])
def test_mass_not_positive(mass):
    raises(lambda: RigidBody(mass, np.eye(3)), "'mass'", re.escape(repr(mass)), "> 0")


@pytest.mark.parametrize("mass", [np.nan, np.inf, "12"])
def test_mass_not_finite_or_not_number(mass):
    raises(lambda: RigidBody(mass, np.eye(3)), "'mass'", "finite|real number")


def test_inertia_not_symmetric():
    J = np.array([[1.0, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    raises(lambda: RigidBody(1.0, J), "'inertia'", "symmetric")


@pytest.mark.parametrize("J", [np.diag([1.0, -1.0, 1.0]), np.diag([1.0, 0.0, 1.0]),
                               np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]])])
def test_inertia_not_positive_definite(J):
    raises(lambda: RigidBody(1.0, J), "'inertia'", "eigenvalues", "positive definite")


@pytest.mark.parametrize("J", [np.eye(2), np.ones(4), np.ones((3, 3, 1))])
def test_inertia_wrong_shape(J):
    raises(lambda: RigidBody(1.0, J), "'inertia'", "shape")


def test_inertia_no_body_has():
    # issue 11.2, in the Python API as in a config file: I1 + I2 - I3 = 2 int r3^2 dm >= 0,
    # so Izz > Ixx + Iyy is no mass distribution (the genset with Izz 80 000 > 76 500)
    raises(lambda: RigidBody(1.0, np.diag([1.0, 1.0, 3.0])), "'inertia'", "principal moments",
           re.escape("1 + 1 < 3"), "at most the sum of the other two")
    raises(lambda: RigidBody.from_moments(20000.0, 14500.0, 62000.0, 80000.0), "'inertia'",
           re.escape("1.45e+04 + 6.2e+04 < 8e+04"))
    # off the principal axes too: a rotated tensor with the same eigenvalues
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    raises(lambda: RigidBody(1.0, R @ np.diag([1.0, 2.0, 3.5]) @ R.T), "'inertia'", "3.5")
    # a flat plate has equality (Izz = Ixx + Iyy), and is a body
    assert RigidBody(1.0, np.diag([1.0, 2.0, 3.0])).inertia[2, 2] == 3.0


def test_inertia_nan():
    J = np.eye(3)
    J[1, 1] = np.nan
    raises(lambda: RigidBody(1.0, J), "'inertia'", "finite")


# ---------------------------------------------------------------- isolators and system
def test_unrestrained_direction_is_named():
    # all isolators on the x axis: nothing resists rotation about x
    iso = [Isolator(p, (1, 1, 1)) for p in [(1, 0, 0), (-1, 0, 0), (0.5, 0, 0)]]
    raises(lambda: System(BODY, iso), "'isolators'", "alpha rotation \\(about x\\)",
           "unrestrained")
    # only vertical springs: x, y and gamma are free
    iso = [Isolator(p, (0, 0, 1)) for p in CORNERS]
    raises(lambda: System(BODY, iso), "x translation", "y translation",
           "gamma rotation \\(about z\\)")
    # tilted springs leave a combined direction free: named as a combination
    T = hslds.model.isolator.orientation_from_euler((0, 0, 45))
    iso = [Isolator(p, (1, 0, 1), orientation=T) for p in [(1, 1, 0), (-1, -1, 0), (2, 2, 0)]]
    raises(lambda: System(BODY, iso), "directions gamma rotation \\(about z\\)",
           "combination -1 x \\+1 y", "combination -1 alpha -1 beta", "unrestrained")


@pytest.mark.parametrize("field,value,pattern", [
    ("position", (1.0, np.nan, 0.0), "finite"),
    ("position", (1.0, np.inf, 0.0), "finite"),
    ("position", (1.0, 2.0), "shape"),
    ("k_linear", (1.0, np.inf, 1.0), "finite"),
    ("k_linear", (1.0, 1.0), "shape"),
    ("k_cubic", (0.0, 0.0, np.nan), "finite"),
    ("damping", (0.0, np.nan, 0.0), "finite"),
    ("damping", (0.0, -1.0, 0.0), ">= 0"),
    ("orientation", np.full((3, 3), np.nan), "finite"),
    ("orientation", np.eye(3)[:, :2], "shape"),
    ("orientation", np.diag([1.0, 1.0, -1.0]), "rotation"),
    ("orientation", 2 * np.eye(3), "rotation"),
])
def test_bad_isolator_fields(field, value, pattern):
    kw = {"position": (1.0, 1.0, 0.0), "k_linear": (1.0, 1.0, 1.0), field: value}
    raises(lambda: Isolator(**kw), f"'{field}'", pattern)


def test_isolator_laws_conflict_and_type():
    law = PolynomialLaw((1.0,))
    raises(lambda: Isolator((0, 0, 0), (1, 1, 1), laws=(law, law, law)), "'laws'", "either")
    raises(lambda: Isolator((0, 0, 0), laws=(law, law)), "'laws'", "three ForceLaw")
    raises(lambda: Isolator((0, 0, 0)), "'k_linear'", "missing")


def test_system_arguments():
    raises(lambda: System("body", good_isolators()), "'body'")
    raises(lambda: System(BODY, []), "'isolators'", "empty")
    raises(lambda: System(BODY, [*good_isolators(), "x"]), r"'isolators\[4\]'")


@pytest.mark.parametrize("q,qd,pattern", [
    (np.zeros(5), None, "shape"),
    (np.zeros((2, 7)), None, "shape"),
    (np.array([0, 0, np.nan, 0, 0, 0]), None, "finite"),
    (np.zeros(6), np.array([0, np.inf, 0, 0, 0, 0]), "finite"),
    (np.zeros((3, 6)), np.zeros((2, 6)), "match"),
])
def test_bad_states(q, qd, pattern):
    s = System(BODY, good_isolators())
    for fn in (s.restoring_force, s.transmitted_force, s.isolator_forces):
        raises(lambda fn=fn: fn(q, qd), "'q'|'qdot'", pattern)
    raises(lambda: s.restoring_force(np.zeros(6), method="fast"), "'method'", "compiled")


# ---------------------------------------------------------------- laws and l_hat
@pytest.mark.parametrize("l_hat", [0.0, -0.2, 1.0000001, 1.5, np.nan])
def test_l_hat_outside_unit_interval(l_hat):
    for fn in (lambda: hslds_coefficients(l_hat), lambda: standard_system(l_hat),
               lambda: ThreeSpringLaw(l_hat=l_hat), lambda: hslds_law(l_hat),
               lambda: standard_system_si(1e3, np.eye(3) * 1e3, 1e6, 1.0, 2.4, 0.07, l_hat)):
        raises(fn, "'l_hat'", r"\(0\.0, 1\.0\]|finite")


def test_bad_laws():
    raises(lambda: PolynomialLaw(()), "'coefficients'", "1 to 7")
    raises(lambda: PolynomialLaw(tuple(range(1, 10))), "'coefficients'", "1 to 7")
    raises(lambda: PolynomialLaw((1.0, np.nan)), "'coefficients'", "finite")
    raises(lambda: SnubberLaw(1.0, gap=0.0), "'gap'", "> 0")
    raises(lambda: SnubberLaw(1.0, gap=0.1, k_snubber=-1.0), "'k_snubber'", ">= 0")
    raises(lambda: ThreeSpringLaw(k_v=-1.0), "'k_v'", "> 0")
    raises(lambda: hslds_coefficients(0.8, stiffness_ratio=-1), "'stiffness_ratio'")


def test_bad_paper_layout_parameters():
    raises(lambda: standard_system(0.8, H_z=-1.0), "'H_z'", ">= 0")
    raises(lambda: standard_system(0.8, D_r=1.5), "'D_r'", r"\[0\.0, 1\.0\]")
    raises(lambda: standard_system(0.8, xi=np.inf), "'xi'", "finite")
    raises(lambda: standard_system_si(-1.0, np.eye(3), 1e6, 1.0, 2.4, 0.07), "'mass'")
    raises(lambda: standard_system_si(1e3, np.eye(3), 1e6, 1.0, 0.0, 0.07), "'b_c'")
    raises(lambda: standard_system_si(1e3, np.eye(3), 1e6, np.nan, 2.4, 0.07), "'l_c'",
           "finite")


# ---------------------------------------------------------------- excitation, units, analysis
def test_bad_excitation():
    raises(lambda: Excitation(force=(0, 0, np.nan)), "'force'", "finite")
    raises(lambda: Excitation(force=(0, 0)), "'force'", "shape")
    raises(lambda: Excitation(), "all zero")
    raises(lambda: Excitation.at_point((0, 0, 1), (0, np.inf, 0)), "'point'", "finite")
    raises(lambda: Excitation.rotating_unbalance(0.0), "'unbalance'", "> 0")
    raises(lambda: Excitation.rotating_unbalance(1.0, axis="w"), "'axis'")
    raises(lambda: vertical_excitation(-0.01), "'f_z'")


def test_bad_paper_units():
    raises(lambda: PaperUnits(0.0, 1e6, 1.0), "'mass'", "> 0")
    raises(lambda: PaperUnits(1e3, np.nan, 1.0), "'k_z'", "finite")
    raises(lambda: PaperUnits(1e3, 1e6, 1.0, 2.5), "'n_isolators'", "positive integer")
    raises(lambda: PaperUnits(1e3, 1e6, 1.0, np.nan), "'n_isolators'", "positive integer")
    raises(lambda: PaperUnits(1e3, 1e6, 1.0, "8"), "'n_isolators'", "positive integer")


def test_bad_frequency_grids():
    s = standard_system(0.8)
    e = vertical_excitation()
    raises(lambda: hslds.linear_transmissibility(s, e, [0.5, np.nan]), "'omega'", "finite")
    raises(lambda: hslds.linear_transmissibility(s, e, [0.5, -1.0]), "'omega'", "> 0")
    raises(lambda: hslds.linear_transmissibility(s, e, []), "'omega'", "empty")
    raises(lambda: hslds.linear_transmissibility(s, e, np.ones((2, 2))), "'omega'", "1-D")
    raises(lambda: hslds.linear_transmissibility(s, "F", [1.0]), "'excitation'")
    raises(lambda: hslds.linear_transmissibility("s", e, [1.0]), "'system'")
    raises(lambda: hslds.modes(s, q0=np.zeros(4)), "'q0'", "shape")
    # undamped ELS at its natural frequency: singular, said so (not a LinAlgError or NaN)
    undamped = standard_system(1.0, H_z=0.0, xi=0.0)
    raises(lambda: hslds.linear_transmissibility(undamped, e, [0.5, 1.0]), "'omega'", "1.0",
           "singular")
    raises(lambda: hslds.modes(s, q0=[0, 0, np.inf, 0, 0, 0]), "'q0'", "finite")


def test_messages_quote_the_value():
    msg = raises(lambda: RigidBody(-2.5, np.eye(3)), "'mass'")
    assert "-2.5" in msg
    msg = raises(lambda: standard_system(1.25), "'l_hat'")
    assert "1.25" in msg


# ---------------------------------------------------------------- isolator limits
def test_one_broadcaster_for_every_limit_shape():
    from hslds.model.limits import per_isolator

    full = per_isolator("stroke", 0.5, 4)
    assert full.shape == (4, 3) and np.all(full == 0.5)
    np.testing.assert_array_equal(per_isolator("stroke", [1, 2, 3], 4), np.tile([1, 2, 3], (4, 1)))
    per = np.arange(1.0, 13.0).reshape(4, 3)
    np.testing.assert_array_equal(per_isolator("stroke", per, 4), per)
    np.testing.assert_array_equal(per_isolator("rated_load", 2.0, 4, per_axis=False), [2.0] * 4)
    assert per_isolator("stroke", None, 4) is None
    raises(lambda: per_isolator("stroke", np.ones((2, 3)), 4), "'stroke'", r"\(2, 3\)",
           r"\(4, 3\)")
    raises(lambda: per_isolator("rated_load", [1.0, 2.0], 4, per_axis=False), "'rated_load'",
           r"\(4,\)")
    raises(lambda: per_isolator("stroke", [1.0, 0.0, 1.0], 4), "'stroke'", "> 0")
    raises(lambda: per_isolator("stroke", "1 mm", 4), "'stroke'", "'1 mm'")


def test_isolator_limits_one_class_old_and_new_names():
    from hslds.analysis.inclination import IsolatorLimits as Old

    assert Old is hslds.IsolatorLimits  # one class, importable from its old home
    old = Old(deflection=(0.5, 0.5, 0.2), force=0.1)
    assert np.array_equal(old.allowed_deflection, [0.5, 0.5, 0.2]) and old.force == 0.1
    full = old.broadcast(8)
    assert full.allowed_deflection.shape == full.allowed_force.shape == (8, 3)
    # no stroke given: the stroke is the allowed deflection; no rated load: None
    np.testing.assert_array_equal(full.allowed_stroke, full.allowed_deflection)
    assert full.rated_load is None
    d, f = old.arrays(8)
    assert np.all(f == 0.1) and np.all(d[:, 2] == 0.2)
    only_force = Old(force=1.0).broadcast(2)
    assert np.all(np.isinf(only_force.allowed_deflection))
    raises(lambda: Old(), "'limits'")
    raises(lambda: Old(deflection=1.0, allowed_deflection=1.0), "'deflection'",
           "'allowed_deflection'")
    raises(lambda: Old(allowed_deflection=1.0, allowed_stroke=0.5), "'limits.stroke'", ">=")
    raises(lambda: Old(rated_load=[1.0, -1.0], allowed_force=1.0), "'limits.rated_load'", "> 0")
    with pytest.raises(AttributeError):
        old.allowed_force = 2.0
    # the limits of a configuration are the same class, already per isolator
    from pathlib import Path

    cfg = hslds.load_config(Path(__file__).parents[1] / "examples" / "diesel_genset_20t.toml")
    assert isinstance(cfg.limits, Old)
    assert cfg.limits.allowed_stroke.shape == (8, 3) and cfg.limits.rated_load.shape == (8,)
    assert "<table>" in cfg.limits._repr_html_()
