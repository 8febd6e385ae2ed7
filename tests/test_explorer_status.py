"""The explorer's readouts and its status line, server side (issue 38, items 4 and 5): the model's error near the
flutter frequency and over the band, progress on every wait (the eigenmode build included), and "ready" on the
command line only when the page is. A real viser server on 127.0.0.1 (tests/test_explorer.py's fixtures), and
``eigenfoil explore`` run as a user does, read by a raw websocket client as a newly opened page would be.

Small grids (65 x 25 and 33 x 13), NACA 64A010 at M = 0.75, alpha = 1 deg, Isogai case A.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("viser")
pytest.importorskip("trimesh")

from test_explorer import (  # noqa: E402  (the fixtures and helpers of the explorer's tests)
    ROM, ROOT, analysis, api_arnoldi, api_flutter, explorer, free_port, single_threaded_blas)

from eigenfoil.explorer.analysis import METHODS, Analysis, CaseSpec  # noqa: E402
from eigenfoil.explorer.app import Explorer  # noqa: E402

__all__ = ["analysis", "explorer", "single_threaded_blas"]  # fixtures used here


def test_error_readout_names_the_band_and_the_flutter_frequency(explorer, analysis):
    """Issue 38, item 4 (fails on the code before it, whose one "max error vs direct" readout was the band's, 0.79
    for a model that is good near flutter): the readout gives the error near the flutter frequency (the direct
    solves within NEAR_FLUTTER of the root locus's omega_bar) and over the named band separately, each equal to the
    API model's error against the direct solves."""
    from eigenfoil.explorer.readouts import NEAR_FLUTTER

    ex = explorer
    r = ex.readouts
    rom = api_arnoldi(analysis, 40)
    am, locus = api_flutter(analysis, rom)
    wf = locus.flutter.omega_bar
    w = analysis.omega_direct
    err = (np.abs(rom.outputs(w) - analysis.y_direct) / np.abs(analysis.y_direct).max(axis=0)).max(axis=(1, 2))
    near = np.abs(w - wf) <= NEAR_FLUTTER
    assert near.sum() >= 1
    assert r["near_flutter_omega"] == pytest.approx(wf, rel=1e-9)
    assert r["error_near_flutter"] == pytest.approx(err[near].max(), rel=1e-8)
    assert r["error_band"] == pytest.approx(err.max(), rel=1e-8) and r["error_band_at"] == w[np.argmax(err)]
    assert r["error_near_flutter"] < 0.5 * r["error_band"]  # better near flutter than at 0 (measured 0.066, 0.66)
    md = ex.readout_md.content
    assert "max error vs direct" not in md
    assert f"near flutter (omega_bar_f = {wf:.3g}" in md and f"{r['error_near_flutter']:.2e}" in md
    assert f"over the band 0 <= omega_bar <= 2: {r['error_band']:.2e}" in md


def test_progress_on_every_wait_the_eigenmode_build_included():
    """Issue 38, item 4 (fails on the code before it, where the eigenmode build said nothing for its whole run):
    while a background job the page waits for runs (here the eigenmode model: an LU and the Krylov rounds, several
    seconds on 33x13 with the absorbing layer), the status line is renewed at least every HEARTBEAT seconds once the
    wait has lasted SHOW_AFTER, says
    what the job is doing (the eigenmodes' operator applications and convergence), and shows the elapsed time once
    the wait is longer than SHOW_AFTER."""
    from eigenfoil.explorer.status import HEARTBEAT, SHOW_AFTER

    an = Analysis(CaseSpec("naca64a010", 0.75, 1.0, (33, 13)))
    ex = Explorer(analysis=an, rom=ROM, port=free_port(), animate=False)
    try:
        assert ex.wait_idle(120)
        ex.modes_in.value = 60
        t0 = time.monotonic()
        ex.method_in.value = METHODS["eigen"]
        assert ex.wait_idle(300)
        t1 = time.monotonic()
        assert ex.view.spec.method == "eigen" and ex.view.model.info["n_modes"] == 60
        log = [(t, text) for t, text in ex.status_log if t0 <= t <= t1]
    finally:
        ex.stop()
    assert t1 - t0 > SHOW_AFTER + 2 * HEARTBEAT, f"the eigenmode build took {t1 - t0:.1f} s only"
    # after SHOW_AFTER seconds of waiting, a renewal at least every HEARTBEAT seconds (0.5 s allowed for a loaded
    # machine's thread scheduling)
    times = [t0 + SHOW_AFTER] + [t for t, _ in log if t > t0 + SHOW_AFTER] + [t1]
    gaps = np.diff(times)
    assert gaps.max() <= HEARTBEAT + 0.5, f"no status for {gaps.max():.2f} s"
    assert any("eigenmodes, round 1:" in text and "operator applications" in text for _, text in log)
    assert any("converged" in text for _, text in log)
    late = [text for t, text in log if t - t0 > SHOW_AFTER + 0.5 and "computing the model" in text]
    bare = [text for text in late if not re.search(r"\[\d+ s\]", text)]
    assert late and not bare, bare[:3]


def page_state(port: int, seconds: float = 5.0, settle: float = 0.15) -> str:
    """The texts of the state the server replays to a newly connected page (its first frames, until none follows
    for ``settle`` seconds; at most ``seconds``), joined: what a browser opened now shows, not what follows."""
    import msgspec
    import viser
    import zstandard
    from websockets.sync.client import connect

    ws = connect(f"ws://127.0.0.1:{port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                 ping_interval=None)
    ws.send(msgspec.msgpack.encode({"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0],
                                    "position": [0.0, 0.0, 5.0], "fov": 1.0, "near": 0.01, "far": 100.0,
                                    "image_height": 600, "image_width": 800, "look_at": [0.0, 0.0, 0.0],
                                    "up_direction": [0.0, 0.0, 1.0]}))
    texts: list[str] = []

    def walk(o):
        if isinstance(o, str):
            texts.append(o)
        elif isinstance(o, dict):
            for v in o.values():
                walk(v)
        elif isinstance(o, (list, tuple)):
            for v in o:
                walk(v)

    t0 = time.time()
    try:
        while time.time() - t0 < seconds:
            try:
                raw = ws.recv(timeout=settle if texts else seconds)
            except TimeoutError:
                break
            # viser's frames: sizes of the msgpack payload (8 bytes, then 8 of its zstd form), the payload, binaries
            n = int.from_bytes(raw[8:16], "little")
            walk(msgspec.msgpack.decode(zstandard.ZstdDecompressor().decompress(raw[16:16 + n])))
    finally:
        ws.close()
    return "\n".join(texts)


def test_cli_explore_says_ready_only_when_the_page_is(tmp_path):
    """Issue 38, item 5 (fails on the code before it, which printed "[100%] ready" once the steady flow and the
    operators were computed, seconds before the page had a model or a flutter point): ``eigenfoil explore`` prints
    "ready" on stderr only when a page opened then shows the case's model and its flutter point (the readouts as
    the server sends them to a new page), and prints the model's progress before."""
    port = free_port()
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "eigenfoil.explorer", "explore", "--grid", "65x25", "--states", "40",
                          "--port", str(port)], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    lines = []
    try:
        t0 = time.time()
        while time.time() - t0 < 180:
            line = p.stderr.readline()
            if not line and p.poll() is not None:
                break
            lines.append(line.rstrip())
            if "ready" in line:
                break
        assert lines and "ready" in lines[-1], lines
        shown = page_state(port)
        assert re.search(r"\(root locus\): u_bar = [0-9]", shown), shown[-2000:]
        assert "root locus: computing" not in shown
        assert any(line.startswith("[") and "model" in line for line in lines[:-1]), lines
        assert not any("ready" in line for line in lines[:-1]), lines
    finally:
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
