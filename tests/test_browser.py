"""The explorer in a real browser: headless Debian Chromium (/usr/bin/chromium, installed by .ci/run) driven by
Playwright, never a downloaded browser. Loads the page, moves the reduced-velocity slider and the number-of-states
slider through their number boxes, and checks that the server saw the new values, that the readouts in the page show
the values the core API gives for those settings, and that the plots changed. Saves a screenshot to
recordings/explorer-browser-test.png (the test artifact; also the README's screenshot).

Skipped, with the reason, only where /usr/bin/chromium or the playwright package is missing.
"""
from __future__ import annotations

import os
import socket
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

from eigenfoil.core import aeroelastic as ae  # noqa: E402
from eigenfoil.core.eigenmodes import QuadraticPencil, blas_threads  # noqa: E402
from eigenfoil.core.reductors import arnoldi_rom  # noqa: E402
from eigenfoil.explorer.analysis import Analysis, CaseSpec, branch_state, u_bar_grid
from eigenfoil.explorer.app import Explorer

ROOT = Path(__file__).resolve().parents[1]
ARTIFACT = Path(os.environ.get("EIGENFOIL_ARTIFACTS", ROOT / "recordings")) / "explorer-browser-test.png"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def explorer():
    with blas_threads(1):
        an = Analysis(CaseSpec("naca64a010", 0.75, 1.0, (65, 25)))
        ex = Explorer(analysis=an, port=free_port(), animate=True)
        try:
            assert ex.wait_idle(60)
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


def plot_svg(page, index: int) -> str:
    return page.locator(".js-plotly-plot").nth(index).inner_html()


def api_model(ex, k):
    an = ex.analysis
    b, d = an.ops.inputs, an.ops.feedthrough
    with blas_threads(1):
        rom = arnoldi_rom(QuadraticPencil(an.ops.A0, an.ops.A1, an.ops.A2), b, k, shift=0.5 + 0.5j, T=an.ops.T0,
                          T1=an.ops.T1, d=d)
        am = ae.aeroelastic_model(rom, an.section, an.section.elastic_axis)
        locus = ae.root_locus(am, u_bar_grid(an.section))
    return rom, am, locus


def test_page_sliders_and_readouts(explorer, page):
    ex = explorer
    pg = page
    page.wait_for_selector(".js-plotly-plot", timeout=30000)
    wait_for(lambda: pg.locator(".js-plotly-plot").count() >= 3, what="three plots")
    svgs = [plot_svg(pg, i) for i in range(3)]

    # reduced velocity: the server sees the new value, the page shows the API's eigenvalue of the branch there
    rom, am, locus = api_model(ex, 40)
    set_number(pg, "Reduced velocity u_bar", 9.5)
    wait_for(lambda: ex.ubar_in.value == 9.5, what="server u_bar = 9.5")
    st = branch_state(am, locus, 9.5, locus.flutter.branch)
    wait_for(lambda: "At u_bar = 9.50" in panel_text(pg), what="u_bar readout in the page")
    text = panel_text(pg)
    assert f"damping {st['damping']:.5f}" in text and f"omega/omega_alpha {st['frequency_ratio']:.5f}" in text
    wait_for(lambda: plot_svg(pg, 2) != svgs[2], what="root-locus plot redrawn")

    # number of states: the model is rebuilt; readouts, flutter point and plots follow the API's model
    set_number(pg, "States (Arnoldi)", 24)
    wait_for(lambda: ex.states_in.value == 24, what="server states = 24")
    assert ex.wait_idle(60)
    rom, am, locus = api_model(ex, 24)
    assert ex.view.n_states == 24
    np.testing.assert_allclose(ex.view.model.outputs([0.3]), rom.outputs([0.3]), rtol=1e-8)
    u = locus.flutter.reduced_velocity
    wait_for(lambda: "Arnoldi-Ritz, 24 states" in panel_text(pg), what="states readout in the page")
    wait_for(lambda: f"u_bar = {u:.4f}" in panel_text(pg), what="flutter readout in the page")
    wait_for(lambda: "Eigenvalues (24 states)" in plot_svg(pg, 0), what="eigenvalue plot redrawn")
    assert plot_svg(pg, 1) != svgs[1]
    st = branch_state(am, locus, 9.5, locus.flutter.branch)
    wait_for(lambda: f"damping {st['damping']:.5f}" in panel_text(pg), what="branch readout for the new model")

    # a second tab shows the same state (the panel is shared by every client)
    pg2 = pg.context.browser.new_page()  # a second tab (its own browser context)
    try:
        pg2.goto(ex.url)
        wait_for(lambda: "Arnoldi-Ritz, 24 states" in panel_text(pg2), what="second tab shows 24 states")
        assert number_box(pg2, "Reduced velocity u_bar").input_value() == "9.5"
    finally:
        pg2.close()

    time.sleep(0.5)
    ARTIFACT.parent.mkdir(parents=True, exist_ok=True)
    pg.screenshot(path=str(ARTIFACT))
    assert ARTIFACT.stat().st_size > 10_000
    assert not ex.errors and not ex.refused
