"""The HTML reproduction report: structure, self-containment, and that a browser renders it.

The figures here are small fakes built in the test (the real Figs. 2-13 are exercised by
``make reproduce``): each draws a large patch of a colour unique to it, so the screenshot
test can tell that every figure, not just some image, reached the screen.
"""

from __future__ import annotations

import base64
import io
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from hslds.paper.figures import Claim, FigureResult
from hslds.plotting import new_axes, style_context
from hslds.report import build_report, run_metadata

# one unmistakable colour per fake figure (RGB 0-255), none used by the report's CSS
PATCH_COLOURS = {2: (230, 20, 200), 6: (20, 200, 230), 11: (120, 230, 20)}


def fake_figure(number: int, *, verdicts=("reproduced", "differs", "not reproduced")):
    rgb = PATCH_COLOURS.get(number, (90, 90, 90))
    with style_context():
        fig, ax = new_axes()
        x = np.linspace(0.0, 3.0, 50)
        ax.axvspan(1.0, 2.0, color=np.array(rgb) / 255.0, lw=0)
        ax.plot(x, np.sin(number * x), label=f"fake {number}")
        ax.set_xlabel(r"$\Omega$")
        ax.set_ylabel("T [dB]")
        ax.legend()
    data = xr.Dataset({"T": ("omega", np.sin(number * x), {"units": "dB"})},
                      coords={"omega": x}, attrs={"protocol": "rest"})
    claims = [
        Claim(f"fig{number:02d}.c{k}", f"Statement {k} of Fig. {number} <b>&",
              paper=f"{10 + k}.{number} %", ours=f"{10 + k}.{number + 1} %", verdict=v,
              explanation=f"explained {k}", protocol=f"protocol {k}",
              difference=f"+0.{k}{number}", tolerance=f"tolerance {k}",
              fails_if=f"fails if {k}", model=f"model {k}", setting="from rest")
        for k, v in enumerate(verdicts)
    ]
    # one evaluation under another protocol (not counted) and one consistency check
    claims.append(Claim(f"fig{number:02d}.sweep", f"Statement 0 of Fig. {number} <b>&",
                        paper="1 %", ours="2 %", verdict="not reproduced",
                        setting="sweep up", paper_conditions=False,
                        protocol="protocol sweep-up"))
    claims.append(Claim(f"fig{number:02d}.check", f"Check of Fig. {number}", paper="0",
                        ours="1e-16", verdict="passed", kind="consistency check",
                        tolerance="1e-12", setting="from rest", protocol="protocol rest"))
    return FigureResult(number, f"Title {number}", f"Caption of figure {number}.", fig, data,
                        claims, {"l_hat": [0.667, 0.8], "grid": "Omega in [0.05, 3]"},
                        elapsed_s=0.5 + number)


class _Structure(HTMLParser):
    """Collects tags, checks nesting, and notes anything that would load from outside."""

    VOID = {"meta", "img", "br", "hr", "link", "input", "source", "col", "wbr"}

    def __init__(self):
        super().__init__()
        self.stack, self.errors, self.imgs, self.external = [], [], [], []
        self.tags = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag == "img":
            self.imgs.append(a)
        for key in ("src", "href"):
            v = a.get(key) or ""
            if v and not (v.startswith("data:") or v.startswith("#")):
                self.external.append((tag, key, v[:60]))
        if tag == "link":
            self.external.append((tag, "link", a.get("href")))
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in self.VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"unbalanced </{tag}> with open {self.stack[-3:]}")
            if tag in self.stack:
                while self.stack.pop() != tag:
                    pass
        else:
            self.stack.pop()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    results = [fake_figure(n) for n in PATCH_COLOURS]
    meta = run_metadata(command="hslds reproduce --test", jobs=2,
                        timings={n: {"compute_s": 1.25 * n, "save_s": 0.125, "worker": 7}
                                 for n in PATCH_COLOURS},
                        failures={9: "RuntimeError: fake failure"}, total_s=42.5)
    path = build_report(out, results, meta)
    return path, results


def test_report_is_one_wellformed_selfcontained_file(report):
    path, results = report
    assert path.name == "report.html" and path.parent.is_dir()
    text = path.read_text(encoding="utf-8")
    parser = _Structure()
    parser.feed(text)
    parser.close()
    assert parser.errors == [] and parser.stack == []
    # nothing loads from outside the file: no remote src/href, no CSS url(); the one link
    # out is PHYSICS.md, copied beside the report (the specification it cites)
    assert {v for _, _, v in parser.external} == {"PHYSICS.md"}
    assert "url(" not in text and "@import" not in text
    assert [t for t, _ in parser.tags].count("style") == 1
    assert sorted(p.name for p in path.parent.iterdir()) == ["PHYSICS.md", "report.html"]
    phys = (path.parent / "PHYSICS.md").read_text(encoding="utf-8")
    assert phys == (Path(__file__).resolve().parents[1] / "PHYSICS.md").read_text("utf-8")


def test_every_figure_is_embedded_as_the_png_of_its_matplotlib_figure(report):
    import matplotlib.image as mpimg

    path, results = report
    parser = _Structure()
    parser.feed(path.read_text(encoding="utf-8"))
    figs = [a for a in parser.imgs if "figure" in (a.get("class") or "")]
    assert len(figs) == len(results)
    for attrs, res in zip(figs, results, strict=True):
        assert attrs["id"] == f"img-{res.stem}"
        assert attrs["src"].startswith("data:image/png;base64,")
        png = base64.b64decode(attrs["src"].split(",", 1)[1])
        img = mpimg.imread(io.BytesIO(png), format="png")
        # the image is the figure itself: its size is figsize x 150 dpi (FigureResult.save)
        w, h = res.figure.get_size_inches() * 150
        assert img.shape[:2] == (round(h), round(w))
        assert "onload" in attrs and "hsldsMark" in attrs["onload"]


def test_numbers_and_verdicts_come_from_the_results(report):
    path, results = report
    text = path.read_text(encoding="utf-8")
    for res in results:
        assert f'id="{res.stem}"' in text
        assert res.caption in text
        for c in res.claims:
            for value in (c.paper, c.ours, c.difference, c.protocol, c.explanation):
                assert value in text
    # statements are escaped, not interpreted as markup
    assert "&lt;b&gt;&amp;" in text and "<b>&" not in text
    # summary: one row per counted paper claim, the verdict totals of the fakes (one of each
    # per figure); the sweep variant and the check are tallied apart
    summary = text.split('id="summary"', 1)[1].split('id="reading"', 1)[0]
    counted = sum(c.counted for r in results for c in r.claims)
    assert counted == 3 * len(results)
    assert summary.count("<tr>") == 1 + counted
    heads = summary.split("<h3>")
    assert "(9, counted)" in heads[1] and "(3, not counted)" in heads[2]
    assert "Consistency checks (3, not counted)" in heads[3]
    for cls, verdict in (("ok", "reproduced"), ("differs", "differs"), ("bad", "not reproduced")):
        assert re.search(rf'<span class="badge {cls}">{verdict}</span><b>3</b>', heads[1])
    assert re.search(r'<span class="badge bad">not reproduced</span><b>3</b>', heads[2])
    assert re.search(r'<span class="badge ok">passed</span><b>3</b>', heads[3])
    assert "Fig. 9" in summary and "fake failure" in summary
    # the verdict categories and the glossary are explained; claims grouped by conditions
    from hslds.report.html import GLOSSARY, VERDICT_MEANING

    for term in ("HSLDS-FRVIS", "l_hat", "H_z", "D_r", "G", "Omega_1 ... Omega_4", "ELS",
                 "QZS"):
        assert f"<dt>{term}</dt>" in text and term in GLOSSARY
    import html

    for meaning in VERDICT_MEANING.values():
        assert html.escape(meaning, quote=True) in text
    sec = text.split('id="fig06"', 1)[1].split("</section>", 1)[0]
    assert "<h4>from rest<" in sec and "<h4>sweep up<" in sec
    assert "tolerance 1" in sec and "fails if 2" in sec and "model 0" in sec


def test_run_metadata_and_timings_are_printed(report):
    path, results = report
    text = path.read_text(encoding="utf-8")
    meta = run_metadata()
    for key in ("hslds_version", "python"):
        assert str(meta[key]) in text
    for pkg in ("numpy", "numba"):
        assert f"<dt>{pkg}</dt><dd>{meta['versions'][pkg]}</dd>" in text
    assert "42.50" in text  # total wall time, 2 decimals
    for n in PATCH_COLOURS:  # per-figure compute time from run metadata (1.25 n s)
        assert f"{1.25 * n:.2f}" in text
    assert "hslds reproduce --test" in text


def test_report_reads_png_from_out_dir_for_results_without_a_live_figure(tmp_path):
    import dataclasses

    res = fake_figure(6)
    # A result computed in a worker process arrives without its matplotlib figure; the
    # report then embeds the figNN.png of this run written in out_dir.
    res.figure.savefig(tmp_path / "fig06.png", dpi=150, format="png")
    lite = dataclasses.replace(res, figure=None, data=None)
    text = build_report(tmp_path, [lite], run_metadata()).read_text()
    embedded = re.search(r'id="img-fig06"[^>]*src="data:image/png;base64,([^"]+)"', text)
    assert embedded is not None
    assert base64.b64decode(embedded.group(1)) == (tmp_path / "fig06.png").read_bytes()
    # and says so, instead of inventing an image, when there is none
    (tmp_path / "fig06.png").unlink()
    text = build_report(tmp_path, [lite], run_metadata()).read_text()
    assert "No image for Fig. 6" in text and "data:image/png" not in text


# ------------------------------------------------------------------ headless Chromium

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
          "--disable-component-update", "--disable-sync", "--no-first-run"]


def _chromium(args, tmp_path, timeout=90):
    profile = tmp_path / "chromium-profile"
    cmd = [CHROMIUM, *_FLAGS, f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (Debian package "
                    "'chromium'; .ci/run installs it): report rendering not checked")
def test_report_renders_every_figure_in_headless_chromium(report, tmp_path):
    import matplotlib.image as mpimg

    path, results = report
    url = path.resolve().as_uri()
    # 1. the DOM after load: every image decoded (the page's own onload marks)
    dom = _chromium(["--virtual-time-budget=5000", "--dump-dom", url], tmp_path)
    assert dom.returncode == 0, dom.stderr[-2000:]
    marks = re.findall(r'<img[^>]*class="figure"[^>]*>', dom.stdout)
    assert len(marks) == len(results)
    for tag in marks:
        assert 'data-loaded="yes"' in tag, tag[:200]
        width = int(re.search(r'data-natural-width="(\d+)"', tag).group(1))
        assert width == round(results[0].figure.get_size_inches()[0] * 150)
    assert f'data-figures-rendered="{len(results)}/{len(results)}"' in dom.stdout

    # 2. the layout at 1400 px: no horizontal overflow, no badge outside its table cell
    dom = _chromium(["--window-size=1400,3000", "--virtual-time-budget=5000", "--dump-dom",
                     url], tmp_path)
    assert dom.returncode == 0, dom.stderr[-2000:]
    body = re.search(r"<body[^>]*>", dom.stdout).group(0)
    scroll = int(re.search(r'data-scroll-width="(\d+)"', body).group(1))
    client = int(re.search(r'data-client-width="(\d+)"', body).group(1))
    assert 0 < scroll <= client, (scroll, client)
    assert 'data-badges-overflowing="0"' in body, body

    # 3. the pixels: each figure's unique colour patch is on the screenshot
    shot = tmp_path / "report.png"
    run = _chromium([f"--screenshot={shot}", "--window-size=1280,12000", url], tmp_path)
    assert run.returncode == 0 and shot.exists(), run.stderr[-2000:]
    img = mpimg.imread(shot)[..., :3]
    pixels = np.round(img * 255).astype(int).reshape(-1, 3)
    for number, rgb in PATCH_COLOURS.items():
        hits = np.sum(np.all(np.abs(pixels - np.array(rgb)) <= 4, axis=1))
        # the patch is 1/3 of the axes width: tens of thousands of pixels when drawn
        assert hits > 5000, f"Fig. {number}: only {hits} pixels of its patch colour"


def test_wide_figures_take_the_full_width_and_statements_are_listed_once(tmp_path):
    import dataclasses

    tall, wide = fake_figure(2), fake_figure(6)
    wide.figure.set_size_inches(12.0, 4.0)  # three panels in a row: 1800 x 600 px
    # the same statement checked under two protocols (as Fig. 6 does)
    wide.claims = [dataclasses.replace(c, statement="One statement", protocol=p)
                   for c, p in zip(wide.claims[:2], ("rest", "sweep-up"), strict=True)]
    text = build_report(tmp_path, [tall, wide], run_metadata()).read_text()
    sections = {m.group(1): m.group(2) for m in re.finditer(
        r'<section class="figure" id="(fig\d\d)">(.*?)</section>', text, flags=re.S)}
    assert '<div class="pair">' in sections["fig02"]  # 960 x 630: beside the caption
    assert '<div class="pair wide">' in sections["fig06"]
    listed = sections["fig06"].split("<ul>", 1)[1].split("</ul>", 1)[0]
    assert listed.count("<li>") == 1 and "One statement" in listed
    assert sections["fig06"].count("sweep-up") == 1  # both claims still in the table


def test_a_check_that_could_not_be_run_says_not_computed(tmp_path):
    # e.g. harmonic balance did not converge for a figure's case: the check is listed with
    # its reason and tallied as "not computed", neither passed nor failed
    res = fake_figure(6)
    res.claims.append(Claim("fig06.hb_jumps_at_folds.sweep-up", "Jumps sit at HB folds",
                            paper="(PHYSICS.md §4)", ours="QZS: HB not computed (RuntimeError: "
                            "no convergence)", verdict="not computed",
                            kind="consistency check", tolerance="one grid spacing",
                            fails_if="a jump off every fold", setting="harmonic balance"))
    text = build_report(tmp_path, [res], run_metadata()).read_text(encoding="utf-8")
    summary = text.split('id="summary"', 1)[1].split('id="reading"', 1)[0]
    assert "Consistency checks (2, not counted)" in summary
    assert re.search(r'<span class="badge none">not computed</span><b>1</b>', summary)
    assert re.search(r'<span class="badge ok">passed</span><b>1</b>', summary)
    assert "HB not computed (RuntimeError: no convergence)" in text
    with pytest.raises(ValueError, match="verdict"):
        Claim("x", "s", "p", "o", verdict="not computed")  # a paper claim cannot
