"""``hslds optimize OPT.toml --out DIR``: the problem file, the report page, resumption."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import hslds
from hslds.cli import main
from hslds.design.problem import load_problem

EXAMPLES = Path(__file__).parents[1] / "examples"

PROBLEM = """
title = "small test problem"
system = "base.toml"

[variables]
l_hat = { low = 0.7, high = 1.0 }
H_z = { low = 0.0, high = 1.5 }

[search]
budget = 24
population = 12
seed = 1

[[objectives]]
type = "band-transmissibility"
band = [1.25, 2.5]
directions = ["z"]
method = "linear"

[[objectives]]
type = "swing-deflection"
rules = "LR"

[[constraints]]
type = "inclination-check"
rules = "LR"

[[constraints]]
type = "stroke"
band = [1.25, 2.5]
points = 6
rules = "LR"
at_most = 0.375
"""


@pytest.fixture()
def problem(tmp_path):
    base = (EXAMPLES / "optimize_paper_raft_base.toml").read_text()
    assert "num = 126" in base
    # a coarser grid for the report's transmissibility (the example's is 126 points)
    (tmp_path / "base.toml").write_text(base.replace("num = 126", "num = 26"))
    p = tmp_path / "opt.toml"
    p.write_text(PROBLEM)
    return p


def test_optimize_writes_the_report_and_a_config_the_other_commands_read(problem, tmp_path):
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["optimize", str(problem), "--out", str(out), "--quiet"])
    assert r.exit_code == 0, r.output
    for name in ("report.html", "chosen.toml", "front.csv", "evaluations.nc",
                 "optimize_state.json"):
        assert (out / name).is_file(), name
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64") == 3  # front, chosen T, inclination check
    assert "Inclination check: <span class='pass'>PASS</span>" in page
    assert "paper ELS" in page  # the paper's designs are the references
    m = re.search(r"chosen design (\d+): (.*)", r.output)
    assert m
    # chosen.toml is the chosen design, and hslds check / transmissibility accept it
    r2 = CliRunner().invoke(main, ["check", str(out / "chosen.toml")])
    assert r2.exit_code == 0 and "PASS" in r2.output, r2.output
    r3 = CliRunner().invoke(main, ["transmissibility", str(out / "chosen.toml"), "--format",
                                   "csv", "--out", str(out / "T.csv")])
    # it reads the file, writes T, and the chosen design passes its dynamic stroke check:
    # the peak deflections of the time-domain response over the operating band are
    # within the file's [limits] (the problem's stroke constraint takes the same engine's
    # nonlinear peak deflection, plus the LR swing offset, within the end stops)
    assert r3.exit_code == 0 and (out / "T.csv").stat().st_size > 0, r3.output
    assert "peak deflection" not in r3.output and "beyond stroke" not in r3.output, r3.output
    import tomllib

    import xarray as xr

    ds = xr.open_dataset(out / "evaluations.nc", engine="h5netcdf")
    i = int(m.group(1))
    layout = tomllib.loads((out / "chosen.toml").read_text())["layout"]
    assert layout["l_hat"] == float(ds["front_l_hat"][i])  # written to the last bit
    assert layout["H_z"] == float(ds["front_H_z"][i])
    assert ds.sizes["evaluation"] == 24
    ds.close()
    # the same command again continues from the state file: a larger budget extends it
    r4 = CliRunner().invoke(main, ["optimize", str(problem), "--out", str(out), "--quiet",
                                   "--budget", "36"])
    assert r4.exit_code == 0, r4.output
    state = json.loads((out / "optimize_state.json").read_text())
    assert sum(len(g["errors"]) for g in state["generations"]) == 36


def test_chosen_config_is_the_chosen_design(problem, tmp_path):
    prob = load_problem(problem)
    front = hslds.optimize_design(prob.variables, prob.objectives, prob.constraints,
                                  budget=24, population=12, seed=1, template=prob.template)
    i = front.best()
    path = front.to_config(i, tmp_path / "c.toml")
    ref = prob.template(**front.designs[i])
    got = hslds.load_config(path).system
    for a, b in zip(ref.arrays, got.arrays, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("edit, match", [
    (lambda t: t.replace('system = "base.toml"', 'system = "nothere.toml"'), "system"),
    (lambda t: t.replace('type = "swing-deflection"', 'type = "swing"'), "objectives.1..type"),
    (lambda t: t.replace("budget = 24", "budget = 24\ncolour = 1"), "search.colour"),
    (lambda t: t.replace('band = [1.25, 2.5]', 'band = [2.5, 1.25]'), "band"),
    (lambda t: t.replace('l_hat = { low = 0.7, high = 1.0 }',
                         'l_hat = { low = 0.7, high = 1.0, step = 2 }'), "variables.l_hat"),
])
def test_bad_problem_is_one_line_exit_2(problem, tmp_path, edit, match):
    problem.write_text(edit(PROBLEM))
    r = CliRunner().invoke(main, ["optimize", str(problem), "--out", str(tmp_path / "o"),
                                  "--quiet"])
    assert r.exit_code == 2, r.output
    assert re.search(match, r.output), r.output
    assert "Traceback" not in r.output


def test_example_problems_load():
    for path in sorted(EXAMPLES.glob("optimize_*.toml")):
        if path.name.endswith("_base.toml"):
            continue
        prob = load_problem(path)
        assert prob.objectives and prob.variables


def test_a_problem_files_stroke_shares_the_band_objectives_time_integrations(monkeypatch):
    # the example's stroke constraint has the band, points and protocols of its T_z
    # objective: one steady-state time integration per protocol and design serves both
    # (they were keyed by two excitation objects, one per function, and integrated twice)
    import hslds.analysis.forced_response as fr
    from hslds.design.evaluate import evaluate_design

    prob = load_problem(EXAMPLES / "optimize_paper_raft.toml")
    calls = []
    real = fr.transmissibility

    def counting(*args, **kw):
        calls.append(kw.get("protocol"))
        return real(*args, **kw)

    monkeypatch.setattr(fr, "transmissibility", counting)
    values, error = evaluate_design({**prob.objectives, **prob.constraints},
                                    {"l_hat": 0.81234, "H_z": 0.4321, "D_r": 0.6543})
    assert error is None, error
    assert sorted(calls) == ["rest", "sweep-down", "sweep-up"]
