"""``--plot FILE`` of ``eigenfoil boundary`` and ``eigenfoil flutter`` (explorer/plot_files.py), run as a user would.

The numbers drawn are read back from the files and compared with the same command's ``--json`` output (the
reference: what the command computed, printed by another path of the code):
* HTML: the plotly figure JSON the page draws (``<script id="eigenfoil-figure">``): equal to the JSON to 1e-12;
* SVG: every drawn point mapped back from pixels through the panel's stated axis ranges and box: within 1e-5 of
  the axis span (the points are written to 1e-3 px on panels about 470 x 310 px wide).
Bad --plot values: one line on stderr, exit 2, nothing written (no plot, no CSV).

33 x 13 grid, 40 states: a second or two per flutter point.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
FLUTTER = ["flutter", "--airfoil", "naca64a010", "--mach", "0.75", "--alpha", "1", "--grid", "33x13",
           "--states", "40"]
BOUNDARY = ["boundary", "--airfoil", "naca64a010", "--alpha", "1", "--mach", "0.6,0.7,0.75", "--grid", "33x13",
            "--states", "40", "--workers", "0"]
SVG = "{http://www.w3.org/2000/svg}"


def run(*args: str, cwd=ROOT) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", "eigenfoil.explorer", *args], cwd=cwd, env=env,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=300)


def html_panels(path: Path) -> list[dict]:
    """{series name: (x, y)} per panel of an HTML plot file (the figure JSON its page draws)."""
    m = re.search(r'<script type="application/json" id="eigenfoil-figure">(.*?)</script>', path.read_text(), re.S)
    assert m, "no figure JSON in the page"
    fig = json.loads(m.group(1).replace("<\\/", "</"))
    assert "Plotly.newPlot" in path.read_text() and "https://" not in path.read_text()[:200]
    panels: dict[str, dict] = {}
    for tr in fig["data"]:
        panels.setdefault(tr["xaxis"], {})[tr["name"]] = (np.array(tr["x"], float),
                                                         np.array([np.nan if v is None else v for v in tr["y"]]))
    return [panels[k] for k in sorted(panels, key=lambda a: int(a[1:] or 1))]


def svg_panels(path: Path) -> list[tuple[dict, float, float]]:
    """({series name: (x, y)}, x span, y span) per panel of an SVG plot file, read back from the drawn pixels."""
    root = ET.parse(path).getroot()
    out = []
    for g in root.iter(f"{SVG}g"):
        if g.get("class") != "panel":
            continue
        x0, x1, y0, y1 = (float(g.get(k)) for k in ("data-x0", "data-x1", "data-y0", "data-y1"))
        bx, by, pw, ph = (float(v) for v in g.get("data-box").split())
        series = {}

        def back(px, py):
            return x0 + (np.asarray(px) - bx) / pw * (x1 - x0), y0 + (by + ph - np.asarray(py)) / ph * (y1 - y0)

        for el in g:
            if el.get("class") == "series":
                pts = np.array([p.split(",") for p in el.get("points").split()], float)
                series[el.get("data-name")] = back(pts[:, 0], pts[:, 1])
            elif el.get("class") == "markers" and el.get("data-name") not in series:
                c = [(float(e.get("cx")), float(e.get("cy"))) for e in el]
                series[el.get("data-name")] = back([p[0] for p in c], [p[1] for p in c])
        out.append((series, x1 - x0, y1 - y0))
    return out


@pytest.fixture(scope="module")
def locus_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("locus")
    results = {}
    for ext in ("html", "svg"):
        p = run(*FLUTTER, "--locus", "--json", "--plot", str(d / f"locus.{ext}"))
        assert p.returncode == 0, p.stderr
        results[ext] = json.loads(p.stdout)
    return d, results


def test_locus_plot_numbers_are_the_json_numbers(locus_files):
    d, results = locus_files
    ref = results["svg"]
    assert ref["flutter"] and results["html"]["speed_index"] == pytest.approx(ref["speed_index"], rel=1e-12)
    u = np.array(ref["u_bar"])
    br = {b["branch"]: b for b in ref["branches"]}
    fb = ref["branch"]
    # HTML: exact
    re_p, im_p = html_panels(d / "locus.html")
    for panel, part in ((re_p, "re"), (im_p, "im")):
        name = f"branch {fb} (flutter)"
        x, y = panel[name]
        np.testing.assert_allclose(x, u, rtol=1e-12)
        np.testing.assert_allclose(y, np.array(br[fb][part], float), rtol=1e-12, atol=1e-14)
        structural = [b for b in ref["branches"] if b["structural"] and np.mean(b["im"]) > 0]
        assert {f"branch {b['branch']}" + (" (flutter)" if b["branch"] == fb else "") for b in structural} <= \
            set(panel)
    (uf,), (zero,) = re_p[f"flutter u_bar {ref['reduced_velocity']:.4f}"]
    assert (uf, zero) == (pytest.approx(ref["reduced_velocity"], rel=1e-12), 0.0)
    (uf,), (wf,) = im_p[f"flutter omega/omega_alpha {ref['frequency_ratio']:.4f}"]
    assert wf == pytest.approx(ref["frequency_ratio"], rel=1e-12)
    # SVG: through the pixels
    (re_s, sx, sy), (im_s, sx2, sy2) = svg_panels(d / "locus.svg")
    for (panel, spanx, spany), part in (((re_s, sx, sy), "re"), ((im_s, sx2, sy2), "im")):
        x, y = panel[f"branch {fb} (flutter)"]
        np.testing.assert_allclose(x, u, rtol=0, atol=1e-5 * spanx)
        np.testing.assert_allclose(y, br[fb][part], rtol=0, atol=1e-5 * spany)
    (uf,), (zero,) = re_s[f"flutter u_bar {ref['reduced_velocity']:.4f}"]
    assert uf == pytest.approx(ref["reduced_velocity"], abs=1e-5 * sx) and zero == pytest.approx(0, abs=1e-5 * sy)
    (uf,), (wf,) = im_s[f"flutter omega/omega_alpha {ref['frequency_ratio']:.4f}"]
    assert wf == pytest.approx(ref["frequency_ratio"], abs=1e-5 * sy2)


def test_plot_without_locus_keeps_the_json_short(tmp_path):
    p = run(*FLUTTER, "--json", "--plot", str(tmp_path / "l.svg"))
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert "u_bar" not in r and "branches" not in r
    (re_s, sx, sy), _ = svg_panels(tmp_path / "l.svg")
    (uf,), _ = re_s[f"flutter u_bar {r['reduced_velocity']:.4f}"]
    assert uf == pytest.approx(r["reduced_velocity"], abs=1e-5 * sx)


def test_boundary_plot_numbers_are_the_json_numbers(tmp_path):
    p = run(*BOUNDARY, "-o", str(tmp_path / "b.csv"), "--plot", str(tmp_path / "b.svg"), "--json")
    assert p.returncode == 0, p.stderr
    rows = [r for r in json.loads(p.stdout)["rows"] if r["status"] == "flutter"]
    assert len(rows) == 3
    m = np.array([float(r["mach"]) for r in rows])
    (si, sx, sy), (fr, sx2, sy2) = svg_panels(tmp_path / "b.svg")
    x, y = si["speed index"]
    np.testing.assert_allclose(x, m, atol=1e-5 * sx)
    np.testing.assert_allclose(y, [float(r["speed_index"]) for r in rows], atol=1e-5 * sy)
    x, y = fr["frequency ratio"]
    np.testing.assert_allclose(y, [float(r["frequency_ratio"]) for r in rows], atol=1e-5 * sy2)
    # a rerun skips the finished points and writes the same plot as HTML
    p = run(*BOUNDARY, "-o", str(tmp_path / "b.csv"), "--plot", str(tmp_path / "b.html"), "--json")
    assert p.returncode == 0, p.stderr
    si, fr = html_panels(tmp_path / "b.html")
    np.testing.assert_allclose(si["speed index"][1], [float(r["speed_index"]) for r in rows], rtol=1e-12)
    np.testing.assert_allclose(fr["frequency ratio"][0], m, rtol=1e-12)


@pytest.mark.parametrize("plot, text", [("out.png", "unknown plot format '.png'"), ("out", "(no extension)"),
                                        ("missing/out.svg", "does not exist"), (".", "unknown plot format")])
@pytest.mark.parametrize("command", ["flutter", "boundary"])
def test_bad_plot_path_is_one_line_and_writes_nothing(tmp_path, plot, text, command):
    argv = FLUTTER if command == "flutter" else [*BOUNDARY, "-o", "b.csv"]
    p = run(*argv, "--plot", plot, cwd=tmp_path)
    assert p.returncode == 2 and p.stdout == ""
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("eigenfoil: error: argument --plot:") and text in lines[0], \
        p.stderr
    assert list(tmp_path.iterdir()) == []


def test_plot_of_a_directory_is_refused(tmp_path):
    (tmp_path / "d.svg").mkdir()
    p = run(*FLUTTER, "--plot", str(tmp_path / "d.svg"))
    assert p.returncode == 2 and "is a directory" in p.stderr and len(p.stderr.splitlines()) == 1
