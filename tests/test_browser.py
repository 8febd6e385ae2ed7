"""The explorer in a real browser: headless Debian Chromium (/usr/bin/chromium, installed by .ci/run) driven by
Playwright, never a downloaded browser.

* Bad values typed into every numeric box (out of range above and below, not a number, text): the reason is shown in
  the page, the box snaps back to the value on screen and the case and model on screen are unchanged.
* The page's numbers against the command line's JSON for the same case (the independent reference:
  ``eigenfoil flutter --json`` run as a separate process, the same grid): the default model (the shift tuned as by
  ``--shift auto``, DEFAULT_STATES states, far field layer), after a change of states, of the shift (fixed), of u_bar
  (the branch's eigenvalue against the CLI's ``--locus`` at that u_bar) and of the Mach number. Tolerance: 1e-4
  relative on the speed index and frequency ratio (the readouts print 5 decimals; the computations are the same
  functions, so they agree to rounding).
* Screenshots of the default view and of a transonic case, into a scratch folder (the run leaves the clone as it
  was); ``EIGENFOIL_SCREENSHOTS=docs`` writes them into docs/, where the README shows them.

65 x 25 grid (the CLI's --grid 65x25). Skipped, with the reason, only where /usr/bin/chromium or the playwright package
is missing.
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
GRID = (65, 25)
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
    """The number input of the slider labelled ``label`` (viser draws a slider and a number box in one row; its
    labels may contain <wbr> break hints, hence the string value of the label)."""
    return page.locator(f"xpath=//label[normalize-space(.)='{label}']/ancestor::div"
                        "[contains(@class,'mantine-Flex-root')][1]//input[contains(@class,'NumberInput-input')]")


def set_number(page, label: str, value) -> None:
    box = number_box(page, label)
    box.click()
    box.fill(str(value))
    box.press("Enter")
    box.blur()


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


def test_bad_values_in_every_box(explorer, page):
    ex, pg = explorer, page
    an, view = ex.analysis, ex.view
    assert {bad_values(k, label)[0] for k, label in enumerate(BAD) if label not in EVERY_KIND} >= {"nan", "text"}
    for k, label in enumerate(BAD):
        handle = next(c.handle for c in ex.guard.controls.values() if c.handle.label == label)
        shown = handle.value
        for bad in bad_values(k, label):
            n = len(ex.refused)
            set_number(pg, label, bad)
            wait_for(lambda: len(ex.refused) > n, 10, f"{label} = {bad!r} refused")
            # the reason as the page shows it: the note's paragraph that starts with the control's label (a locator
            # on it, not the whole page's text, which is slow to read with the plots in it)
            note = pg.locator(f"xpath=//p[strong[starts-with(normalize-space(.), '{label}:')]]").first
            wait_for(lambda: note.count() and "refused" in note.inner_text(), 10,
                     f"the reason for {label} = {bad!r} in the page")
            line = note.inner_text()
            assert f"kept {shown:g}" in line, line
            if isinstance(bad, (int, float)):
                assert "outside" in line
            else:
                assert "not a number" in line or "empty box" in line
            wait_for(lambda: number_box(pg, label).input_value() not in ("", str(bad)) and
                     float(number_box(pg, label).input_value()) == pytest.approx(shown, abs=handle.step / 2), 10,
                     f"{label} box snapped back to {shown}")
            assert handle.value == shown
    assert ex.wait_idle(60)
    assert ex.analysis is an and ex.view is view  # nothing ran: the case and model on screen are unchanged
    assert not ex.errors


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

    # states: 40, the shift still tuned
    set_number(pg, "States (Arnoldi)", 40)
    wait_for(lambda: "Arnoldi-Ritz, **40** states" in ex.readout_md.content or
             "Arnoldi-Ritz, 40 states" in panel_text(pg), 120, "40 states in the page")
    assert ex.wait_idle(180)
    wait_for(lambda: ex.readouts.get("states") == 40 and ex.readouts.get("locus_ready"), 60, "locus of 40 states")
    time.sleep(0.5)
    check_flutter(pg, result(references["states"]))

    # a fixed shift, typed into the shift boxes
    # (near the flutter frequency: far from it a 40-state model is poor, and at M 0.8 its root locus then has two
    # branches so close that a change of 1e-13 in the operators swaps them: 0.61 or 0.57 at the shift 0.3 + 0.8j)
    set_number(pg, "Shift Re", 0.2)
    set_number(pg, "Shift Im", 0.5)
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
    finally:
        pg2.close()
