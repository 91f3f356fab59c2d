"""The ``hslds`` command line: every command, every class of user error, Ctrl-C.

``reproduce`` runs on small fake figures built here (the registry ``FIGURES`` is
monkeypatched; worker processes are forked, so they see the fakes); the real Figs. 2-13
are the job of ``make reproduce``. The analysis commands run the real library on tiny
configurations whose answers are known in closed form.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import hslds
import hslds.paper.figures as figures_pkg
from hslds.cli import FIGURE_NUMBERS, main
from hslds.cli.render import csv_rows
from hslds.paper.figures import Claim, FigureResult
from hslds.plotting import new_axes, style_context

SUFFIXES = ("png", "svg", "csv", "nc", "json")


def _netcdf_engine_fallback(monkeypatch):
    """FigureResult.save writes NetCDF with engine="h5netcdf", which needs h5py.

    Where h5py is missing (it is not among the declared dependencies) the test routes
    those writes to xarray's scipy engine, so these tests check the CLI, not that gap.
    """
    try:
        import h5py  # noqa: F401
    except ImportError:
        original = xr.Dataset.to_netcdf

        def to_netcdf(self, path=None, *args, engine=None, **kwargs):
            return original(self, path, *args,
                            engine="scipy" if engine == "h5netcdf" else engine, **kwargs)

        monkeypatch.setattr(xr.Dataset, "to_netcdf", to_netcdf)


@pytest.fixture(autouse=True)
def _netcdf(monkeypatch):
    _netcdf_engine_fallback(monkeypatch)


# ------------------------------------------------------------------------ fake figures
CALLS = []


class _InterruptedSave(FigureResult):
    """A figure interrupted (Ctrl-C) half-way through writing its files."""

    def save(self, out_dir):
        os.makedirs(out_dir, exist_ok=True)
        self.figure.savefig(os.path.join(out_dir, f"{self.stem}.png"))
        raise KeyboardInterrupt


def _wait_for(condition, timeout=120.0, what="condition"):
    """Poll ``condition`` until true: an event, not a guessed duration, so that a loaded
    2-core machine (shared by several test runs) only makes the test slower, never wrong;
    the generous timeout only bounds a run whose event never comes."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def _write_atomic(path, text):
    """Readers polling for ``path`` never see it empty or half-written."""
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def fake_figure(number, *, sleep=0.0, raise_on_call=None, error=None, pid_dir=None,
                interrupt_in_save=False, wait_for=None):
    """A figure function: a line plot, a one-variable dataset and two claims.

    ``pid_dir``: write ``figNN.pid`` (the worker's PID) there when the figure starts.
    ``wait_for``: a condition (e.g. other figures' files written) the figure waits for
    before it goes on (to its ``error``, if any).
    """

    def figure_function():
        if pid_dir is not None:
            _write_atomic(os.path.join(pid_dir, f"fig{number:02d}.pid"), str(os.getpid()))
        if wait_for is not None:
            _wait_for(wait_for, what=f"the condition of fake Fig. {number}")
        CALLS.append(number)
        if raise_on_call is not None and len(CALLS) == raise_on_call:
            raise KeyboardInterrupt
        time.sleep(sleep)
        if error is not None:
            raise error
        x = np.linspace(0.05, 3.0, 40)
        with style_context():
            fig, ax = new_axes()
            ax.plot(x, 10 * np.log10(x) * number)
            ax.set_xlabel(r"$\Omega$")
        data = xr.Dataset({"T": ("omega", 10 * np.log10(x) * number, {"units": "dB"})},
                          coords={"omega": x})
        claims = [Claim(f"fig{number:02d}.a", f"statement a{number}", paper=f"{number}.0 %",
                        ours=f"{number}.25 %", verdict="reproduced", difference="+0.25",
                        protocol="rest"),
                  Claim(f"fig{number:02d}.b", f"statement b{number}", paper="12 %",
                        ours=f"{number + 10} %", verdict="differs", explanation="PHYSICS.md",
                        difference=f"{number - 2:+d}")]
        cls = _InterruptedSave if interrupt_in_save else FigureResult
        return cls(number, f"Fake figure {number}", f"Caption {number}", fig, data,
                   claims, {"worker_pid": os.getpid()})

    return figure_function


@pytest.fixture
def fakes(monkeypatch):
    """Replace the registry by fakes: ``fakes({2: dict(...), ...})``."""
    CALLS.clear()

    def install(spec):
        registry = {n: fake_figure(n, **kw) for n, kw in spec.items()}
        monkeypatch.setattr(figures_pkg, "FIGURES", registry)
        return registry

    return install


def run(args, **kw):
    return CliRunner().invoke(main, [str(a) for a in args], **kw)


def one_error_line(result, code=2):
    """The command failed with ``code`` and exactly one non-empty line on stderr."""
    assert result.exit_code == code, (result.exit_code, result.output, result.exception)
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, result.stderr
    return lines[0]


def assert_figure_files_intact(out, number):
    import matplotlib.image as mpimg

    stem = out / f"fig{number:02d}"
    for suffix in SUFFIXES:
        assert stem.with_suffix("." + suffix).stat().st_size > 0
    assert mpimg.imread(stem.with_suffix(".png")).shape[0] > 100
    meta = json.loads(stem.with_suffix(".json").read_text())
    assert meta["number"] == number and len(meta["claims"]) == 2
    with xr.open_dataset(stem.with_suffix(".nc")) as ds:
        assert ds.attrs["figure"] == number
        np.testing.assert_allclose(ds["T"].values[-1], 10 * np.log10(3.0) * number)
    assert stem.with_suffix(".csv").read_text().splitlines()[0] == "omega,T"


# --------------------------------------------------------------------------- surface
def test_help_lists_every_command_and_python_m_works():
    res = run(["--help"])
    assert res.exit_code == 0
    for command in ("reproduce", "modes", "statics", "check", "transmissibility"):
        assert command in res.stdout
    for command in ("reproduce", "modes", "statics", "check", "transmissibility"):
        sub = run([command, "--help"])
        assert sub.exit_code == 0 and "Usage: hslds " + command in sub.stdout
    proc = subprocess.run([sys.executable, "-m", "hslds", "--version"], capture_output=True,
                          text=True, timeout=60, check=False)
    assert proc.returncode == 0 and proc.stdout.strip() == f"hslds, version {hslds.__version__}"


# ------------------------------------------------------------------------- reproduce
def test_reproduce_serial_writes_every_file_and_the_report(fakes, tmp_path):
    fakes({2: {}, 3: {}, 4: {}})
    out = tmp_path / "out"
    res = run(["reproduce", "--out", out, "--jobs", 1, "-f", "2-4"])
    assert res.exit_code == 0, res.output
    for n in (2, 3, 4):
        assert_figure_files_intact(out, n)
        assert f"fig{n:02d}" in res.stdout
    report = (out / "report.html").read_text()
    for n in (2, 3, 4):  # the numbers of this run's results, not copies
        assert f"{n}.25 %" in report and f"{n + 10} %" in report and f"Caption {n}" in report
    summary = json.loads((out / "run.json").read_text())
    assert summary["verdicts"] == {"reproduced": 3, "differs": 3, "not reproduced": 0}
    assert sorted(summary["timings"]) == ["2", "3", "4"] and summary["jobs"] == 1
    assert [c["ours"] for c in summary["claims"]][:2] == ["2.25 %", "12 %"]
    # not a terminal: no progress bar (tqdm draws with carriage returns)
    assert "\r" not in res.output and "fig/s" not in res.output
    assert sorted(p.name for p in out.glob("*.part")) == []


def test_reproduce_parallel_uses_worker_processes(fakes, tmp_path):
    # each figure waits until two workers have started one (a barrier, not a sleep: on a
    # loaded machine one quick worker could otherwise take all four before the other runs)
    pids = tmp_path / "pids"
    pids.mkdir()

    def two_workers():
        return len({p.read_text() for p in pids.glob("fig*.pid")}) >= 2

    fakes({n: {"pid_dir": str(pids), "wait_for": two_workers} for n in (2, 3, 4, 5)})
    out = tmp_path / "out"
    res = run(["reproduce", "-o", out, "-j", 2, "-f", "2-5"])
    assert res.exit_code == 0, res.output
    for n in (2, 3, 4, 5):
        assert_figure_files_intact(out, n)
    workers = {t["worker"] for t in json.loads((out / "run.json").read_text())["timings"].values()}
    assert len(workers) == 2 and os.getpid() not in workers


def test_reproduce_figure_selection_and_quiet(fakes, tmp_path):
    fakes({n: {} for n in FIGURE_NUMBERS})
    out = tmp_path / "out"
    res = run(["reproduce", "--figure", "3,5", "-f", "7", "--out", out, "-j", 1, "--quiet"])
    assert res.exit_code == 0 and res.stdout == ""
    assert sorted(p.name for p in out.glob("*.png")) == ["fig03.png", "fig05.png", "fig07.png"]
    assert sorted(CALLS) == [3, 5, 7]
    # default: every figure 2-13; those complete from the first run are reused
    CALLS.clear()
    res = run(["reproduce", "--out", out, "-j", 1])
    assert res.exit_code == 0 and sorted(CALLS) == [n for n in FIGURE_NUMBERS if n not in (3, 5, 7)]
    assert len(list(out.glob("fig*.png"))) == 12
    assert "fig05  reused" in res.stdout and "3 reused" in res.stdout.splitlines()[-1]
    CALLS.clear()
    res = run(["reproduce", "--out", out, "-j", 1, "--force", "--quiet"])
    assert res.exit_code == 0 and sorted(CALLS) == list(FIGURE_NUMBERS)


def test_a_failing_figure_does_not_stop_the_others(fakes, tmp_path):
    fakes({2: {}, 3: {"error": RuntimeError("solver diverged")}, 4: {}})
    out = tmp_path / "out"
    res = run(["reproduce", "--out", out, "--jobs", 1, "-f", "2-4"])
    assert res.exit_code == 1
    assert_figure_files_intact(out, 2)
    assert_figure_files_intact(out, 4)
    assert not (out / "fig03.png").exists()
    assert "RuntimeError: solver diverged" in (out / "fig03.error.txt").read_text()
    assert "fig03  FAILED: RuntimeError: solver diverged" in res.stderr
    report = (out / "report.html").read_text()
    assert "solver diverged" in report and 'id="fig02"' in report and 'id="fig03"' not in report


@pytest.mark.parametrize("jobs", [1, 2])
def test_keyboard_interrupt_keeps_finished_figures_and_exits_130(fakes, tmp_path, jobs):
    out = tmp_path / "out"
    if jobs == 1:  # the third figure computed raises, whichever it is
        fakes({n: {"raise_on_call": 3} for n in (2, 3, 4, 5)})
    else:  # forked workers do not share CALLS: Fig. 2 (scheduled last) raises once the
        # other three are written (an event: however loaded the machine, they are done)
        def others_written():
            return all((out / f"fig{n:02d}.json").exists() for n in (3, 4, 5))

        fakes({2: {"wait_for": others_written, "error": KeyboardInterrupt()}, 3: {}, 4: {},
               5: {}})
    res = run(["reproduce", "--out", out, "--jobs", jobs, "-f", "2-5"])
    line = one_error_line(res, code=130)
    finished = sorted(int(p.stem[3:]) for p in out.glob("fig*.json"))
    assert len(finished) == (2 if jobs == 1 else 3)
    for n in finished:
        assert_figure_files_intact(out, n)
        assert f"fig{n:02d}" in line
    assert "interrupted" in line and "report.html not written" in line
    assert not (out / "report.html").exists()
    assert list(out.glob("*.part")) == []


def _alive(pid: int) -> bool:
    """The process exists and is not a zombie (a container's init may not reap them)."""
    try:
        with open(f"/proc/{pid}/status") as fh:
            return "\nState:\tZ" not in fh.read()
    except FileNotFoundError:
        return False


def _start_background_run(tmp_path, out, pid_dir, figures="2-5"):
    """``hslds reproduce -j 2`` on fakes in a new session: Figs. 4 and 5 quick, Figs. 2
    and 3 sleep 600 s in the workers after writing their PID to ``pid_dir``."""
    pid_dir.mkdir(exist_ok=True)
    script = tmp_path / "run_fakes.py"
    script.write_text(textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(os.path.dirname(__file__))!r})
        import pytest
        import test_cli as t
        import hslds.paper.figures as F
        mp = pytest.MonkeyPatch()
        t._netcdf_engine_fallback(mp)
        slow = dict(sleep=600, pid_dir={str(pid_dir)!r})
        F.FIGURES = {{4: t.fake_figure(4), 5: t.fake_figure(5),
                      2: t.fake_figure(2, **slow), 3: t.fake_figure(3, **slow)}}
        from hslds.cli import main
        main(["reproduce", "--out", sys.argv[1], "--jobs", "2", "-f", {figures!r}],
             prog_name="hslds")
    """))
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, str(script), str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, env=env)
    workers = []

    def slow_figures_running():
        if proc.poll() is not None:
            raise AssertionError(f"the run ended early: {proc.communicate()}")
        pids = sorted(pid_dir.glob("fig0[23].pid"))
        if len(pids) < 2 or not all(p.read_text() for p in pids):
            return False
        workers[:] = [int(p.read_text()) for p in pids]
        return (out / "fig04.json").exists() and (out / "fig05.json").exists()

    try:
        _wait_for(slow_figures_running, 300, what="Figs. 4, 5 written and Figs. 2, 3 running")
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    return proc, workers


def _finish(proc, sig, *, group):
    """Send ``sig`` (to the process group or the parent only); stdout, stderr."""
    try:
        if group:
            os.killpg(proc.pid, sig)
        else:
            os.kill(proc.pid, sig)
        return proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


@pytest.mark.parametrize("sig, group", [(signal.SIGINT, True), (signal.SIGTERM, False),
                                        (signal.SIGTERM, True)])
def test_interrupt_stops_workers_keeps_finished_files_one_line(tmp_path, sig, group):
    """Ctrl-C from a terminal (SIGINT to the group), SIGTERM to the parent alone or to the
    group, during a parallel run: exit 130, one line, no traceback, the workers gone,
    finished figures intact, nothing of the unfinished ones under a final name."""
    out = tmp_path / "out"
    proc, workers = _start_background_run(tmp_path, out, tmp_path / "pids")
    stdout, stderr = _finish(proc, sig, group=group)
    assert proc.returncode == 130, stderr
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert "interrupted" in lines[0] and "fig04, fig05" in lines[0]
    for n in (4, 5):
        assert_figure_files_intact(out, n)
    assert not list(out.glob("fig02.*")) and not list(out.glob("fig03.*"))
    assert not (out / "report.html").exists()
    assert not list(out.glob(".tmp-*")) and not list(out.glob("*.part"))
    _wait_for(lambda: not any(_alive(p) for p in workers), 120, "the workers to end")
    # the lock was released: the next run goes ahead and reuses Figs. 4 and 5
    manifest = json.loads((out / "manifest.json").read_text())["figures"]
    assert sorted(manifest) == ["4", "5"]


def test_workers_die_with_a_killed_parent_and_its_lock_is_stale(tmp_path, fakes):
    """SIGKILL to the parent alone (no chance to clean up): the workers die with it
    (PR_SET_PDEATHSIG); the lock it left is stale and the next run takes it over."""
    out = tmp_path / "out"
    proc, workers = _start_background_run(tmp_path, out, tmp_path / "pids")
    _finish(proc, signal.SIGKILL, group=False)
    _wait_for(lambda: not any(_alive(p) for p in workers), 120, "the workers to die")
    assert (out / ".hslds-reproduce.lock").exists()  # left behind, held by no one
    fakes({n: {} for n in (2, 3, 4, 5)})
    res = run(["reproduce", "--out", out, "-j", 1, "-f", "2-5"])
    assert res.exit_code == 0, res.output
    # Figs. 4 and 5 were complete (in the manifest): reused; 2 and 3 computed now
    assert sorted(CALLS) == [2, 3] and "2 reused" in res.stdout
    assert not (out / ".hslds-reproduce.lock").exists()


def test_a_second_run_into_a_directory_in_use_is_refused(tmp_path, fakes):
    out = tmp_path / "out"
    proc, workers = _start_background_run(tmp_path, out, tmp_path / "pids")
    try:
        fakes({2: {}})
        line = one_error_line(run(["reproduce", "--out", out, "-f", "2", "-j", 1]))
        assert f"in use by another hslds reproduce (PID {proc.pid};" in line
        assert "choose another --out" in line and CALLS == []
    finally:
        _finish(proc, signal.SIGINT, group=True)


def test_interrupt_while_a_figure_is_being_written_leaves_no_final_file(fakes, tmp_path):
    # Ctrl-C after the figure wrote some of its files: none of them under a final name
    fakes({2: {}, 3: {"interrupt_in_save": True}})
    out = tmp_path / "out"
    res = run(["reproduce", "--out", out, "-j", 1, "-f", "2,3"])
    line = one_error_line(res, code=130)
    assert "figures written to" in line
    written = sorted(p.name for p in out.iterdir())
    assert all(not name.startswith("fig03") for name in written), written
    assert not any(name.startswith(".tmp") or name.endswith(".part") for name in written)


def test_a_rerun_reuses_complete_figures_for_the_same_version_only(fakes, tmp_path,
                                                                  monkeypatch):
    fakes({2: {}, 3: {}})
    out = tmp_path / "out"
    assert run(["reproduce", "--out", out, "-j", 1, "-f", "2,3"]).exit_code == 0
    CALLS.clear()
    res = run(["reproduce", "--out", out, "-j", 1, "-f", "2,3"])
    assert res.exit_code == 0 and CALLS == [] and "fig02  reused" in res.stdout
    assert "2.25 %" in (out / "report.html").read_text()  # the report still has it
    assert json.loads((out / "run.json").read_text())["reused"] == [2, 3]
    # a file changed since (here: Fig. 3's data): that figure is recomputed
    (out / "fig03.csv").write_text("omega,T\n")
    CALLS.clear()
    assert run(["reproduce", "--out", out, "-j", 1, "-f", "2,3"]).exit_code == 0
    assert CALLS == [3]
    # another hslds version: every figure recomputed
    monkeypatch.setattr(hslds, "__version__", hslds.__version__ + ".post1")
    CALLS.clear()
    assert run(["reproduce", "--out", out, "-j", 1, "-f", "2,3", "-q"]).exit_code == 0
    assert sorted(CALLS) == [2, 3]


def test_run_figures_from_python_prints_nothing_and_reports_events(fakes, tmp_path, capsys):
    from hslds.paper.reproduce import FigureRun, run_figures
    from hslds.results import Interrupted

    fakes({2: {}, 3: {"error": RuntimeError("boom")}, 4: {}})
    events = []
    run_ = run_figures([2, 3, 4], tmp_path, jobs=1, progress=events.append)
    assert isinstance(run_, FigureRun) and capsys.readouterr() == ("", "")
    assert sorted(run_.written) == [2, 4] and run_.failures == {3: "RuntimeError: boom"}
    assert run_.status == "partial" and not run_.success and run_.report.exists()
    assert [r.number for r in run_.results] == [2, 4]
    kinds = sorted((e.kind, e.number) for e in events if e.number is not None)
    assert kinds == [("done", 2), ("done", 4), ("failed", 3)]
    assert max(e.done for e in events) == 3 and {e.total for e in events} == {3}
    with pytest.raises(ValueError, match="'numbers' contains 14"):
        run_figures([14], tmp_path)
    with pytest.raises(ValueError, match="'jobs' = 0"):
        run_figures([2], tmp_path, jobs=0)
    fakes({2: {"error": KeyboardInterrupt()}})
    with pytest.raises(Interrupted) as info:
        run_figures([2], tmp_path, jobs=1, force=True)
    assert info.value.partial.interrupted and info.value.partial.written == []


@pytest.mark.parametrize("value", ["14", "1", "0", "x", "5-3", "2,99"])
def test_bad_figure_number(value, tmp_path):
    line = one_error_line(run(["reproduce", "--figure", value, "--out", tmp_path]))
    assert line.startswith("hslds reproduce: error:")
    assert "'--figure'" in line and "2-13" in line
    bad = value.split(",")[-1]
    assert repr(bad) in line or f" {bad} " in line


@pytest.mark.parametrize("value", ["0", "-2", "two"])
def test_bad_jobs(value, tmp_path):
    line = one_error_line(run(["reproduce", "--jobs", value, "--out", tmp_path]))
    assert "'--jobs'" in line and value in line


def test_unavailable_figure_is_a_clear_failure(fakes, tmp_path):
    fakes({2: {}})
    line = one_error_line(run(["reproduce", "-f", "6", "--out", tmp_path]), code=1)
    assert "'--figure' = 6" in line and "available: 2" in line
    # all figures requested, some missing: the others are made, the run says which failed
    res = run(["reproduce", "--out", tmp_path, "-j", 1])
    assert res.exit_code == 1 and (tmp_path / "fig02.png").exists()
    assert "fig13  not available" in res.stderr
    assert "11 figure(s) failed" in res.stderr.splitlines()[-1]
    assert "Fig. 13: <span class=error>not available" in (tmp_path / "report.html").read_text()


def test_progress_bar_only_on_a_terminal(monkeypatch):
    from hslds.cli._app import show_progress

    assert show_progress(quiet=False) is False  # pytest captures: not a terminal
    monkeypatch.setattr(sys.stdout, "isatty", lambda: True, raising=False)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert show_progress(quiet=False) is True
    assert show_progress(quiet=True) is False


# -------------------------------------------------------------- a user's own system
PAPER_ELS = """
units = "paper"
[layout]
type = "paper-raft"
l_hat = 1.0
[excitation]
type = "paper-vertical"
[limits]
rated_load = 0.125
allowed_deflection = [0.2, 0.2, 0.2]
allowed_force = [0.1, 0.1, 0.25]
[analysis.frequency]
start = 0.5
stop = 2.0
num = 4
"""

# four linear isolators under a 1 t box: vertical mode sqrt(4 k_z / m) = 40 rad/s
SI_BOX = """
units = "SI"
[body]
mass = 1000.0
moments = [100.0, 200.0, 250.0]
[isolator_models.m]
law.x = { type = "linear", k = 1.0e5 }
law.y = { type = "linear", k = 1.0e5 }
law.z = { type = "linear", k = 4.0e5 }
""" + "".join(f"""
[[isolators]]
model = "m"
position = [{x}, {y}, -0.2]
""" for x, y in ((1.0, 0.5), (1.0, -0.5), (-1.0, 0.5), (-1.0, -0.5)))


@pytest.fixture
def configs(tmp_path):
    paths = {}
    for name, text in (("els", PAPER_ELS), ("box", SI_BOX)):
        paths[name] = tmp_path / f"{name}.toml"
        paths[name].write_text(text)
    return paths


def test_modes_table_csv_json_and_out_file(configs, tmp_path):
    import csv

    # paper units: the ELS vertical mode is at Omega = 1 (PHYSICS.md section 1)
    res = run(["modes", configs["els"]])
    assert res.exit_code == 0 and "Omega" in res.stdout
    rows = list(csv.DictReader(csv_rows(run(["modes", configs["els"], "-F", "csv"]).stdout)))
    z = [r for r in rows if r["dominant"] == "z"]
    assert len(rows) == 6 and len(z) == 1 and float(z[0]["Omega"]) == pytest.approx(1, abs=1e-12)
    assert float(z[0]["energy_z [%]"]) == pytest.approx(100.0)
    # SI: omega = sqrt(4 k_z / m) = 40 rad/s, f = 40 / 2 pi Hz
    out = tmp_path / "modes.json"
    res = run(["modes", configs["box"], "--out", out])  # format from the suffix
    assert res.exit_code == 0 and res.stdout == ""
    doc = json.loads(out.read_text())
    z = [r for r in doc["rows"] if r["dominant"] == "z"][0]
    assert z["omega [rad/s]"] == pytest.approx(40.0, rel=1e-12)
    assert z["f [Hz]"] == pytest.approx(40.0 / (2 * np.pi), rel=1e-12)
    assert doc["units"] == "SI" and len(doc["rows"]) == 6


@pytest.mark.parametrize("command", ["modes", "statics", "check", "transmissibility"])
def test_missing_config_file(command, tmp_path):
    missing = tmp_path / "nope.toml"
    line = one_error_line(run([command, missing]))
    assert "nope.toml" in line and "does not exist" in line and "'CONFIG'" in line


@pytest.mark.parametrize("command", ["modes", "statics", "check", "transmissibility"])
@pytest.mark.parametrize("edit, expect", [
    (("l_hat = 1.0", "l_hat = 1.5"), ("layout.l_hat", "1.5", "(0, 1]")),
    (("l_hat = 1.0", "l_hat = 1.0\nH_zz = 1.0"), ("layout.H_zz", "not allowed", "'H_z'")),
    (("[limits]", "[limits\n"), ("not valid TOML",)),
])
def test_bad_config_field_is_one_line_naming_it(command, edit, expect, configs):
    path = configs["els"]
    path.write_text(PAPER_ELS.replace(*edit))
    line = one_error_line(run([command, path]))
    assert line.startswith(f"hslds {command}: error: ") and str(path) in line
    for word in expect:
        assert word in line


def test_bad_output_format_and_missing_argument(configs):
    line = one_error_line(run(["modes", configs["els"], "--format", "xml"]))
    assert "'--format'" in line and "'xml'" in line and "'table', 'csv', 'json'" in line
    line = one_error_line(run(["modes"]))
    assert "Missing argument 'CONFIG'" in line
    line = one_error_line(run(["statics", configs["els"], "--load", "1,2,3"]))
    assert "'--load'" in line and "'1,2,3'" in line and "6 numbers" in line


def test_library_value_error_becomes_one_line(configs, monkeypatch):
    # whatever the analysis rejects reaches the user as its one-line message, exit 2
    def rejecting(*args, **kwargs):
        raise ValueError("parameter 'load' = [1e9]: exceeds what the isolators carry")

    for name, command in (("static_equilibrium", ["statics", "--load", "0,0,1e9,0,0,0"]),
                          ("inclination_check", ["check"]),
                          ("transmissibility", ["transmissibility"])):
        monkeypatch.setitem(vars(hslds), name, rejecting)  # bypasses the lazy import
        line = one_error_line(run([command[0], configs["els"], *command[1:]]))
        assert "parameter 'load' = [1e9]: exceeds what the isolators carry" in line


def test_statics_matches_the_els_closed_form(configs):
    # PHYSICS.md section 2, full-model ELS statics: z = F_z, x = F_x (1 + a_z^2 / a_x^2),
    # beta = a_z F_x / a_x^2, with a_x = 1, a_z = H_z h_c = 0.07 (Table 1)
    pytest.importorskip("hslds.solvers.statics", reason="statics solver not installed")
    Fx, Fz, a_z = 0.01, 0.02, 0.07
    res = run(["statics", configs["els"], "--load", f"{Fx},0,{Fz},0,0,0", "-F", "json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    q = {r["quantity"]: r["value"] for r in doc["rows"]}
    assert doc["converged"] is True and doc["stability"] == "stable"
    assert q["q.z"] == pytest.approx(Fz, rel=1e-9)
    assert q["q.x"] == pytest.approx(Fx * (1 + a_z**2), rel=1e-9)
    assert q["q.beta"] == pytest.approx(a_z * Fx, rel=1e-9)
    # every isolator's z force (law only, 1/8 of the ELS stiffness) balances F_z in sum
    fz = [v for k, v in q.items() if k.endswith(".force_z")]
    assert len(fz) == 8 and sum(fz) == pytest.approx(Fz, rel=1e-9)
    table = run(["statics", configs["els"], "--load", f"{Fx},0,{Fz},0,0,0"]).stdout
    assert "status: converged" in table and "u_z [l_c]" in table
    # units from the system: the paper's for this file, SI for the box
    assert doc["load_units"] == "8 k_z l_c (forces), 8 k_z l_c^2 (moments)"
    si = json.loads(run(["statics", configs["box"], "--load", "0,0,-10,0,0,0", "-F",
                         "json"]).stdout)
    assert si["load_units"] == "N (forces), N m (moments)"
    assert {r["unit"] for r in si["rows"] if r["quantity"].startswith("q.")} == {"m", "rad"}
    line = one_error_line(run(["statics", configs["els"]]))
    assert "'--load' is missing" in line


def test_statics_under_roll_is_eq9_load_on_the_els(configs):
    # paper Eq. (9): F_x = G sin(rho), F_z = G (1 - cos rho); G = 8 x rated_load 0.125 = 1;
    # then the ELS closed form of PHYSICS.md section 2 (a_x = 1, a_z = 0.07)
    pytest.importorskip("hslds.analysis.swing", reason="swing loads not installed")
    rho = np.deg2rad(10.0)
    Fx, Fz = np.sin(rho), 1 - np.cos(rho)
    res = run(["statics", configs["els"], "--roll", "10", "-F", "json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    q = {r["quantity"]: r["value"] for r in doc["rows"]}
    assert doc["weight"] == pytest.approx(1.0) and doc["roll_deg"] == 10.0
    np.testing.assert_allclose(doc["load"], [Fx, 0, Fz, 0, 0, 0], rtol=1e-12, atol=1e-15)
    assert q["q.z"] == pytest.approx(Fz, rel=1e-9)
    assert q["q.x"] == pytest.approx(Fx * (1 + 0.07**2), rel=1e-9)
    # at 30 deg the x deflection 0.5 exceeds the config's allowed stroke 0.2: flagged, exit 1
    res = run(["statics", configs["els"], "--roll", "30"])
    assert res.exit_code == 1 and "status: beyond stroke" in res.stdout
    assert "no equilibrium within the stroke" in res.stderr
    line = one_error_line(run(["statics", configs["els"], "--roll", "95"]))
    assert "'roll'" in line and "95" in line and "(-90, 90)" in line
    line = one_error_line(run(["statics", configs["els"], "--roll", "5", "--weight", "-1"]))
    assert "'--weight' = -1.0" in line and "> 0" in line


def test_transmissibility_of_the_els_equals_the_linear_frequency_response(configs, tmp_path):
    # ELS (l_hat = 1) under Eq. (14): the time-domain T_z must equal the exact linear
    # transmissibility (issue 4 linear limit) within tol_db = 0.01 dB; the CLI prints
    # 0.01 dB (rounding adds up to 0.005 dB), so 0.015 dB allowed
    pytest.importorskip("hslds.analysis.forced_response", reason="dynamics not installed")
    from hslds.paper import standard_system, vertical_excitation

    out = tmp_path / "T.csv"
    res = run(["transmissibility", configs["els"], "--out", out])
    assert res.exit_code == 0, res.output
    import csv

    text = out.read_text()
    # the CSV keeps the summary: '#' lines above the header (issue 11.3)
    assert text.startswith("# Force transmissibility of") and "# status: converged" in text
    assert "# settings: tol_db 0.01, samples_per_period 16" in text
    rows = list(csv.DictReader(csv_rows(text)))
    omega = np.array([float(r["Omega"]) for r in rows])
    np.testing.assert_allclose(omega, np.linspace(0.5, 2.0, 4))
    ref = hslds.linear_transmissibility(standard_system(l_hat=1.0), vertical_excitation(), omega)
    np.testing.assert_allclose([float(r["T_z [dB]"]) for r in rows], ref.db[:, 2], atol=0.015)
    assert all(r["status"] == "converged" and r["period"] == "1" for r in rows)
    # no x, y force in Eq. (14): no reference, so no T_x, T_y (NaN in CSV, null in JSON)
    assert {r["T_x [dB]"] for r in rows} == {"nan"}
    doc = json.loads(run(["transmissibility", configs["els"], "-F", "json"]).stdout)
    assert doc["protocol"] == "rest" and doc["failed_points"] == 0
    assert [r["T_y [dB]"] for r in doc["rows"]] == [None] * 4


# ------------------------------------------------------------------ the docs' examples
DOCS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs")


def _doc_blocks(name, language):
    import re

    text = open(os.path.join(DOCS, name), encoding="utf-8").read()
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def _console_examples():
    examples = []
    for page in ("index.md", "cli.md", "reproduce.md"):
        for block in _doc_blocks(page, "console"):
            lines = block.splitlines()
            for k, ln in enumerate(lines):
                if ln.startswith("$ hslds"):
                    shown = lines[k + 1] if k + 1 < len(lines) else ""
                    examples.append((page, ln[2:].split("#")[0].strip(),
                                     shown if ": error: " in shown else None))
    return examples


def test_docs_console_examples_run(fakes, tmp_path, monkeypatch):
    """Every `$ hslds ...` line of the docs runs (reproduce on fake figures); a shown error
    line is exactly what the command prints."""
    import shlex
    import shutil

    fakes({n: {} for n in FIGURE_NUMBERS})
    repo = os.path.dirname(DOCS)
    shutil.copytree(os.path.join(repo, "examples"), tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    examples = _console_examples()
    assert len(examples) >= 10
    # pages repeat some commands: run each distinct one once
    examples = list({(cmd, err): (page, cmd, err) for page, cmd, err in examples}.values())
    for page, command, shown_error in examples:
        args = shlex.split(command)[1:]
        res = run(args)
        if shown_error:
            assert res.exit_code == 2 and res.stderr.strip() == shown_error, (page, command)
        elif args[:1] in (["check"], ["transmissibility"]):
            # a failing check, or peak deflections beyond the [limits] (the paper raft's
            # near its resonance), is an answer (exit 1), still printed or written
            wrote = "--out" in args and os.path.getsize(args[args.index("--out") + 1]) > 0
            assert res.exit_code in (0, 1) and (res.stdout or wrote), (page, command)
        else:
            assert res.exit_code == 0, (page, command, res.output)


def test_docs_python_example_runs(capsys):
    blocks = _doc_blocks("index.md", "python")
    assert len(blocks) == 1 and len(blocks[0].strip().splitlines()) == 6
    pytest.importorskip("hslds.analysis.forced_response", reason="dynamics not installed")
    exec(compile(blocks[0], "docs/index.md", "exec"), {})
    printed = capsys.readouterr().out
    assert "dominant" in printed and "(60, 3)" in printed


def test_check_margins_match_the_els_closed_form(configs):
    # ELS raft, G = 8 x 0.125 = 1. Heel rho: every isolator's local x deflection is
    # u_x = x - a_z beta = F_x = sin(rho) (PHYSICS.md section 2 closed form); trim phi:
    # u_y = F_y = sin(phi); z = F_z = 1 - cos(phi) lifts the raft, alpha = -2 a_z F_y / S
    # (S = a_y1^2 + a_y2^2) tilts it, so the most compressed isolator (|y| = a_y1) carries
    # 0.125 - (F_z - |alpha| a_y1) / 8 of the allowed 0.25.
    pytest.importorskip("hslds.analysis.inclination", reason="inclination check not installed")
    import csv

    res = run(["check", configs["els"], "-F", "csv"])
    assert res.exit_code == 1  # 15 deg heel needs 0.259 > allowed 0.2: fails
    assert "inclination check failed" in res.stderr
    rows = {r["case"]: r for r in csv.DictReader(csv_rows(res.stdout))}
    heel = rows["static heel +15"]
    assert float(heel["deflection utilisation [%]"]) == pytest.approx(
        100 * np.sin(np.deg2rad(15)) / 0.2, abs=0.051)
    assert heel["passed"] == "False" and heel["status"] == "beyond stroke"
    trim = rows["static trim +5"]
    phi = np.deg2rad(5)
    assert float(trim["deflection utilisation [%]"]) == pytest.approx(
        100 * np.sin(phi) / 0.2, abs=0.051)
    Fy, Fz, S = np.sin(phi), 1 - np.cos(phi), 2.4**2 + 1.2**2
    alpha = 2 * 0.07 * Fy / S
    assert float(trim["force utilisation [%]"]) == pytest.approx(
        100 * (0.125 - (Fz - alpha * 2.4) / 8) / 0.25, abs=0.051)
    assert trim["passed"] == "True" and len(rows) == 16
    table = run(["check", configs["els"], "--rules", "DNV-emergency", "--isolators"]).stdout
    assert "DNV Rules for Ships, Pt 4 Ch 1 Sec 3" in table and "min margin" in table
    line = one_error_line(run(["check", configs["els"], "--rules", "ABS"]))
    assert "'rules' = 'ABS'" in line and "'LR'" in line


def test_transmissibility_rows_round_non_periodic_points_to_their_spread():
    # "never false precision" (COMMON standards): at a non-periodic point T changes by
    # `spread` between RMS windows, so it gets no digit below the spread's leading one
    from types import SimpleNamespace

    from hslds.cli.dynamics import transmissibility_rows

    nan = float("nan")
    result = SimpleNamespace(
        omega=np.array([0.5, 1.0, 1.5, 2.0, 2.5]),
        db=np.array([[nan, nan, -3.14159], [1.23456, nan, -7.87654], [nan, nan, 12.3456],
                     [nan, nan, 5.55555], [nan, nan, -17.777]]),
        spread_db=np.array([[nan, nan, 0.002], [0.003, nan, 0.48], [nan, nan, 3.2],
                            [nan, nan, 27.0], [nan, nan, nan]]),
        periodic=np.array([True, False, False, False, False]),
        period=np.array([1, 0, 0, 0, 0]),
        statuses=("converged",) + ("not periodic",) * 4,
    )
    rows = transmissibility_rows(result, [("Omega", lambda w: w)])
    cols = ["Omega", "T_x", "T_y", "T_z", "spread", "resolution", "period", "status"]
    got = [dict(zip(cols, r, strict=True)) for r in rows]
    # periodic: 0.01 dB, the engine's accuracy target
    assert got[0]["T_z"] == -3.14 and got[0]["resolution"] == 0.01
    # spread 0.48 dB (the row's worst): 0.1 dB for every direction of the row
    assert got[1]["T_z"] == -7.9 and got[1]["T_x"] == 1.2 and got[1]["spread"] == 0.48
    assert got[1]["resolution"] == pytest.approx(0.1)
    # spread 3.2 dB: whole dB; 27 dB: tens of dB
    assert got[2]["T_z"] == 12.0 and got[2]["resolution"] == 1.0
    assert got[3]["T_z"] == 10.0 and got[3]["resolution"] == 10.0
    # not periodic and no spread known: whole dB, not 0.01
    assert got[4]["T_z"] == -18.0 and got[4]["resolution"] == 1.0
    # no reference (Eq. 14 has no F_x, F_y): NaN stays NaN, announced, not rounded away
    assert np.isnan(got[0]["T_x"]) and np.isnan(got[0]["T_y"])
    for r in got:
        for a in ("T_x", "T_y", "T_z"):
            if np.isfinite(r[a]):
                steps = r[a] / r["resolution"]
                assert abs(steps - round(steps)) < 1e-9, (r, a)


# ------------------------------------------------------------------ first run, warm-up
def test_warmup_record_says_when_the_solvers_must_compile(tmp_path, monkeypatch):
    from hslds import warmup

    monkeypatch.setattr(warmup, "_record_path", lambda: tmp_path / "hslds-warmup.json")
    state = warmup.compiled_state()
    assert not state.ready and not state.measured  # no record: a default guess
    assert state.estimate_s == sum(warmup.DEFAULT_ESTIMATE_S.values())
    # a real compilation (longer than loading the cache) is recorded with its time
    warmup._write_record({"statics": 12.0, "dynamics": 31.0},
                         {"statics": True, "dynamics": True})
    assert warmup.compiled_state().ready  # this venv's cache files exist
    # a kernel source edited since (numba's cache stamps change with it): stale again,
    # and the estimate is the time measured last
    monkeypatch.setattr(warmup, "_key", lambda: "another key")
    state = warmup.compiled_state(("dynamics",))
    assert not state.ready and state.measured and state.estimate_s == 31.0
    # a warm-up that only loaded the cache does not overwrite the measured time
    warmup._write_record({"dynamics": 0.4}, {"dynamics": True})
    assert warmup.compiled_state(("dynamics",)).ready
    assert json.loads((tmp_path / "hslds-warmup.json").read_text())["dynamics"][
        "compile_s"] == 31.0
    with pytest.raises(ValueError, match="'parts' contains 'hb'"):
        warmup.compiled_state(("hb",))


def test_first_run_announces_the_compilation_before_the_progress(configs, monkeypatch):
    from hslds import warmup

    calls = []
    monkeypatch.setattr(warmup, "compiled_state", lambda parts=warmup.PARTS: warmup.CompiledState(
        tuple(parts), False, 37.0, True))
    monkeypatch.setattr(warmup, "warm_up", lambda parts=warmup.PARTS, progress=None: (
        calls.append(tuple(parts)) or {p: 1.5 for p in parts}))
    res = run(["transmissibility", configs["els"], "-F", "csv"])
    assert res.exit_code == 0, res.output
    assert calls == [("dynamics",)]
    err = res.stderr.splitlines()
    assert err[0] == "compiling the solvers (one time, about 37 s)"
    assert err[1] == "solvers compiled in 1.5 s"
    quiet = run(["transmissibility", configs["els"], "-F", "csv", "--quiet"])
    assert "compiling" not in quiet.stderr
    res = run(["warmup"])
    assert res.exit_code == 0 and "about 37 s" in res.stdout and "done in" in res.stdout
    # the static commands compile the static solvers first too, and say so
    calls.clear()
    for command in (["statics", configs["els"], "--roll", "5"], ["check", configs["els"]]):
        res = run(command)
        assert res.stderr.splitlines()[:2] == ["compiling the solvers (one time, about 37 s)",
                                               "solvers compiled in 1.5 s"], command
    assert calls == [("statics",), ("statics",)]


def test_reproduce_announces_the_compilation_before_the_first_figure(fakes, tmp_path,
                                                                     monkeypatch):
    # issue 11.5: a fresh installation's first run says it compiles (and how long that
    # takes) before any figure starts, so no figure's time or the bar's ETA includes it
    from hslds import warmup

    calls = []
    monkeypatch.setattr(warmup, "compiled_state", lambda parts=warmup.PARTS: warmup.CompiledState(
        tuple(parts), False, 42.0, True))
    monkeypatch.setattr(warmup, "warm_up", lambda parts=warmup.PARTS, progress=None: (
        calls.append(("in process", tuple(parts))) or {p: 0.1 for p in parts}))
    monkeypatch.setattr(warmup, "warm_up_in_subprocess", lambda parts=warmup.PARTS: (
        calls.append(("subprocess", tuple(parts))) or {p: 0.1 for p in parts}))
    fakes({2: {}, 6: {}})
    res = run(["reproduce", "--out", tmp_path / "out", "-j", 1, "-f", "2,6"])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert lines[0] == "compiling the solvers (one time, about 42 s)"
    assert lines[1].startswith("solvers compiled in ") and lines[2].startswith("fig")
    # Fig. 6 is a dynamics figure: both parts, compiled in this process (one job)
    assert calls == [("in process", ("statics", "dynamics"))]
    quiet = run(["reproduce", "--out", tmp_path / "q", "-j", 1, "-f", "2", "--quiet"])
    assert quiet.exit_code == 0 and quiet.stdout == "" and "compiling" not in quiet.stderr


# ------------------------------------------------------------------ ship axes
EXAMPLES_DIR = os.path.join(os.path.dirname(DOCS), "examples")


def test_genset_heel_turns_about_its_fore_aft_axis_and_loads_y():
    # the genset declares x forward, y to port (issue 11.1): a 22.5 deg heel is
    # F = W (0, -sin 22.5, 1 - cos 22.5) with W = the rated loads summed (8 x 24517 N);
    # loaded along y the worst mount deflects 6.9 mm, not the 4.4 mm of a load along x
    genset = os.path.join(EXAMPLES_DIR, "diesel_genset_20t.toml")
    res = run(["statics", genset, "--roll", "22.5", "-F", "json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    W, rho = 8 * 24517.0, np.deg2rad(22.5)
    np.testing.assert_allclose(doc["load"], [0, -W * np.sin(rho), W * (1 - np.cos(rho)), 0, 0, 0],
                               rtol=1e-12, atol=1e-9)
    assert "forward +x" in doc["axes"] and "roll turns about the fore-aft axis x" in doc["axes"]
    uz = [r["value"] for r in doc["rows"] if r["quantity"].endswith("deflection_z")]
    assert max(abs(v) for v in uz) == pytest.approx(6.9e-3, abs=0.05e-3)
    # the same load put along x (the old behaviour) gives the 4.4 mm
    along_x = run(["statics", genset, "--load", f"{W * np.sin(rho)},0,{W * (1 - np.cos(rho))},"
                   "0,0,0", "-F", "json"])
    ux = [r["value"] for r in json.loads(along_x.stdout)["rows"]
          if r["quantity"].endswith("deflection_z")]
    assert max(abs(v) for v in ux) == pytest.approx(4.4e-3, abs=0.05e-3)
    # pitch turns about the athwartship axis y and loads x
    doc = json.loads(run(["statics", genset, "--pitch", "5", "-F", "json"]).stdout)
    assert doc["load"][0] == pytest.approx(W * np.sin(np.deg2rad(5))) and doc["load"][1] == 0
    # the table names the load's components and axes, and the ship axes
    table = run(["statics", genset, "--roll", "15"]).stdout
    assert f"load: Fx = 0, Fy = {-W * np.sin(np.deg2rad(15)):.6g}, Fz" in table and "[N]; Mx = 0" in table
    assert "load_axes: body axes x, y, z" in table and "starboard -y" in table
    text = run(["check", genset]).stdout
    assert "ship axes: forward +x (fore-aft), up +z, starboard -y" in text
    # every case of the check prints its load in body axes: a heel loads y, a trim x
    # (the same closed form, W = 196 136 N); the table lists them below the verdicts
    assert "Loads of the cases (body axes x, y, z;" in text
    import csv

    doc = run(["check", genset, "-F", "csv"]).stdout
    assert "# load_axes: body axes x, y, z;" in doc
    rows = {r["case"]: r for r in csv.DictReader(csv_rows(doc))}
    for case, heel, trim in (("static heel +15", 15.0, 0.0), ("static trim -5", 0.0, -5.0),
                             ("dynamic roll +22.5 + pitch +7.5", 22.5, 7.5)):
        r, p = np.deg2rad(heel), np.deg2rad(trim)
        # heel r about the fore-aft x, then trim p about the athwartship axis (x forward,
        # y to port): F = W (cos r sin p, -sin r, 1 - cos r cos p) (PHYSICS.md section 5)
        expect = W * np.array([np.cos(r) * np.sin(p), -np.sin(r), 1 - np.cos(r) * np.cos(p)])
        got = [float(rows[case][f"F{a} [N]"]) for a in "xyz"]
        np.testing.assert_allclose(got, expect, rtol=1e-12, atol=1e-8)


def test_roll_and_pitch_help_names_the_axes_and_undeclared_axes_warn(configs, tmp_path):
    help_text = " ".join(run(["statics", "--help"]).stdout.split())
    assert "about the ship's fore-aft axis" in help_text and "about the athwartship axis" in help_text
    assert "[axes] forward" in help_text
    # a raft of one's own without [axes]: the paper's axes, and a warning saying so
    res = run(["statics", configs["box"], "--roll", "5"])
    assert res.exit_code == 0
    warnings = [ln for ln in res.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warnings) == 1 and "no [axes] table" in warnings[0]
    # a declared [axes], or the paper layout: no warning
    declared = tmp_path / "box_axes.toml"
    declared.write_text(SI_BOX.replace('units = "SI"', 'units = "SI"\n[axes]\nforward = "+x"\n'
                                       'up = "+z"'))
    assert "warning" not in run(["statics", declared, "--roll", "5"]).stderr
    assert "warning" not in run(["statics", configs["els"], "--roll", "5"]).stderr


# ------------------------------------------------------------------ implausible input
def test_implausible_config_warns_on_stderr_and_in_the_summary(tmp_path):
    genset = open(os.path.join(EXAMPLES_DIR, "diesel_genset_20t.toml")).read()
    tonnes = tmp_path / "tonnes.toml"
    tonnes.write_text(genset.replace("mass = 20000.0", "mass = 20.0"))
    res = run(["check", tonnes])
    # still an answer (the rules pass for this mass), no longer the same output: the
    # stderr says what is implausible, one "warning:" line each
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert lines and all(ln.startswith("warning: ") for ln in lines)
    assert any("static deflection" in ln for ln in lines)
    assert any("'limits.rated_load'" in ln and "ratio 1000" in ln for ln in lines)
    doc = json.loads(run(["check", tonnes, "-F", "json"]).stdout)
    assert any("static deflection" in w for w in doc["warnings"])
    csv_text = run(["modes", tonnes, "-F", "csv"]).stdout
    assert any(ln.startswith("# warning: ") for ln in csv_text.splitlines())
    # the right file: no warning at all
    right = run(["check", os.path.join(EXAMPLES_DIR, "diesel_genset_20t.toml")])
    assert right.stderr == ""


def test_impossible_config_is_one_line_exit_2(tmp_path):
    genset = open(os.path.join(EXAMPLES_DIR, "diesel_genset_20t.toml")).read()
    bad = tmp_path / "inertia.toml"
    bad.write_text(genset.replace("moments = [14500.0, 62000.0, 58000.0]",
                                  "moments = [14500.0, 62000.0, 80000.0]"))
    for command in ("modes", "statics", "check", "transmissibility"):
        line = one_error_line(run([command, bad]))
        assert "'body.moments'" in line and "at most the sum of the other two" in line
    dup = tmp_path / "names.toml"
    dup.write_text(genset.replace('name = "2 mid-fwd stbd"', 'name = "1 fwd stbd"'))
    line = one_error_line(run(["modes", dup]))
    assert "'isolators[1].name' = '1 fwd stbd'" in line and "unique" in line


def test_check_of_the_paper_raft_example_exits_1_as_documented():
    # docs/cli.md: no config warning; exit status 1, 4 of 16 LR cases pass (the heel
    # cases need G sin 15 deg = 0.26 l_c > 0.2 allowed)
    res = run(["check", os.path.join(EXAMPLES_DIR, "paper_raft.toml")])
    assert res.exit_code == 1
    assert "FAIL: 4/16 cases pass" in res.stderr.splitlines()[-1]
    warnings = [ln for ln in res.stderr.splitlines()[:-1]]
    assert len(warnings) == 12 and all("(beyond stroke)" in w for w in warnings)
    doc = open(os.path.join(DOCS, "cli.md")).read()
    assert "the check exits with status **1**: only the 4 trim" in doc


# ------------------------------------------------------------------ motion against limits
def test_statics_beyond_the_models_validity_and_the_allowed_deflection(tmp_path):
    qzs = tmp_path / "qzs.toml"
    qzs.write_text('units = "paper"\n[layout]\ntype = "paper-raft"\nl_hat = 0.6666666666666666\n')
    # issue 11.3: a static load of 1e6 on the QZS raft gives z = 81 l_c: not "converged,
    # stable" without a word, but the status and a warning naming the range
    res = run(["statics", qzs, "--load", "0,0,1e6,0,0,0", "-F", "json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["status"] == "beyond validity" and doc["converged"] is True
    assert any("81.1 l_c against 0.2316 l_c" in w for w in doc["warnings"])
    warned = [ln for ln in res.stderr.splitlines() if ln.startswith("warning: ")]
    assert len(warned) == 1 and "exact three-spring law" in warned[0]
    # the genset: 200 kN lateral stays within the 15 mm stroke but deflects a mount
    # 14.9 mm, beyond the allowed 10 mm: status, warning and exit status 1
    genset = os.path.join(EXAMPLES_DIR, "diesel_genset_20t.toml")
    res = run(["statics", genset, "--load", "0,200000,0,0,0,0", "-F", "csv"])
    assert res.exit_code == 1
    assert "# status: beyond stroke" in res.stdout  # the CSV keeps the summary
    assert "beyond the allowed deflection (within the stroke): isolator '1 fwd stbd' z" in res.stderr
    assert res.stderr.strip().splitlines()[-1].endswith(
        "beyond its allowed deflection ([limits] allowed_deflection; see the warning)")


# ------------------------------------------------------------------ transmissibility: Ctrl-C, --out
def test_transmissibility_ctrl_c_writes_the_points_computed_marked_partial(configs, tmp_path,
                                                                           monkeypatch):
    """Ctrl-C after the first point: the real engine stops between chunks and hands back
    the partial result; the CLI writes it, marked partial, and exits 130 with one line."""
    import hslds.analysis.forced_response as T

    real = T.steady_state_many

    def interrupted_after_one_point(*args, **kwargs):
        def progress(done, total):
            if done >= 1:
                raise KeyboardInterrupt  # as Ctrl-C does between two chunks
        return real(*args, **{**kwargs, "chunk_size": 1, "progress": progress})

    monkeypatch.setattr(T, "steady_state_many", interrupted_after_one_point)
    out = tmp_path / "T.csv"
    res = run(["transmissibility", configs["els"], "--protocol", "sweep-up", "--out", out])
    line = one_error_line(res, code=130)
    assert "interrupted; 1 of 4 points computed, written to" in line and "marked partial" in line
    text = out.read_text()
    assert "# status: interrupted" in text and "# partial: yes" in text
    import csv

    rows = list(csv.DictReader(csv_rows(text)))
    assert [r["status"] for r in rows] == ["converged", "not run", "not run", "not run"]
    # the point computed is the real one: the ELS equals the linear frequency response
    from hslds.paper import standard_system, vertical_excitation

    ref = hslds.linear_transmissibility(standard_system(l_hat=1.0), vertical_excitation(), [0.5])
    assert float(rows[0]["T_z [dB]"]) == pytest.approx(ref.db[0, 2], abs=0.011)
    assert rows[1]["T_z [dB]"] == "nan"


@pytest.mark.parametrize("sig, group", [(signal.SIGINT, True), (signal.SIGTERM, False)])
def test_transmissibility_killed_by_a_real_signal_writes_the_partial_result(configs, tmp_path,
                                                                             sig, group):
    """A real Ctrl-C (SIGINT to the process group, as a terminal sends it) or SIGTERM to
    the process, arriving between two chunks: the points computed are written, marked
    partial, one line on stderr and exit 130. The run waits for the signal after its
    first point (an event written to a file, not a guessed delay)."""
    started, out = tmp_path / "first-point-done", tmp_path / "T.csv"
    script = tmp_path / "run_T.py"
    script.write_text(textwrap.dedent(f"""
        import os, sys, time
        import hslds.analysis.forced_response as T
        real = T.steady_state_many

        def one_point_then_wait(*args, **kwargs):
            def progress(done, total):
                if done >= 1 and not os.path.exists({str(started)!r}):
                    open({str(started)!r}, "w").close()
                    time.sleep(600)  # the signal arrives here, between two chunks
            return real(*args, **{{**kwargs, "chunk_size": 1, "progress": progress}})

        T.steady_state_many = one_point_then_wait
        from hslds.cli import main
        main(["transmissibility", sys.argv[1], "--protocol", "sweep-up", "--out", sys.argv[2]],
             prog_name="hslds")
    """))
    proc = subprocess.Popen([sys.executable, str(script), str(configs["els"]), str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env={**os.environ, "MPLBACKEND": "Agg"})
    try:
        def first_point_done():
            if proc.poll() is not None:
                raise AssertionError(f"the run ended early: {proc.communicate()}")
            return started.exists()

        _wait_for(first_point_done, 300, what="the first point computed")
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    _, stderr = _finish(proc, sig, group=group)
    assert proc.returncode == 130, stderr
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert "interrupted; 1 of 4 points computed, written to" in lines[0]
    text = out.read_text()
    assert "# status: interrupted" in text and "# partial: yes" in text
    import csv

    rows = list(csv.DictReader(csv_rows(text)))
    assert [r["status"] for r in rows] == ["converged", "not run", "not run", "not run"]


def test_transmissibility_refuses_an_unwritable_out_before_any_work(configs, tmp_path,
                                                                    monkeypatch, fakes):
    def must_not_run(*args, **kwargs):
        raise AssertionError("the computation started")

    monkeypatch.setitem(vars(hslds), "transmissibility", must_not_run)
    (tmp_path / "a_file").write_text("")
    for out, words in ((tmp_path / "a_file" / "T.csv", "is not a directory"),
                       (tmp_path, "is a directory")):
        line = one_error_line(run(["transmissibility", configs["els"], "--out", out]))
        assert "'--out'" in line and words in line
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        line = one_error_line(run(["transmissibility", configs["els"], "--out",
                                   locked / "T.csv"]))
        assert "permission denied" in line
    # every analysis command checks its --out before its work, and says what is wrong
    for command, extra, fn in (("modes", [], "modes"), ("statics", ["--roll", "5"],
                                                        "static_equilibrium"),
                               ("check", [], "inclination_check")):
        monkeypatch.setitem(vars(hslds), fn, must_not_run)
        line = one_error_line(run([command, configs["els"], *extra, "--out",
                                   tmp_path / "a_file" / "x.csv"]))
        assert f"hslds {command}: error: parameter '--out'" in line
        assert "'a_file' is not a directory" in line.replace(str(tmp_path) + os.sep, "")
    # reproduce: an --out that is a file, or under one, before any figure
    fakes({2: {}})
    for out in (tmp_path / "a_file", tmp_path / "a_file" / "sub"):
        line = one_error_line(run(["reproduce", "--out", out, "-f", "2", "-j", 1]))
        assert "'--out'" in line and CALLS == []
    # a bad engine option is refused before any work too, naming it
    line = one_error_line(run(["transmissibility", configs["els"], "--samples-per-period", "7"]))
    assert "'samples_per_period' = 7" in line and "even" in line
    line = one_error_line(run(["transmissibility", configs["els"], "--tol-db", "-1"]))
    assert "'tol_db' = -1.0" in line


def test_rows_failing_the_sampling_check_do_not_say_converged(tmp_path):
    # QZS at H_z = 1, Omega = 0.2 (the 1/5 superharmonic: a strong 5 Omega line,
    # PHYSICS.md section 3): 4 samples per period alias it (tests/test_transmissibility)
    path = tmp_path / "qzs.toml"
    path.write_text('units = "paper"\n[layout]\ntype = "paper-raft"\nl_hat = 0.667\n'
                    '[excitation]\ntype = "paper-eccentric"\n'
                    '[analysis.frequency]\nvalues = [0.2]\n')
    res = run(["transmissibility", path, "--samples-per-period", "4", "--band-factor", "0",
               "-F", "json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["rows"][0]["status"] == "under-resolved" and doc["status"] == "completed"
    assert "samples_per_period 4, band_factor 0.0" in doc["settings"]
    warned = [ln for ln in res.stderr.splitlines() if ln.startswith("warning: ")]
    # the library's warning, its settings named as the command's options
    coarse = [w for w in warned if "under-resolved" in w]
    assert len(coarse) == 1 and "more than --tol-db" in coarse[0]
    assert "raise --samples-per-period or --band-factor" in coarse[0]
    # the default sampling resolves it: not under-resolved; but the QZS raft deflects
    # 0.37 l_c there, beyond the 0.23 l_c where its cubic law is within 5 % of the
    # three-spring mechanism: "beyond validity", not "converged"
    res = run(["transmissibility", path, "-F", "json"])
    assert json.loads(res.stdout)["rows"][0]["status"] == "beyond validity"
    assert "under-resolved" not in res.stderr and "three-spring law" in res.stderr


def test_a_huge_excitation_is_beyond_stroke_and_validity_not_converged(tmp_path):
    # issue 11.3: the genset under a 1.8e9 N excitation moves metres and turns by tenths
    # of a radian; no row may say "converged". The config's [limits] (15 mm stroke) make
    # it "beyond stroke" in the CLI; the library itself (no limits) says the motion is
    # beyond the model's range
    genset = open(os.path.join(EXAMPLES_DIR, "diesel_genset_20t.toml")).read()
    head = genset.split("[analysis.frequency]")[0]
    path = tmp_path / "huge.toml"
    path.write_text(head.replace("force = [0.0, 600.0, 1800.0]", "force = [0.0, 600.0, 1.8e9]")
                    + "[analysis.frequency]\nvalues = [3.0, 25.0]\nunit = \"Hz\"\n")
    res = run(["transmissibility", path, "-F", "json"])
    assert res.exit_code == 1, res.output  # an answer, and it is a failure of the hardware
    assert "at 2 of 2 frequencies an isolator's peak deflection exceeds its stroke" in (
        res.stderr.splitlines()[-1])
    doc = json.loads(res.stdout)
    assert [r["status"] for r in doc["rows"]] == ["beyond stroke", "beyond stroke"]
    # the load vector with its axes: F at s = (1.6, 0, 0.55) m gives M = s x F (Eq. 15)
    assert doc["excitation"] == ("Fx = 0, Fy = 600, Fz = 1.8e+09 [N]; Mx = -330, "
                                 "My = -2.88e+09, Mz = 960 [N m], body axes, times cos(omega t)")
    assert doc["status"] == "failed"  # no point has a usable answer within the hardware
    text = " | ".join(doc["warnings"])
    assert "peak deflection beyond the stroke: isolator" in text and "f 25 Hz" in text
    assert "three-spring law" in text and "rotation" in text
    assert "'excitation': its amplitude" in text  # the config's plausibility warning too
    lib = hslds.transmissibility(hslds.load_config(path).system, hslds.load_config(path).excitation,
                                 2 * np.pi * np.array([3.0, 25.0]))
    assert "converged" not in lib.statuses
    assert np.max(lib.peak_deflection) > 1.0  # metres, against a 15 mm stroke
    assert any("three-spring law" in w for w in lib.warnings)


def test_a_multistable_warning_points_to_this_commands_options(tmp_path):
    # issue 11.3/11.4: the remedies and pointers of a message are what the CLI's user can
    # reach. The QZS-like raft (l_hat 0.7) under the eccentric excitation has coexisting
    # steady states at Omega 0.55 and 0.6 (the upward sweep from 0.45 stays on the upper
    # branch); the library's Python pointer (db_worst / db_best) becomes the protocols
    # that give each branch, and they do differ (by 12 and 18 dB)
    path = tmp_path / "multi.toml"
    path.write_text('units = "paper"\n[layout]\ntype = "paper-raft"\nl_hat = 0.7\n'
                    '[excitation]\ntype = "paper-eccentric"\n'
                    '[analysis.frequency]\nvalues = [0.45, 0.5, 0.55, 0.6]\n')
    res = run(["transmissibility", path, "-F", "json"])
    assert res.exit_code == 0, res.output
    multi = [ln for ln in res.stderr.splitlines() if "multistable" in ln]
    assert len(multi) == 1 and multi[0].startswith("warning: 2 multistable (Omega 0.55, 0.6)")
    assert "--protocol rest, sweep-up or sweep-down" in multi[0] and "hslds frf" in multi[0]
    doc = json.loads(res.stdout)
    assert "db_worst" not in res.stderr and "db_worst" not in json.dumps(doc)
    # the branches it points to: the sweeps' T_z differ by several dB at some point
    up, down = (json.loads(run(["transmissibility", path, "--protocol", p, "-F",
                                "json"]).stdout)["rows"] for p in ("sweep-up", "sweep-down"))
    gap = max(abs(a["T_z [dB]"] - b["T_z [dB]"]) for a, b in zip(up, down, strict=True))
    assert gap > 10.0


def test_a_point_still_settling_is_rerun_with_more_windows_and_the_option_works(tmp_path):
    # issue 11.3 / 10.1: the paper raft at Omega 0.7604 (its grid[72]) from rest is
    # periodic, but T still drifts after the default 16 windows. The library reruns such a
    # point with more windows itself (it used to warn "increase max_windows"), and says so;
    # --max-windows, the option the warning named, still sets the budget
    paper = open(os.path.join(EXAMPLES_DIR, "paper_raft.toml")).read()
    path = tmp_path / "drift.toml"
    omega = float(np.linspace(0.05, 3.0, 300)[72])
    path.write_text(paper.split("[analysis.frequency]")[0]
                    + f"[analysis.frequency]\nvalues = [{omega!r}]\n")
    res = run(["transmissibility", path, "-F", "json"])
    assert "drifting" not in res.stderr
    doc = json.loads(res.stdout)
    assert doc["converged_points"] == 1
    assert "(Omega 0.7604) rerun with up to 64 windows" in doc["message"]
    res = run(["transmissibility", path, "-F", "json", "--max-windows", "32"])
    assert "drifting" not in res.stderr
    doc = json.loads(res.stdout)
    assert "max_windows 32" in doc["settings"] and doc["converged_points"] == 1
