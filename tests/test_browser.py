"""The explorer in a real browser: headless Debian Chromium (/usr/bin/chromium, installed by .ci/run) driven by
Playwright, never a downloaded browser.

* Typed values (issue 38, item 2): every numeric control is a text box whose text the server reads as typed. Bad values
  typed into every box (out of range above and below, not a number, text) and the issue's values (states 1e3, u_bar
  1e9 and 1e308, Mach with a Unicode minus, 0.8.1, a decimal comma): the page's reason is the server's reading of the
  text (1000 is outside..., not 13), the box shows the value on screen again and the case and model on screen are
  unchanged; scientific notation and a Unicode minus are accepted where the value is in range.
* The page's numbers against the command line's JSON for the same case (the independent reference:
  ``eigenfoil flutter --json`` run as a separate process, the same grid): the default model (the shift tuned as by
  ``--shift auto``, DEFAULT_STATES states, far field layer), after a change of states, of the shift (fixed), of u_bar
  (the branch's eigenvalue against the CLI's ``--locus`` at that u_bar) and of the Mach number. Tolerance: 1e-4
  relative on the speed index and frequency ratio (the readouts print 5 decimals; the computations are the same
  functions, so they agree to rounding).
* Pictures (issue 38, item 9): no legend, title or axis title of the page's plots covers a plot area, a tick label or
  another title, and the eigenmode surface lies inside the canvas, which the panel does not cover.
* Screenshots of the default view and of a transonic case, into a scratch folder (the run leaves the clone as it
  was); ``EIGENFOIL_SCREENSHOTS=docs`` writes them into docs/, where the README shows them.

The default 129 x 51 grid (the CLI's default), so that docs/explorer.png is the default page. Skipped, with the
reason, only where /usr/bin/chromium or the playwright package is missing.
"""
from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
if not Path(CHROMIUM).exists():
    if os.environ.get("CI") == "true":  # .ci/run installs it: in CI a missing browser is a failure, not a skip
        pytest.fail(f"{CHROMIUM} is missing in CI (.ci/run should have installed it)", pytrace=False)
    pytest.skip(f"{CHROMIUM} is not installed (Debian package chromium; .ci/run installs it)",
                allow_module_level=True)
pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed (pip install playwright)")
pytest.importorskip("viser")

from playwright.sync_api import sync_playwright  # noqa: E402

from eigenfoil.core.eigenmodes import blas_threads  # noqa: E402
from eigenfoil.explorer.analysis import N_MODEL, OMEGA_MAX, Analysis, CaseSpec  # noqa: E402
from eigenfoil.explorer.app import Explorer  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
# where the screenshots go: a scratch folder, so that a test run leaves the clone as it was; to refresh the README's
# pictures, EIGENFOIL_SCREENSHOTS=docs python -m pytest tests/test_browser.py
SHOTS = Path(os.environ.get("EIGENFOIL_SCREENSHOTS") or Path(tempfile.gettempdir()) / "eigenfoil-screenshots")
GRID = (129, 51)
CASE = ["--airfoil", "naca64a010", "--alpha", "1", "--grid", f"{GRID[0]}x{GRID[1]}"]
RTOL = 1e-4
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cli(*args, command="flutter") -> subprocess.Popen:
    """``eigenfoil COMMAND --json`` for the case, started now (read with :func:`result`)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, "-m", "eigenfoil.explorer", command, "--json", *CASE, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def result(p: subprocess.Popen) -> dict:
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    return json.loads(out)


@pytest.fixture(scope="module")
def references():
    """The command line's answers, computed in separate processes while the page works."""
    return {"default": cli("--mach", "0.75", "--locus"), "states": cli("--mach", "0.75", "--states", "40"),
            "shift": cli("--mach", "0.75", "--states", "40", "--shift", "0.2,0.5"),
            "mach": cli("--mach", "0.8", "--states", "40", "--shift", "0.2,0.5"),
            # the page's eigenmode model: the 30 modes nearest the fixed shift, 3 static corrections, local far field,
            # c_m about the elastic axis, on the page's model frequencies (explorer.analysis N_MODEL over 0..OMEGA_MAX)
            "eigen": cli("--mach", "0.75", "--method", "eigen", "--count", "30", "--shift", "0.2,0.5",
                         "--corrections", "3", "--far-field", "local", "--axis", "-0.5", "--motion", "pitch",
                         "--omega", f"0:{OMEGA_MAX:g}:{N_MODEL}", command="response")}


@pytest.fixture(scope="module")
def explorer(references):
    with blas_threads(1):
        an = Analysis(CaseSpec("naca64a010", 0.75, 1.0, GRID))
        ex = Explorer(analysis=an, port=free_port(), animate=True)
        try:
            assert ex.wait_idle(120)
            yield ex
        finally:
            ex.stop()


@pytest.fixture(scope="module")
def page(explorer):
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS, headless=True)
        try:
            pg = browser.new_page(viewport={"width": 1400, "height": 1000})
            pg.goto(explorer.url)
            pg.wait_for_selector("text=States (Arnoldi)", timeout=60000)
            pg.wait_for_selector("text=At u_bar =", timeout=30000)
            hide_toasts(pg)
            screenshot(pg, "explorer.png")  # the clean default view: before any typing, no refusal showing
            yield pg
        finally:
            browser.close()


def number_box(page, label: str):
    """The text box of the numeric control labelled ``label`` (explorer.inputs.number_row; labels may contain <wbr>
    break hints, hence the string value of the label)."""
    return page.locator(f"xpath=//label[normalize-space(.)='{label}']/ancestor::div"
                        "[contains(@class,'mantine-Flex-root')][1]//input[contains(@class,'TextInput-input')]")


def set_number(page, label: str, value) -> None:
    """Type ``value`` into the box as a user does (the text replaces the box's), then leave the box (blurred: a Tab
    would focus the slider under it, whose value label then shows in the screenshots)."""
    box = number_box(page, label)
    box.click()
    box.fill(str(value))
    box.evaluate("(e) => e.blur()")


def wait_for(cond, timeout=30.0, what="condition"):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def panel_text(page) -> str:
    return page.inner_text("body")


def readout(page, name: str) -> float:
    """A number of the page's flutter readout line ('speed index 1.08750')."""
    m = re.search(rf"\*?\*?Flutter\*?\*? \(root locus\): .*?{name} ([-0-9.]+)", panel_text(page))
    assert m, f"no {name} in the page"
    return float(m.group(1))


def check_flutter(page, ref: dict):
    assert readout(page, "speed index") == pytest.approx(ref["speed_index"], rel=RTOL)
    assert readout(page, "omega/omega_alpha") == pytest.approx(ref["frequency_ratio"], rel=RTOL)


def hide_toasts(page):
    """Hide viser's notifications (headless Chromium renders WebGL in software: viser says so in a toast)."""
    page.add_style_tag(content=".mantine-Notifications-root, .mantine-Notification-root { display: none !important; }")


def screenshot(page, name: str):
    assert "Software WebGL" not in page.inner_text("body") or not page.get_by_text("Software WebGL").is_visible()
    page.mouse.move(5, 5)  # no tooltip of the last control touched
    page.wait_for_timeout(800)
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / name))
    assert (SHOTS / name).stat().st_size > 20_000


# bad values per numeric box: above and below its range (a value inside it would be a legitimate choice), not a
# number, text. The 1.5 and -1 of the issue where they are outside the range.
BAD = {"Mach number": (1.5, -1), "Angle of attack (deg)": (7.5, -6), "Shift Re": (2.5, -1.5),
       "Shift Im": (3.5, -1), "States (Arnoldi)": (1.5, -1), "Modes (eigenmode)": (1000, -1),
       "Static corrections": (7, -1), "Reduced velocity u_bar": (100, -1), "Amplitude": (5, -1)}


#: the boxes that get all four kinds of bad value (a case, a model and a view control); every other box gets one
#: kind, the kinds in turn, so that every box refuses a typed value and every kind reaches a box of each sort
EVERY_KIND = ("Mach number", "States (Arnoldi)", "Reduced velocity u_bar")


def bad_values(k: int, label: str):
    """The bad values typed into the k-th box of BAD: all four kinds for EVERY_KIND, else one, the kinds in turn."""
    kinds = (*BAD[label], "nan", "text")
    return kinds if label in EVERY_KIND else (kinds[k % len(kinds)],)


#: Issue 38, item 2: typed into the boxes it names, with the words of the server's reason (before, viser's number box
#: sent 13, 19, 0.5 (computed), 0.81 and 1308 instead)
ISSUE_VALUES = [("States (Arnoldi)", "1e3", "1000 is outside 6 to 160"),
                ("Reduced velocity u_bar", "1e9", "1000000000 is outside 0.5 to"),
                ("Mach number", "\u22120.5", "-0.5 is outside 0.05 to 0.88"),
                ("Mach number", "0.8.1", "not a number"),
                ("Reduced velocity u_bar", "1e308", "1e+308 is outside 0.5 to"),
                ("Mach number", "0,8", "a comma is not read")]


WHOLE = ("States (Arnoldi)", "Modes (eigenmode)", "Static corrections")  # the integer controls


def typed_cases():
    """(label, text typed, words of the reason): the issue's values, then BAD's kinds per box."""
    out = list(ISSUE_VALUES)
    for k, label in enumerate(BAD):
        for bad in bad_values(k, label):
            number = isinstance(bad, (int, float))
            out.append((label, str(bad), "not a number" if not number else
                        "is not a whole number" if label in WHOLE and bad != int(bad) else "is outside"))
    return out


def test_bad_values_in_every_box(explorer, page):
    """Issue 38, item 2 (fails on the code before it, whose number boxes rewrote 1e3 as 13 and so on): each value
    typed into the real page is refused with the server's reading of the text, the box goes back to the value on
    screen, and the case and the model on screen are unchanged."""
    from eigenfoil.explorer.inputs import show_value

    ex, pg = explorer, page
    an, view = ex.analysis, ex.view
    assert {bad_values(k, label)[0] for k, label in enumerate(BAD) if label not in EVERY_KIND} >= {"nan", "text"}
    for label, text, reason in typed_cases():
        c = next(c for c in ex.guard.controls.values() if c.label() == label)
        shown = c.handle.value
        n = len(ex.refused)
        set_number(pg, label, text)
        wait_for(lambda: len(ex.refused) > n, 10, f"{label} = {text!r} refused")
        assert ex.refused[-1] == (label, text)
        # the reason as the page shows it: the note's paragraph that starts with the control's label (a locator on it,
        # not the whole page's text, which is slow to read with the plots in it)
        note = pg.locator(f"xpath=//p[strong[starts-with(normalize-space(.), '{label}:')]]").first
        wait_for(lambda: note.count() and f"{text!r} refused" in note.inner_text(), 10,
                 f"the reason for {label} = {text!r} in the page")
        line = note.inner_text()
        assert reason in line and f"kept {show_value(shown, c.integer)}" in line, line
        wait_for(lambda: number_box(pg, label).input_value() == show_value(shown, c.integer), 10,
                 f"{label} box back to {shown}")
        assert c.handle.value == shown
    assert ex.wait_idle(60)
    assert ex.analysis is an and ex.view is view  # nothing ran: the case and model on screen are unchanged
    assert not ex.errors


#: The parts of every plotly figure in the page (or of ``root``) that cover one another: plot areas (the drag
#: rectangles), legends, the title, the annotations, the axis titles and the tick labels, by their bounding boxes in
#: the page; a plot area and its own tick labels, and tick labels among themselves, are not compared. Also a part
#: outside its figure (clipped).
OVERLAPS_JS = r"""
(root) => {
  // boxes of a plotly figure's parts, in page pixels; pairs that overlap
  const R = (el) => { const b = el.getBoundingClientRect(); return {x0: b.left, y0: b.top, x1: b.right, y1: b.bottom}; };
  const out = [];
  for (const gd of (root ? [root] : document.querySelectorAll('.js-plotly-plot'))) {
    const fig = R(gd.querySelector('.main-svg'));
    const parts = [];
    gd.querySelectorAll('.draglayer .nsewdrag').forEach((e, i) => parts.push(['plot area ' + i, R(e), 'area']));
    gd.querySelectorAll('.legend .bg').forEach((e) => parts.push(['legend', R(e), 'legend']));
    gd.querySelectorAll('.g-gtitle text').forEach((e) => parts.push(['title', R(e), 'title']));
    gd.querySelectorAll('.annotation').forEach((e) => parts.push(['annotation ' + e.textContent.slice(0, 30), R(e), 'title']));
    gd.querySelectorAll('.infolayer text[class$="title"]').forEach((e) => {
      if (e.getAttribute('class') !== 'gtitle') parts.push([e.getAttribute('class') + ' ' + e.textContent, R(e), 'axis title']); });
    gd.querySelectorAll('.xtick text, .ytick text, .x2tick text, .y2tick text').forEach((e) =>
      parts.push(['tick ' + e.textContent, R(e), 'tick']));
    const hit = (a, b) => Math.min(a.x1, b.x1) - Math.max(a.x0, b.x0) > 0.5 && Math.min(a.y1, b.y1) - Math.max(a.y0, b.y0) > 0.5;
    for (const [n, b, k] of parts) {
      if (k === 'tick') continue;
      if (b.x0 < fig.x0 - 0.5 || b.x1 > fig.x1 + 0.5 || b.y0 < fig.y0 - 0.5 || b.y1 > fig.y1 + 0.5)
        out.push(`${n} outside the figure`);
    }
    for (let i = 0; i < parts.length; i++) for (let j = i + 1; j < parts.length; j++) {
      const [na, a, ka] = parts[i], [nb, b, kb] = parts[j];
      if (ka === 'area' && kb === 'area') continue;
      if (ka === 'tick' && kb === 'tick') continue;
      if ((ka === 'tick' && kb === 'area') || (ka === 'area' && kb === 'tick')) continue;
      if (hit(a, b)) out.push(`${na} covers ${nb}`);
    }
  }
  return out;
}
"""


def test_plots_leave_their_data_uncovered(explorer, page):
    """Issue 38, item 9 (fails on the code before it, whose response and root-locus legends sat over the plots and
    their axis titles on the default page): in the page's four plots no legend, title or axis title covers a plot
    area, a tick label or another title, and none runs out of its figure."""
    assert explorer.wait_idle(120)
    page.wait_for_timeout(1000)
    assert page.locator(".js-plotly-plot").count() == 4
    assert page.evaluate(OVERLAPS_JS, None) == []


def test_eigenmode_surface_in_the_top_view(explorer, page):
    """Issue 38, item 9 (fails on the code before it, where the surface lay behind the panel, off the top view): the
    panel is beside the canvas, not over it, and every vertex of the eigenmode surface (and of the Mach field)
    projects inside the canvas through the browser's camera (position, orientation, field of view and aspect as the
    client reports them) in the top view."""
    import viser.transforms as vtf

    ex = explorer
    page.get_by_role("button", name="Top view").click()
    page.wait_for_timeout(1500)
    box = page.evaluate("""() => { const c = document.querySelector('canvas').getBoundingClientRect();
        const st = Array.from(document.querySelectorAll('p')).find((p) => p.textContent.startsWith('Status:'));
        const s = st.getBoundingClientRect(); return [c.left, c.right, c.top, c.bottom, s.left, s.right]; }""")
    assert box[1] <= box[4] + 1, f"the panel (from x = {box[4]:.0f} px) covers the canvas (to {box[1]:.0f} px)"
    cam = next(iter(ex.server.get_clients().values())).camera
    R = vtf.SO3(np.asarray(cam.wxyz)).as_matrix()  # camera to world, OpenCV axes: x right, y down, z forward
    t = np.tan(cam.fov / 2)
    for name in ("mode", "mach"):
        p = (np.asarray(ex.meshes[name].vertices, float) - np.asarray(cam.position)) @ R
        assert (p[:, 2] > 0).all()
        ndc = np.abs(np.stack([p[:, 0] / (p[:, 2] * t * cam.aspect), p[:, 1] / (p[:, 2] * t)], axis=1))
        assert ndc.max() < 1.0, f"the {name} surface reaches {ndc.max():.2f} of the canvas's half-width"


def test_page_numbers_match_the_command_line(explorer, page, references):
    ex, pg = explorer, page
    ref = result(references["default"])
    assert ref["far_field"] == "layer" and ref["shift_mode"] == "auto" and ref["states"] == ex.view.n_states
    wait_for(lambda: "speed index" in panel_text(pg), what="flutter readout")
    check_flutter(pg, ref)
    s = ex.view.model.shift
    assert (s.real, s.imag) == pytest.approx(tuple(ref["shift"]), rel=1e-9)
    assert "about the elastic axis x/c = -0.5" in panel_text(pg)
    assert "far field layer" in panel_text(pg)

    # u_bar: the branch's eigenvalue at the slider's u_bar against an independent model: the Arnoldi-Ritz model
    # about the command line's tuned shift built here by core.airfoil_rom and coupled by core.aeroelastic (not the
    # explorer's caches), its eigenvalue nearest the CLI's locus at that u_bar (interpolated). Tolerance 2e-5: the
    # page prints 5 decimals.
    from eigenfoil.core import aeroelastic as ae
    from eigenfoil.core import airfoil_rom

    b = ref["branch"]
    u = round(ref["reduced_velocity"] - 0.37, 2)  # below flutter, between two points of the CLI's u_bar grid
    set_number(pg, "Reduced velocity u_bar", u)
    wait_for(lambda: f"At u_bar = {u:.2f}" in panel_text(pg), what="u_bar readout")
    assert "u_bar: 'text'" not in panel_text(pg)  # the folder's earlier refusal is cleared by a value it accepts
    assert ex.ubar_in.value == u
    rom = airfoil_rom.arnoldi(ex.analysis.ops, ref["states"], complex(*ref["shift"])).model
    lam = ae.aeroelastic_model(rom, ex.analysis.section, ex.analysis.axis).eigen(u)
    br = next(x for x in ref["branches"] if x["branch"] == b)
    pred = np.interp(u, ref["u_bar"], br["re"]) + 1j * np.interp(u, ref["u_bar"], br["im"])
    z = lam[np.argmin(np.abs(lam - pred))]
    m = re.search(r"damping ([-0-9.]+), omega/omega_alpha ([-0-9.]+)", panel_text(pg).split("At u_bar")[1])
    assert float(m.group(1)) == pytest.approx(z.real, abs=2e-5) and float(m.group(1)) < 0
    assert float(m.group(2)) == pytest.approx(z.imag, abs=2e-5)

    # states: 40 typed in scientific notation, the shift still tuned
    set_number(pg, "States (Arnoldi)", "4e1")
    wait_for(lambda: "Arnoldi-Ritz, **40** states" in ex.readout_md.content or
             "Arnoldi-Ritz, 40 states" in panel_text(pg), 120, "40 states in the page")
    assert ex.wait_idle(180)
    wait_for(lambda: ex.readouts.get("states") == 40 and ex.readouts.get("locus_ready"), 60, "locus of 40 states")
    time.sleep(0.5)
    check_flutter(pg, result(references["states"]))

    # a fixed shift, typed into the shift boxes
    # (near the flutter frequency: far from it a 40-state model is poor, and at M 0.8 its root locus then has two
    # branches so close that a change of 1e-13 in the operators swaps them: 0.61 or 0.57 at the shift 0.3 + 0.8j)
    set_number(pg, "Shift Re", "\u22120.2")  # a Unicode minus is a minus
    wait_for(lambda: ex.shift_re_in.value == -0.2 and number_box(pg, "Shift Re").input_value() == "-0.2", 10,
             "Shift Re = -0.2 from the typed \u22120.2")
    set_number(pg, "Shift Re", 0.2)
    set_number(pg, "Shift Im", "5E-1")
    assert ex.wait_idle(180)
    wait_for(lambda: ex.view.model.shift == pytest.approx(0.2 + 0.5j) and ex.readouts.get("locus_ready"), 60,
             "model at the fixed shift")
    time.sleep(0.5)
    assert "fixed" in ex.shift_mode_in.value
    check_flutter(pg, result(references["shift"]))

    # the eigenmode method: its settings reach the model (number of modes, corrections), and its response is the
    # command line's
    ex.far_field_in.value = "local"  # the layer's modes crowd the origin: the eigenmodes of the local far field
    assert ex.wait_idle(180)
    page_method = "Eigenmodes + static corrections"
    ex.method_in.value = page_method
    set_number(pg, "Modes (eigenmode)", 30)
    assert ex.wait_idle(180)
    wait_for(lambda: ex.view.spec.method == "eigen" and ex.view.model.info["n_modes"] == 30, 60, "30 modes")
    assert ex.wait_idle(180)
    time.sleep(0.5)
    # the response plot as the page draws it (plotly's data in the page) against the command line's JSON for the same
    # model; 1e-6 of the band's largest |c|: the two runs compute the same spectrum separately (ARPACK to 1e-12)
    ref = result(references["eigen"])
    assert ref["method"] == "eigen" and ref["far_field"] == "local" and ref["axis"] == -0.5
    traces = pg.evaluate("""() => { const out = {};
        for (const d of document.querySelectorAll('.js-plotly-plot'))
            for (const t of (d.data || [])) if (t.name && t.name.endsWith(' model')) out[t.name] = [t.x, t.y];
        return out; }""")
    for name, k, part in (("Re c_l model", "cl", 0), ("Im c_l model", "cl", 1), ("Re c_m model", "cm", 0),
                          ("Im c_m model", "cm", 1)):
        x, y = (np.asarray(v, float) for v in traces[name])
        want = np.asarray(ref[k], float)[:, part]
        np.testing.assert_allclose(x, ref["omega"], rtol=0, atol=1e-12)
        scale = np.abs(np.asarray(ref[k], float)).max()
        np.testing.assert_allclose(y, want, rtol=0, atol=1e-6 * scale, err_msg=name)
    ex.method_in.value = "Arnoldi-Ritz"
    ex.far_field_in.value = "layer"
    assert ex.wait_idle(180)

    # a transonic Mach number, typed into the box
    set_number(pg, "Mach number", 0.8)
    wait_for(lambda: ex.analysis.spec.mach == 0.8, 120, "M = 0.8 on screen")
    assert ex.wait_idle(180)
    wait_for(lambda: ex.readouts.get("locus_ready") and "M = 0.8," in panel_text(pg), 60, "M = 0.8 readouts")
    time.sleep(0.5)
    check_flutter(pg, result(references["mach"]))
    assert ex.analysis.steady.shocks and ex.sonic_segments.shape[0] > 0  # drawn: sonic line and shock ticks
    screenshot(pg, "explorer-transonic.png")
    assert not ex.errors


def test_second_tab_shows_the_same_state(explorer, page):
    pg2 = page.context.browser.new_page()
    try:
        pg2.goto(explorer.url)
        wait_for(lambda: f"Arnoldi-Ritz, {explorer.view.n_states} states" in panel_text(pg2), what="second tab")
        assert float(number_box(pg2, "Mach number").input_value()) == explorer.analysis.spec.mach
        assert not pg2.locator(".mantine-NumberInput-input").first.is_visible()  # viser's own boxes are hidden
    finally:
        pg2.close()
