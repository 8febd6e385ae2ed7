"""The browser explorer (explorer/app.py), server side: a real viser server on 127.0.0.1, driven through its GUI
handles (setting ``handle.value`` runs the callbacks, as a client's change does) and through a raw websocket client.
Every check compares what the explorer shows with what the core API gives for the same settings.

Small grid (65 x 25), NACA 64A010 at M = 0.75, alpha = 1 deg, Isogai case A (the paper's aeroelastic case).
"""
from __future__ import annotations

import logging
import math
import os
import random
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg as spla

pytest.importorskip("viser")
pytest.importorskip("trimesh")

from eigenfoil.core import aeroelastic as ae  # noqa: E402
from eigenfoil.core.conventions import SHOCK_MODELS  # noqa: E402
from eigenfoil.core.eigenmodes import QuadraticPencil, blas_threads  # noqa: E402
from eigenfoil.core.reductors import arnoldi_rom, eigenmode_rom  # noqa: E402
from eigenfoil.explorer.analysis import METHODS, MODE_RADIUS, Analysis, CaseSpec, RomSpec, _normalise_motion, \
    branch_state, u_bar_grid, vg_omegas
from eigenfoil.explorer.app import Explorer
from eigenfoil.explorer.viewer import listening_addresses

ROOT = Path(__file__).resolve().parents[1]
CASE = CaseSpec("naca64a010", 0.75, 1.0, (65, 25))
#: A fixed-shift model (the page's default is the tuned one of eigenfoil flutter, tests/test_browser.py checks it)
ROM = RomSpec("arnoldi", 0.5 + 0.5j, 40, auto=False)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module", autouse=True)
def single_threaded_blas():
    with blas_threads(1):
        yield


@pytest.fixture(scope="module")
def analysis():
    return Analysis(CASE)


@pytest.fixture
def explorer(analysis):
    ex = Explorer(analysis=analysis, rom=ROM, port=free_port(), animate=False)
    try:
        assert ex.wait_idle(60)
        yield ex
    finally:
        ex.stop()


def raw_client(ex):
    """A websocket client speaking viser's protocol (msgpack messages), registered as a client by the server once
    it has sent its first camera message, as the browser does."""
    import msgspec
    import viser
    from websockets.sync.client import connect

    n0 = len(ex.server.get_clients())
    ws = connect(f"ws://127.0.0.1:{ex.port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                 ping_interval=None)

    def drain():  # read what the server sends, as a browser does (else the connection backs up)
        try:
            while True:
                ws.recv()
        except Exception:
            pass

    threading.Thread(target=drain, daemon=True).start()
    ws.send(msgspec.msgpack.encode({"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0],
                                    "position": [0.0, 0.0, 5.0], "fov": 1.0, "near": 0.01, "far": 100.0,
                                    "image_height": 600, "image_width": 800, "look_at": [0.0, 0.0, 0.0],
                                    "up_direction": [0.0, 0.0, 1.0]}))
    t0 = time.time()
    while len(ex.server.get_clients()) <= n0 and time.time() - t0 < 10:
        time.sleep(0.02)
    assert len(ex.server.get_clients()) > n0
    return ws


def send_update(ws, uuid, value):
    import msgspec

    ws.send(msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}}))


def api_inputs(an):
    b, d = an.ops.inputs, an.ops.feedthrough
    return QuadraticPencil(an.ops.A0, an.ops.A1, an.ops.A2), b, d


def api_arnoldi(an, k, shift=0.5 + 0.5j):
    P, b, d = api_inputs(an)
    return arnoldi_rom(P, b, k, shift=shift, T=an.ops.T0, T1=an.ops.T1, d=d)


def api_flutter(an, rom):
    am = ae.aeroelastic_model(rom, an.section, an.section.elastic_axis)
    return am, ae.root_locus(am, u_bar_grid(an.section))


def trace(fig, name):
    for t in fig["data"]:
        if t.get("name") == name:
            return t
    raise KeyError(name)


def test_case_is_linearised_about_the_elastic_axis(analysis):
    assert analysis.axis == analysis.section.elastic_axis == -0.5
    assert analysis.y_direct.shape == (21, 2, 2)


def test_smaller_arnoldi_models_are_the_leading_part_of_larger_ones(analysis):
    """What makes the states slider cheap: the k-state model taken from a larger one at the same shift is the
    model arnoldi_rom(k) builds (same response, same Ritz values), block boundary or not."""
    big = analysis.arnoldi(0.5 + 0.5j, 60)
    assert big.n_states == 60
    w = np.linspace(0.0, 2.0, 41)
    for k in (6, 17, 40):
        m = analysis.arnoldi(0.5 + 0.5j, k)
        assert m.info.get("prefix_of") == 60
        ref = api_arnoldi(analysis, k)
        np.testing.assert_allclose(m.outputs(w), ref.outputs(w), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(np.sort_complex(m.poles()), np.sort_complex(ref.poles()), rtol=1e-9)


def test_initial_state_matches_the_api(explorer, analysis):
    ex = explorer
    rom = api_arnoldi(analysis, 40)
    w = analysis.omega_model
    np.testing.assert_allclose(ex.view.model.outputs(w), rom.outputs(w), rtol=1e-8, atol=1e-10)
    # the response plot shows the model (pitch, Re c_l) and the direct solution
    fig = ex.response_plot.figure
    np.testing.assert_allclose(trace(fig, "Re c_l model")["y"], rom.outputs(w)[:, 0, 1].real, rtol=1e-8)
    np.testing.assert_allclose(trace(fig, "direct solves (dots)")["y"], analysis.y_direct[:, 0, 1].real, rtol=1e-12)
    am, locus = api_flutter(analysis, rom)
    r = ex.readouts
    assert r["states"] == 40 and r["locus_ready"]
    assert r["flutter_u_bar"] == pytest.approx(locus.flutter.reduced_velocity, rel=1e-9)
    assert r["flutter_frequency_ratio"] == pytest.approx(locus.flutter.frequency_ratio, rel=1e-9)
    vg = ae.vg_from_rom(rom, analysis.section, vg_omegas(), analysis.axis)
    assert r["vg_u_bar"] == pytest.approx(vg.reduced_velocity, rel=1e-9)
    assert f"{locus.flutter.reduced_velocity:.4f}" in ex.readout_md.content


def test_states_slider_rebuilds_model_plots_and_readouts(explorer, analysis):
    ex = explorer
    before = {h: getattr(ex, h).figure.to_json() for h in ("eig_plot", "response_plot", "locus_plot")}
    ex.states_in.value = 24
    assert ex.view.n_states == 24 and ex.readouts["states"] == 24
    rom = api_arnoldi(analysis, 24)
    w = analysis.omega_model
    np.testing.assert_allclose(ex.view.model.outputs(w), rom.outputs(w), rtol=1e-8, atol=1e-10)
    # eigenvalue plot: the Ritz values of the API model near the shift
    ritz = trace(ex.eig_plot.figure, "Ritz values")
    shown = np.array(ritz["x"]) + 1j * np.array(ritz["y"])
    poles = rom.poles()
    assert all(np.min(np.abs(poles - z)) < 1e-8 * (1 + abs(z)) for z in shown) and len(shown) > 5
    assert ex.wait_idle(60)
    am, locus = api_flutter(analysis, rom)
    assert ex.readouts["flutter_u_bar"] == pytest.approx(locus.flutter.reduced_velocity, rel=1e-9)
    after = {h: getattr(ex, h).figure.to_json() for h in before}
    assert all(after[h] != before[h] for h in before)
    err = np.abs(rom.outputs(analysis.omega_direct) - analysis.y_direct).max(axis=0) / \
        np.abs(analysis.y_direct).max(axis=0)
    assert ex.readouts["max_error"] == pytest.approx(err.max(), rel=1e-8)


def test_shift_sliders(explorer, analysis):
    ex = explorer
    ex.shift_re_in.value = 0.3
    ex.shift_im_in.value = 0.8
    assert ex.wait_idle(60)  # a new shift: LU and Arnoldi on the background worker
    assert ex.view.model.shift == pytest.approx(0.3 + 0.8j)
    rom = api_arnoldi(analysis, 40, 0.3 + 0.8j)
    np.testing.assert_allclose(ex.view.model.outputs([0.1, 1.0]), rom.outputs([0.1, 1.0]), rtol=1e-8)
    s = trace(ex.eig_plot.figure, "shift")
    assert (s["x"][0], s["y"][0]) == pytest.approx((0.3, 0.8))


def test_reduced_velocity_slider(explorer, analysis):
    ex = explorer
    rom = api_arnoldi(analysis, 40)
    am, locus = api_flutter(analysis, rom)
    b = locus.flutter.branch
    assert ex.branch_in.value == f"branch {b}"  # the fluttering branch is selected by default
    for u in (3.0, 6.5, 9.0):
        ex.ubar_in.value = u
        lam = am.eigen(u)
        r = ex.readouts
        assert r["u_bar"] == u and r["speed_index"] == pytest.approx(u / math.sqrt(60.0))
        z = r["branch_damping"] + 1j * r["branch_frequency_ratio"]
        assert np.min(np.abs(lam - z)) < 1e-9
        ref = branch_state(am, locus, u, b)["eigenvalue"]
        assert z == pytest.approx(ref, abs=1e-12)
        # its eigenvector [h/c, alpha] (inverse iteration, AeroelasticModel.motion) against scipy's eigenvectors
        lam_v, X = am.eigen(u, vectors=True)
        j = int(np.argmin(np.abs(lam_v - z)))
        np.testing.assert_allclose(ex.vg_now["mode"], _normalise_motion(X[:, j]), rtol=1e-8, atol=1e-10)
        # the marker of the locus plot sits at that eigenvalue
        m = [t for t in ex.locus_plot.figure["data"] if t["name"] == f"branch {b}" and t["mode"] == "markers"][0]
        assert complex(m["x"][0], m["y"][0]) == pytest.approx(z, abs=1e-12)
        assert f"{u:.2f}" in ex.readout_md.content
    # beyond flutter the branch is unstable, below it stable
    ex.ubar_in.value = round(locus.flutter.reduced_velocity + 1.0, 2)
    assert ex.readouts["branch_damping"] > 0
    ex.ubar_in.value = round(locus.flutter.reduced_velocity - 1.0, 2)
    assert ex.readouts["branch_damping"] < 0
    # the airfoil moves with the branch's eigenvector [h/c, alpha] (alpha = 1 normalisation)
    mode = ex.vg_now["mode"]
    assert mode[1] == pytest.approx(1.0)
    h, a = ex.airfoil_motion(0.0)
    assert abs(a) > 0


def test_eigenmode_method_modes_and_corrections(explorer, analysis):
    ex = explorer
    ex.modes_in.value = 30
    ex.corrections_in.value = 2
    ex.method_in.value = METHODS["eigen"]
    assert ex.wait_idle(120)
    m = ex.view.model
    assert m.kind == "eigenmode" and m.info["n_modes"] == 30 and m.info["n_corrections"] == 2
    P, b, d = api_inputs(analysis)
    # the 30 eigenvalues nearest the shift by a second method: ARPACK (scipy's eigs) on the shift-inverted pencil
    s = 0.5 + 0.5j
    theta = spla.eigs(P.factor(s).linear_operator(), k=30, which="LM", return_eigenvectors=False, tol=1e-12)
    np.testing.assert_allclose(np.sort_complex(m.info["eigenvalues"]), np.sort_complex(s + 1 / theta),
                               rtol=1e-7, atol=1e-8)
    # the model is the API's eigenmode model of the explorer's spectrum (its left and right vectors)
    sp = ex.analysis.cached_spectrum(s, 30)
    assert sp is not None and len(sp) == 30
    rom = eigenmode_rom(P, b, spectrum=sp, n_corrections=2, T=analysis.ops.T0, T1=analysis.ops.T1, d=d)
    w = analysis.omega_direct
    np.testing.assert_allclose(m.outputs(w), rom.outputs(w), rtol=1e-6, atol=1e-8)
    assert ex.readouts["modes"] == 30 and ex.readouts["corrections"] == 2
    ex.corrections_in.value = 4  # cached spectrum: synchronous
    assert ex.view.model.info["n_corrections"] == 4
    assert trace(ex.eig_plot.figure, "eigenvalues")  # the eigenvalue plot names them as eigenvalues


def test_refuses_bad_client_values(explorer):
    """A raw websocket client (as a browser would be) sends values that are not numbers or out of range."""
    ex = explorer
    uuid = ex.states_in._impl.uuid
    k0 = ex.view.n_states
    ws = raw_client(ex)
    try:
        for bad in ("abc", 1e9, -3, 12.5, None, [1, 2], float("nan")):
            send_update(ws, uuid, bad)
        send_update(ws, ex.method_in._impl.uuid, "no such method")
        send_update(ws, uuid, 20)
        t0 = time.time()
        while ex.readouts.get("states") != 20 and time.time() - t0 < 20:
            time.sleep(0.05)
    finally:
        ws.close()
    assert ex.view.n_states == 20 != k0  # the good value got through, the bad ones were refused
    assert len(ex.refused) == 8 and ex.states_in.value == 20
    assert ex.readouts["states"] == 20
    assert urllib.request.urlopen(f"http://127.0.0.1:{ex.port}/", timeout=10).status == 200


def test_case_recompute_in_background_latest_wins(explorer, analysis):
    ex = explorer
    ex.mach_in.value = 0.72
    ex.mach_in.value = 0.7  # supersedes 0.72 if that one has not started yet
    t0 = time.perf_counter()
    assert ex.progress_bar.visible or ex.analysis.spec.mach != 0.75
    # the page stays responsive while the case is computed
    assert urllib.request.urlopen(f"http://127.0.0.1:{ex.port}/", timeout=5).status == 200
    ex.ubar_in.value = 4.0  # a slider on the old case still answers at once
    assert time.perf_counter() - t0 < 1.5
    assert ex.wait_idle(120)
    assert ex.analysis.spec.mach == 0.7 and ex.readouts["case"].startswith("naca64a010 M = 0.7,")
    from eigenfoil.core.steady import solve_steady

    ref = solve_steady(ex.analysis.grid, 0.7, 1.0)
    # Newton started from the case on screen (warm start): the same flow to the solver's tolerance (1e-10 scaled
    # residual), not to the last digit of a cold start
    assert ex.analysis.warm_start
    assert ex.analysis.steady.cl == pytest.approx(ref.cl, rel=1e-7)
    assert ex.mach_range[1] == pytest.approx(float(ref.node_mach[:, : ex.analysis.field_rings()].max()))
    # an unknown airfoil is refused before anything runs, with its reason in the Case folder; the box snaps back
    ex.airfoil_in.value = "no-such-airfoil"
    assert ex.wait_idle(60)
    assert "no-such-airfoil" in ex.case_note.content and "refused" in ex.case_note.content
    assert ex.airfoil_in.value == "naca64a010" and ex.analysis.spec.mach == 0.7 and ex.refused[-1][0] == "Airfoil"
    # a case that does not converge is reported in the page; the controls snap back to the case shown
    ex.alpha_in.value = 5.0
    ex.mach_in.value = 0.88
    assert ex.wait_idle(120)
    if ex.case_error:  # (on this grid it may converge: then it is shown)
        assert "failed" in ex.case_note.content and ex.mach_in.value == ex.analysis.spec.mach


def test_shock_model_dropdown_recomputes_the_case_with_it(explorer):
    """The Shock model dropdown (Case folder) recomputes the case with another model (the default is the vorticity
    model, the page switches to the entropy one and back): the steady flow is that model's (against a cold start
    of core.steady, a second solve), the operators are linearised about it, and the readouts and the case line say
    which model is on screen."""
    ex = explorer
    first, other = SHOCK_MODELS[:2]
    assert ex.readouts["shock_model"] == first and f"{first} shocks" in ex.readouts["case"]
    cl_first = ex.analysis.steady.cl
    from eigenfoil.core.steady import solve_steady

    ex.shock_model_in.value = other
    assert ex.wait_idle(120)
    an = ex.analysis
    assert an.spec.shock_model == other and an.steady.flow.shock_model == other
    assert an.ops.steady is an.steady
    ref = solve_steady(an.grid, 0.75, 1.0, shock_model=other)
    assert an.steady.cl == pytest.approx(ref.cl, rel=1e-7)
    # the weak upper shock (M 1.03 ahead of it on this grid) loses total pressure, which the two models take into
    # the flow differently (the speed behind it, the Kutta row, the shock factors): c_l moves (measured by 6.9e-6 of
    # itself, 70 times the 1e-7 to which a second solve of the same model repeats it, above)
    assert abs(an.steady.cl - cl_first) > 1e-6 * abs(cl_first)
    assert ex.readouts["shock_model"] == other and f"{other} shocks" in ex.readouts["case"]
    ex.shock_model_in.value = first
    assert ex.wait_idle(120)
    assert ex.analysis.spec.shock_model == first and ex.analysis.steady.cl == pytest.approx(cl_first, rel=1e-7)
    assert not ex.errors


def test_mach_step_of_the_tuned_model_starts_from_the_shown_case(analysis):
    """A new Mach number with the shift 'auto': the model about the previous case's tuned shift is shown first,
    then the tuned one, tuned from it (one pass); its flutter point is that of core.flutter_case.flutter_rom from
    the default start (the command line's), to the tuning's tolerance (the tuning stops when omega_f moves by less
    than AUTO_SHIFT_TOL = 2 %, so two starts end on shifts up to 2 % apart: 40 states on 65x25 then differ by 2.2e-4
    in speed index; 1e-3 asserted)."""
    from eigenfoil.core.flutter_case import flutter_rom

    ex = Explorer(analysis=analysis, rom=RomSpec(states=40), port=free_port(), animate=False)
    try:
        assert ex.wait_idle(120) and ex.view.spec.tuned
        shown = ex.view.model.shift
        seen = []
        orig = ex._show_view
        ex._show_view = lambda an, view: (seen.append((view.provisional, view.model.shift)), orig(an, view))[1]
        ex.mach_in.value = 0.76
        assert ex.wait_idle(120) and ex.analysis.spec.mach == 0.76
        assert seen[0] == (True, shown)  # first the model about the shown case's tuned shift
        assert seen[-1][0] is False and ex.view.spec.tuned and len(ex.view.shifts) == 1  # then one tuning pass
        an = ex.analysis
        _, _, loc, shifts, _ = flutter_rom(an.ops, an.section, 40, "auto", u_bar_grid(an.section))
        assert ex.readouts["flutter_speed_index"] == pytest.approx(loc.flutter.speed_index, rel=1e-3)
        assert ex.readouts["flutter_frequency_ratio"] == pytest.approx(loc.flutter.frequency_ratio, rel=1e-3)
        assert an.y_direct is not None and math.isfinite(ex.readouts["max_error"])  # the direct response followed
    finally:
        ex.stop()


def test_many_clients_and_rapid_changes(explorer, analysis, caplog):
    """Five websocket clients connected, 200 slider changes from five threads in under 10 s: serialised, the
    latest value wins, no error logged, the server still answers."""
    ex = explorer
    caplog.set_level(logging.WARNING)
    clients = [raw_client(ex) for _ in range(5)]
    try:
        rng = random.Random(0)
        values = [[rng.randint(8, 40) for _ in range(20)] for _ in range(5)]
        ubars = [[round(rng.uniform(1, 20), 2) for _ in range(20)] for _ in range(5)]

        def drive(i):  # each client sends its changes over its own websocket, as a dragging browser does
            for k, u in zip(values[i], ubars[i]):
                send_update(clients[i], ex.states_in._impl.uuid, k)
                send_update(clients[i], ex.ubar_in._impl.uuid, u)
                time.sleep(0.02)

        t0 = time.perf_counter()
        threads = [threading.Thread(target=drive, args=(i,)) for i in range(5)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        elapsed = time.perf_counter() - t0
        time.sleep(1.0)  # the last messages are still in flight
        t1 = time.time()
        while (ex.readouts.get("states") != ex.states_in.value or ex.readouts.get("u_bar") != ex.ubar_in.value
               or not ex.worker.wait_idle(0.1)) and time.time() - t1 < 30:
            time.sleep(0.1)
        last = ex.states_in.value
        assert ex.view.n_states == last  # the latest value won
        assert ex.readouts["u_bar"] == ex.ubar_in.value
        rom = api_arnoldi(analysis, last)
        np.testing.assert_allclose(ex.view.model.outputs([0.5]), rom.outputs([0.5]), rtol=1e-8)
        assert elapsed < 10.0, f"200 changes took {elapsed:.1f} s"
        assert urllib.request.urlopen(f"http://127.0.0.1:{ex.port}/", timeout=5).status == 200
    finally:
        for c in clients:
            c.close()
    bad = [r for r in caplog.records if r.levelno >= logging.ERROR]
    assert not bad, [r.getMessage() for r in bad]
    assert not ex.errors


#: Issue 38, item 2: what was typed, and what the server must make of it (the number it reads, or the words of its
#: reason). Before, viser's number box sent 13 for "1e3", 19 for "1e9", 0.5 for "\u22120.5", 0.81 for "0.8.1" and
#: 1308 for "1e308".
TYPED = [("states", "1e3", None, "1000 is outside 6 to 160"),
         ("ubar", "1e9", None, "1000000000 is outside 0.5 to"),
         ("mach", "\u22120.5", None, "-0.5 is outside 0.05 to 0.88"),
         ("mach", "0.8.1", None, "not a number"),
         ("ubar", "1e308", None, "1e+308 is outside"),
         ("mach", "0,8", None, "a comma is not read"),
         ("alpha", "garbage", None, "not a number"),
         ("states", "", None, "an empty box"),
         ("states", "12.5", None, "12.5 is not a whole number"),
         ("ubar", "1e400", None, "too large a number"),
         ("ubar", "nan", None, "not a number"),
         ("ubar", "  6.25e0 ", 6.25, None),
         ("amplitude", "\u22120", 0.0, None),
         ("states", "2.4E1", 24, None),
         ("shift_re", "\u22120.25", -0.25, None)]


def test_typed_numbers_are_read_as_typed(explorer):
    """Issue 38, item 2 (fails on the code before it, where the page's number boxes rewrote the text and the server
    never saw it): the text a browser sends from a number box (a raw websocket client sends what the page's text box
    sends) is read as typed: scientific notation, a Unicode minus as a minus; a comma, garbage, an empty box, a
    fraction for an integer control, a number out of range or too large are refused with their reason in the folder's
    note and the box shows the value on screen again; nothing else changes. An accepted value reaches the model."""
    ex = explorer
    ws = raw_client(ex)
    try:
        for name, text, want, reason in TYPED:
            slider, box = getattr(ex, f"{name}_in"), getattr(ex, f"{name}_box")
            c = next(c for c in ex.guard.controls.values() if c.handle is slider)
            an, view, before, n = ex.analysis, ex.view, slider.value, len(ex.refused)
            send_update(ws, box._impl.uuid, text)
            t0 = time.time()
            while box.value != text and not ex.guard.pending() and time.time() - t0 < 5:  # the text has arrived
                time.sleep(0.01)
            assert ex.wait_idle(120)
            if want is None:
                assert len(ex.refused) == n + 1 and ex.refused[-1] == (c.label(), text), (text, ex.refused[-1:])
                assert reason in c.note.content and f"{text!r} refused" in c.note.content, c.note.content
                assert slider.value == before and box.value == c.box.value == _shown(before, c.integer)
                assert ex.analysis is an and ex.view is view  # the case and the model on screen are unchanged
            else:
                assert len(ex.refused) == n and slider.value == want and type(slider.value) is type(before), text
                assert "refused" not in c.note.content
                assert box.value == _shown(want, c.integer)
    finally:
        ws.close()
    assert ex.view.n_states == 24 and ex.view.model.shift == pytest.approx(-0.25 + 0.5j)
    assert ex.readouts["u_bar"] == 6.25
    assert not ex.errors


def _shown(v, integer):
    from eigenfoil.explorer.inputs import show_value

    return show_value(v, integer)


def test_keystrokes_are_read_once_typing_pauses(explorer):
    """A text box sends every keystroke; only the text standing when typing pauses is read: typing 0.7 into the
    Mach box sends 0, 0. and 0.7, and the 0 (outside the range) is not refused, nor is a case of M = 0 asked for."""
    ex = explorer
    ws = raw_client(ex)
    try:
        n = len(ex.refused)
        for text in ("0", "0.", "0.7"):
            send_update(ws, ex.mach_box._impl.uuid, text)
            time.sleep(0.05)
        time.sleep(0.2)
        assert ex.guard.pending()
        assert ex.wait_idle(120)
    finally:
        ws.close()
    assert len(ex.refused) == n and ex.analysis.spec.mach == 0.7 and ex.mach_box.value == "0.7"


def test_listens_on_localhost_only(explorer):
    assert listening_addresses(explorer.port) == ["127.0.0.1"]


def test_mode_selector(explorer, analysis):
    """The selected mode is drawn from its shape on the grid: the Ritz vector of the API's model."""
    ex = explorer
    rom = api_arnoldi(analysis, 40)
    nu, W = np.linalg.eig(np.asarray(rom.E))
    lam = rom.shift + 1.0 / nu
    order = np.argsort(np.abs(lam - rom.shift))
    J = analysis.field_rings(MODE_RADIUS)
    for k in (0, 3):
        ex.mode_in.value = ex.mode_in.options[k]
        ref = analysis.ops.system.grid_field(np.asarray(rom.basis) @ W[:, order[k]])[:, :J]
        assert ex.mode_in.value.startswith(f"mode {k}: {lam[order[k]].real:+.3f}")
        z = ex.meshes["mode"].vertices[:, 2].reshape(ref.shape)  # 0.25 Re(F e^{j phase}) / max |F|
        F = ex.view.mode_fields[:, :J, k]
        np.testing.assert_allclose(z, 0.25 * np.real(F * np.exp(1j * ex._phase)) / np.abs(F).max(), atol=1e-12)
        c = np.vdot(ref.ravel(), F.ravel()) / np.vdot(ref.ravel(), ref.ravel())  # same shape up to a complex factor
        assert np.abs(F - c * ref).max() < 1e-8 * np.abs(F).max()


def test_export(explorer, tmp_path):
    """The export button (clicked by a client) writes GLB, PLY, the state and a Rerun recording."""
    import trimesh

    ex = explorer
    ex.recordings = tmp_path
    ws = raw_client(ex)
    try:
        send_update(ws, ex.export_btn._impl.uuid, True)
        wait = time.time()
        while not list(tmp_path.glob("*.rrd")) and time.time() - wait < 60:
            time.sleep(0.1)
    finally:
        ws.close()
    time.sleep(0.2)
    files = sorted(tmp_path.iterdir())
    out = {"glb": next(p for p in files if p.suffix == ".glb"),
           "ply_mach": next(p for p in files if p.name.endswith("-mach.ply")),
           "recording": next(p for p in files if p.suffix == ".rrd"),
           "state": next(p for p in files if p.suffix == ".json")}
    assert "Exported" in ex.export_md.content
    glb = trimesh.load(out["glb"], force="scene")
    assert set(glb.geometry) >= {"mach", "airfoil", "mode"}
    mach = trimesh.load(out["ply_mach"], process=False)
    J = ex.analysis.field_rings()
    assert len(mach.vertices) == ex.analysis.grid.ni * J
    from rerun.chunk import RrdReader

    chunks = list(RrdReader(str(out["recording"])).stream().to_chunks())
    paths = {c.entity_path for c in chunks}
    assert any(p.startswith("/case/steady") for p in paths) and any("locus" in p for p in paths)
    # issue 38, item 9: the root locus's timeline has a name a reader understands, not "u_bar_x1000"
    from eigenfoil.explorer.recording import TL_UBAR

    names = {n for c in chunks if "locus" in c.entity_path for n in c.to_record_batch().schema.names}
    assert TL_UBAR == "reduced velocity (1000 u_bar)" and TL_UBAR in names
    assert not any("x1000" in n for n in names)
    assert out["state"].exists() and not list(tmp_path.glob("*.part"))


def test_cli_explore_serves_on_localhost(tmp_path):
    port = free_port()
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "eigenfoil.explorer", "explore", "--grid", "65x25", "--mach", "0.5",
                          "--port", str(port)], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        line = ""
        t0 = time.time()
        while "eigenfoil explorer:" not in line and time.time() - t0 < 60:
            line = p.stdout.readline()
            if not line and p.poll() is not None:
                break
        assert f"http://127.0.0.1:{port}" in line, (line, p.stderr.read() if p.poll() is not None else "")
        assert urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10).status == 200
        assert listening_addresses(port) == ["127.0.0.1"]
    finally:
        p.send_signal(signal.SIGTERM)
        try:
            rc = p.wait(30)
        except subprocess.TimeoutExpired:
            p.kill()
            rc = p.wait()
    assert rc == 0


def test_cli_explore_bad_input():
    from eigenfoil.explorer.cli import main
    import io

    err = io.StringIO()
    assert main(["explore", "--mach", "1.5"], io.StringIO(), err) == 2 and "--mach" in err.getvalue()
    err = io.StringIO()
    assert main(["explore", "--shift", "x"], io.StringIO(), err) == 2 and "--shift" in err.getvalue()
    err = io.StringIO()
    assert main(["explore", "--structure", "nope"], io.StringIO(), err) == 2 and "structure" in err.getvalue()
    err = io.StringIO()
    assert main(["explore", "--shock-model", "nope"], io.StringIO(), err) == 2 and "--shock-model" in err.getvalue()
