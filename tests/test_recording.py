"""Rerun recordings (explorer/recording.py, ``eigenfoil record`` / ``eigenfoil view``), read back with rerun's own
reader (rerun.chunk.RrdReader) and compared with what the solver's API returns for the same case; every file the
tests write is checked with ``rerun rrd verify``; the viewer is started for real and must listen on 127.0.0.1 only.

Small grid (65x25). The rerun CLI runs with a temporary HOME in which analytics were disabled first.
"""
from __future__ import annotations

import io
import math
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from conftest import with_stderr_on_a_terminal

rr = pytest.importorskip("rerun")
psutil = pytest.importorskip("psutil")
from rerun.chunk import RrdReader  # noqa: E402

from eigenfoil.core.conventions import EIGEN_FAR_FIELD  # noqa: E402
from eigenfoil.core.flutter_case import run_case  # noqa: E402
from eigenfoil.core.eigenmodes import QuadraticPencil, blas_threads, circle, eigenmodes  # noqa: E402
from eigenfoil.core.geometry import load_airfoil  # noqa: E402
from eigenfoil.core.reductors import eigenmode_rom  # noqa: E402
from eigenfoil.core.unsteady import frequency_response  # noqa: E402
from eigenfoil.explorer import cli  # noqa: E402
from eigenfoil.explorer import recording as R  # noqa: E402
from eigenfoil.explorer import viewer as V

ROOT = Path(__file__).resolve().parents[1]
AIRFOIL, MACH, ALPHA, GRID, STATES = "naca64a010", 0.75, 0.0, (65, 25), 37
CASE_ARGS = ["--airfoil", AIRFOIL, "--mach", str(MACH), "--alpha", str(ALPHA), "--grid", f"{GRID[0]}x{GRID[1]}",
             "--states", str(STATES)]
OMEGA = np.linspace(0.0, 1.5, 16)
RECORD_ARGS = CASE_ARGS + ["--omega", "0:1.5:16", "--modes", "2", "--phases", "4"]
REGION = circle(0.0, 0.5, 0.8)  # the CLI's default region
TIGHT = dict(rtol=1e-12, atol=1e-13)  # "equal": same computation in the same process, only round-off may differ


# ----------------------------------------------------------------------------------------------------------------------
# helpers


@pytest.fixture(scope="module")
def rerun_env(tmp_path_factory):
    """Environment for rerun CLI processes: a temporary HOME with analytics disabled, single-threaded BLAS."""
    home = tmp_path_factory.mktemp("home")
    env = dict(os.environ, HOME=str(home), XDG_CONFIG_HOME=str(home / ".config"),
               XDG_DATA_HOME=str(home / ".local" / "share"), OPENBLAS_NUM_THREADS="1",
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    subprocess.run([V.rerun_executable(), "analytics", "disable"], env=env, check=True, capture_output=True,
                   timeout=60)
    return env


def verify(path, env) -> None:
    out = subprocess.run([V.rerun_executable(), "rrd", "verify", str(path)], env=env, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]


def read(path) -> dict:
    """entity path -> list of record batches (all chunks of the recording store)."""
    out: dict[str, list] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def values(batches, column) -> list:
    """All rows of a column over the batches of one entity (rows where it is absent skipped)."""
    rows = []
    for b in batches:
        if column in b.schema.names:
            rows += [v for v in b.column(column).to_pylist() if v is not None]
    return rows


def timed(batches, timeline, column) -> dict:
    """{time: value} of a column on a timeline."""
    out = {}
    for b in batches:
        if column in b.schema.names and timeline in b.schema.names:
            for t, v in zip(b.column(timeline).to_pylist(), b.column(column).to_pylist()):
                if v is not None:
                    out[t] = v
    return out


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(argv, stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def listening(pids) -> list:
    """(ip, port) of every listening TCP socket of these processes."""
    found = []
    for c in psutil.net_connections(kind="inet"):
        if c.status == psutil.CONN_LISTEN and c.pid in pids:
            found.append((c.laddr.ip, c.laddr.port))
    return found


def listeners_on(port) -> list:
    return [c.laddr.ip for c in psutil.net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN and c.laddr.port == port]


def tree(pid) -> set:
    p = psutil.Process(pid)
    return {pid} | {c.pid for c in p.children(recursive=True)}


def fetch(url, timeout=10.0) -> str:
    with urllib.request.urlopen(url, timeout=timeout) as resp:
        assert resp.status == 200
        return resp.read().decode(errors="replace")


def read_line(proc, prefix, timeout) -> str:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        line = proc.stdout.readline()
        if not line:
            if proc.poll() is not None:
                raise AssertionError(f"process exited ({proc.returncode}) before printing {prefix!r}: "
                                     f"{proc.stderr.read()[-2000:]}")
            continue
        if line.startswith(prefix):
            return line.strip()
    raise AssertionError(f"no line starting with {prefix!r} within {timeout} s")


def interruptible():
    """preexec_fn of the served processes: they take SIGINT as from a terminal even when this run inherited it
    ignored (a job started in the background by a non-interactive shell), since Python installs its
    KeyboardInterrupt handler only over the default disposition."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def stop(proc, sig=signal.SIGINT, timeout=20.0) -> int:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise AssertionError("process did not stop on SIGINT")
    return proc.returncode


# ----------------------------------------------------------------------------------------------------------------------
# the case, recorded and recomputed through the API


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, rerun_env):
    path = tmp_path_factory.mktemp("rec") / "case.rrd"
    t0 = time.perf_counter()
    code, out, err = run_cli(["record", *RECORD_ARGS, "-o", str(path)])
    seconds = time.perf_counter() - t0
    assert code == 0, err
    assert out.startswith(f"saved {path}")
    verify(path, rerun_env)
    return path, read(path), seconds


@pytest.fixture(scope="module")
def api():
    """The same case through the API (run_case, eigenmodes, eigenmode_rom, frequency_response)."""
    with blas_threads(1):
        case = run_case(load_airfoil(AIRFOIL), MACH, ALPHA, grid=GRID, states=STATES,
                            far_field=EIGEN_FAR_FIELD)  # record's defaults: shift "auto", local far field
        ops = case.ops
        pencil = QuadraticPencil(ops.A0, ops.A1, ops.A2)
        spectrum = eigenmodes(pencil, region=REGION, left=True)
        b, d = ops.inputs, ops.feedthrough
        emodel = eigenmode_rom(pencil, b, spectrum=spectrum, n_corrections=5, T=ops.T0, T1=ops.T1, d=d)
        direct = frequency_response(ops, OMEGA)
    return {"case": case, "spectrum": spectrum, "eigenmode": emodel.outputs(OMEGA), "arnoldi": case.rom.outputs(OMEGA),
            "direct": direct}


def test_entity_tree(recorded):
    _, ents, _ = recorded
    expected = {
        "/case/info", "/case/grid/lines", "/case/grid/airfoil", "/case/steady/mach", "/case/steady/mach_scale",
        "/case/steady/mach_scale/ticks", "/case/steady/cp/upper", "/case/steady/cp/lower",
        "/case/steady/newton/log10_residual", "/case/steady/newton/mach", "/case/spectrum/eigenvalues",
        "/case/spectrum/region", "/case/spectrum/shift", "/case/spectrum/krylov", "/case/spectrum/ritz",
        "/case/spectrum/selected", "/case/modes/shape", "/case/modes/mode_00", "/case/modes/mode_01",
        "/case/modes/phase/mode_00", "/case/modes/phase/mode_01", "/case/plots/newton/series/log10_residual",
        "/case/response/omega", "/case/locus/branch_00", "/case/locus/flutter", "/case/locus/current",
        "/case/locus/damping/branch_00", "/case/locus/frequency/branch_00",
    }
    expected |= {f"/case/response/{m}/{mo}/{q}" for m in ("direct", "eigenmode", "arnoldi") for mo in R.MOTIONS
                 for q in R.OUTPUTS}
    expected |= {f"/case/plots/response/{mo}_{q}/series/{m}_{p}" for m in ("direct", "eigenmode", "arnoldi")
                 for mo in R.MOTIONS for q in ("cl", "cm") for p in ("Re", "Im")}
    assert expected <= set(ents), sorted(expected - set(ents))
    assert "/case/modes/mode_02" not in ents  # --modes 2
    # the blueprint store is in the file too (a default layout)
    assert RrdReader(recorded[0]).blueprints()


def test_steady_field_and_newton_history(recorded, api):
    _, ents, _ = recorded
    flow = api["case"].steady
    np.testing.assert_allclose(values(ents["/case/steady/mach"], "mach")[0], flow.node_mach.ravel(), **TIGHT)
    for side in ("upper", "lower"):
        x, cp, _ = flow.surface.side(side)
        np.testing.assert_allclose(values(ents[f"/case/steady/cp/{side}"], "x")[0], x, **TIGHT)
        np.testing.assert_allclose(values(ents[f"/case/steady/cp/{side}"], "cp")[0], cp, **TIGHT)
    mesh = values(ents["/case/steady/mach"], "Mesh3D:vertex_positions")[0]
    assert len(mesh) == flow.grid.x.size
    np.testing.assert_allclose(np.array(mesh)[:, :2], np.stack([flow.grid.x.ravel(), flow.grid.y.ravel()], 1),
                               atol=1e-6)  # float32 positions
    res = timed(ents["/case/steady/newton/log10_residual"], R.TL_NEWTON, "Scalars:scalars")
    assert sorted(res) == [s.iteration for s in flow.history]
    np.testing.assert_allclose([res[s.iteration][0] for s in flow.history],
                               [math.log10(s.residual) for s in flow.history], **TIGHT)


def test_eigenvalues_and_modes(recorded, api):
    _, ents, _ = recorded
    spec = api["spectrum"]
    ev = ents["/case/spectrum/eigenvalues"]
    lam = np.array(values(ev, "re")[0]) + 1j * np.array(values(ev, "im")[0])
    assert lam.size == len(spec) > 0
    np.testing.assert_allclose(lam, spec.eigenvalues, **TIGHT)
    pos = np.array(values(ev, "Points2D:positions")[0])
    np.testing.assert_allclose(pos, np.stack([spec.eigenvalues.real, -spec.eigenvalues.imag], 1), atol=1e-6)
    sh = ents["/case/spectrum/shift"]
    assert complex(values(sh, "re")[0][0], values(sh, "im")[0][0]) == spec.sigma
    ritz = ents["/case/spectrum/ritz"]
    np.testing.assert_allclose(np.array(values(ritz, "re")[0]) + 1j * np.array(values(ritz, "im")[0]),
                               api["case"].rom.info["ritz"], **TIGHT)
    # the Krylov rounds were logged as they happened; the last reported set is the final one
    kry = timed(ents["/case/spectrum/krylov"], R.TL_KRYLOV, "re")
    assert kry
    ops = api["case"].ops
    shape = ents["/case/modes/shape"]
    re = timed(shape, R.TL_MODE, "mode_re")
    im = timed(shape, R.TL_MODE, "mode_im")
    assert sorted(re) == [0, 1]
    for k in (0, 1):
        f = ops.system.grid_field(spec.right[:, k]).ravel()
        np.testing.assert_allclose(np.array(re[k]) + 1j * np.array(im[k]), f, **TIGHT)
        assert timed(shape, R.TL_MODE, "eigenvalue_re")[k] == [spec.eigenvalues[k].real]
    # the phase animation: 4 colour frames per mode
    assert sorted(timed(ents["/case/modes/phase/mode_00"], R.TL_PHASE, "Mesh3D:vertex_colors")) == [0, 1, 2, 3]
    assert values(ents["/case/modes/mode_01"], "eigenvalue_im")[0] == [spec.eigenvalues[1].imag]


def test_frequency_responses(recorded, api):
    _, ents, _ = recorded
    np.testing.assert_array_equal(values(ents["/case/response/omega"], "omega")[0], OMEGA)
    seq = [round(1000 * w) for w in OMEGA]
    for method in ("direct", "eigenmode", "arnoldi"):
        for k, motion in enumerate(R.MOTIONS):
            if method == "direct":
                cl, cm = api["direct"][motion].cl, api["direct"][motion].cm
            else:
                cl, cm = api[method][:, 0, k], api[method][:, 1, k]
            ref = {"cl_re": cl.real, "cl_im": cl.imag, "cm_re": cm.real, "cm_im": cm.imag}
            for q, v in ref.items():
                got = timed(ents[f"/case/response/{method}/{motion}/{q}"], R.TL_OMEGA, "Scalars:scalars")
                assert sorted(got) == seq
                np.testing.assert_allclose([got[s][0] for s in seq], v, **TIGHT, err_msg=f"{method} {motion} {q}")


def test_root_locus_and_flutter(recorded, api):
    _, ents, _ = recorded
    locus = api["case"].locus
    ev = locus.eigenvalues
    np.testing.assert_array_equal(values(ents["/case/locus"], "u_bar")[0], locus.u_bar)
    branches = sorted(e for e in ents if e.startswith("/case/locus/branch_"))
    assert len(branches) == ev.shape[1]
    for b in range(ev.shape[1]):
        bat = ents[f"/case/locus/branch_{b:02d}"]
        np.testing.assert_allclose(np.array(values(bat, "re")[0]) + 1j * np.array(values(bat, "im")[0]), ev[:, b],
                                   **TIGHT)
        assert values(bat, "structural")[0] == [bool(locus.branch_is_structural[b])]
        assert len(values(bat, "LineStrips2D:strips")[0]) == locus.u_bar.size - 1  # one segment per interval
    seq = [round(1000 * u) for u in locus.u_bar]
    for b in locus.structural_branches:
        d = timed(ents[f"/case/locus/damping/branch_{b:02d}"], R.TL_UBAR, "Scalars:scalars")
        f = timed(ents[f"/case/locus/frequency/branch_{b:02d}"], R.TL_UBAR, "Scalars:scalars")
        np.testing.assert_allclose([d[s][0] for s in seq], ev[:, b].real, **TIGHT)
        np.testing.assert_allclose([f[s][0] for s in seq], ev[:, b].imag, **TIGHT)
    fl = api["case"].flutter
    rows = ents["/case/locus/flutter"]
    if fl is None:
        assert not values(rows, "reduced_velocity")
    else:
        np.testing.assert_allclose(values(rows, "reduced_velocity")[0], [fl.reduced_velocity], **TIGHT)
        np.testing.assert_allclose(values(rows, "frequency_ratio")[0], [fl.frequency_ratio], **TIGHT)
        assert values(rows, "branch")[0] == [fl.branch]


def test_info_panel_states_parameters_versions_timings(recorded):
    _, ents, _ = recorded
    text = values(ents["/case/info"], "TextDocument:text")[0]
    text = text[0] if isinstance(text, list) else text
    for needle in ("NACA 64A010", "Mach", "65x25", "isogai-a", "rerun-sdk", rr.__version__, "Timings", "eigenmodes",
                   "Mach colour scale", "flutter"):
        assert needle in text, needle


def test_size_and_time(recorded):
    path, _, seconds = recorded
    assert path.stat().st_size < 20e6
    print(f"\nsmall-grid recording: {path.stat().st_size / 1e6:.2f} MB in {seconds:.1f} s")


# ----------------------------------------------------------------------------------------------------------------------
# atomic writes and bad input


def test_interrupted_recording_leaves_nothing(tmp_path):
    path = tmp_path / "x.rrd"
    with pytest.raises(KeyboardInterrupt):
        with R.Recording(path) as r:
            r.rec.log("a", rr.Scalars(1.0))
            r.rec.flush(timeout_sec=10.0)
            # the file being written lives in a private temporary folder; the output folder sees nothing yet
            assert r.tmp.exists() and r.tmp.parent != tmp_path
            assert list(tmp_path.iterdir()) == []
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
    assert not r.work.exists()


def test_no_convergence_leaves_nothing(tmp_path):
    code, out, err = run_cli(["record", *RECORD_ARGS, "--max-iter", "1", "-o", str(tmp_path / "x.rrd")])
    assert code == 3 and out == ""
    assert err.startswith("eigenfoil: error:") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad, needle", [
    ("missing/x.rrd", "does not exist"),
    ("x.txt", "must end in .rrd"),
    ("unwritable", "not writable"),
])
def test_bad_output_path(tmp_path, bad, needle):
    if bad == "unwritable":
        if os.geteuid() == 0:  # root writes anywhere but into /proc
            target = Path("/proc") / "eigenfoil-test.rrd"
        else:
            (tmp_path / "ro").mkdir(mode=0o555)
            target = tmp_path / "ro" / "x.rrd"
    else:
        target = tmp_path / bad
    before = set(target.parent.iterdir()) if target.parent.exists() else set()
    code, out, err = run_cli(["record", *RECORD_ARGS, "-o", str(target)])
    assert code == 2 and out == ""
    assert err.startswith("eigenfoil: error:") and err.count("\n") == 1 and needle in err, err
    assert not target.exists()
    if target.parent.exists():
        assert set(target.parent.iterdir()) == before


@pytest.mark.parametrize("argv, needle", [
    (["--mach", "1.5"], "Mach"),
    (["--circle", "0,0.5,-1"], "--circle"),
    (["--phases", "0"], "--phases"),
    (["--structure", "nonsense"], "--structure"),
])
def test_bad_case_input(tmp_path, argv, needle):
    args = RECORD_ARGS + argv
    code, out, err = run_cli(["record", *args, "-o", str(tmp_path / "x.rrd")])
    assert code == 2 and out == "" and err.count("\n") == 1 and needle in err, err
    assert list(tmp_path.iterdir()) == []


def test_missing_required(tmp_path):
    code, out, err = run_cli(["record", "--airfoil", AIRFOIL, "-o", str(tmp_path / "x.rrd")])
    assert code == 2 and "--mach" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_view_rejects_what_is_not_an_rrd(tmp_path):
    txt = tmp_path / "notes.txt"
    txt.write_text("hello")
    fake = tmp_path / "fake.rrd"
    fake.write_text("not a recording")
    for f, needle in ((txt, "not an .rrd"), (fake, "not a Rerun recording"), (tmp_path / "none.rrd", "no such file"),
                      (tmp_path, "folder")):
        code, out, err = run_cli(["view", str(f), "--port", str(V.free_port()), "--grpc-port", str(V.free_port())])
        assert code == 2 and out == "" and needle in err and err.count("\n") == 1, err


# ----------------------------------------------------------------------------------------------------------------------
# the viewer, for real


def _ports():
    w = V.free_port()
    g = V.free_port()
    while g == w:
        g = V.free_port()
    return w, g


def _check_local_only(pid, ports):
    pids = tree(pid)
    socks = listening(pids)
    assert {p for _, p in socks} >= set(ports), socks
    assert all(ip == "127.0.0.1" for ip, _ in socks), socks  # nothing on 0.0.0.0, :: or another address
    for p in ports:
        assert listeners_on(p) == ["127.0.0.1"]


def test_view_serves_on_localhost_only(recorded, rerun_env):
    path = recorded[0]
    w, g = _ports()
    proc = subprocess.Popen([sys.executable, "-m", "eigenfoil.explorer", "view", str(path), "--port", str(w), "--grpc-port",
                             str(g)], cwd=ROOT, env=rerun_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=interruptible)
    try:
        line = read_line(proc, "viewer: ", 60)
        url = line.split(" ", 1)[1]
        assert url.startswith(f"http://127.0.0.1:{w}/")
        assert f"127.0.0.1%3A{g}" in url
        page = fetch(f"http://127.0.0.1:{w}/")
        assert "Rerun" in page and "<html" in page.lower()
        _check_local_only(proc.pid, (w, g))
        children = tree(proc.pid) - {proc.pid}
        assert children  # the rerun CLI
    finally:
        code = stop(proc)
    assert code == 0
    for c in children:
        assert not psutil.pid_exists(c) or psutil.Process(c).status() == psutil.STATUS_ZOMBIE
    assert listeners_on(w) == [] and listeners_on(g) == []


def test_record_serve_streams_and_saves(tmp_path, rerun_env):
    path = tmp_path / "served.rrd"
    w, g = _ports()
    proc = subprocess.Popen([sys.executable, "-m", "eigenfoil.explorer", "record", *CASE_ARGS, "--omega", "0:1:3", "--modes",
                             "1", "--phases", "2", "-o", str(path), "--serve", "--port", str(w), "--grpc-port", str(g)],
                            cwd=ROOT, env=rerun_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=interruptible)
    try:
        line = read_line(proc, "viewer: ", 60)
        assert line.split(" ", 1)[1].startswith(f"http://127.0.0.1:{w}/")
        assert "Rerun" in fetch(f"http://127.0.0.1:{w}/")  # up while the case is being computed
        _check_local_only(proc.pid, (w, g))
        saved = read_line(proc, "saved ", 120)
        assert str(path) in saved
        read_line(proc, "serving ", 10)
        assert proc.poll() is None  # still serving after the file is saved
        assert "Rerun" in fetch(f"http://127.0.0.1:{w}/")
        _check_local_only(proc.pid, (w, g))
    finally:
        code = stop(proc)
    assert code == 0
    verify(path, rerun_env)
    ents = read(path)
    assert timed(ents["/case/steady/newton/log10_residual"], R.TL_NEWTON, "Scalars:scalars")
    assert "/case/locus/branch_00" in ents
    assert [p.name for p in tmp_path.iterdir()] == ["served.rrd"]


# ----------------------------------------------------------------------------------------------------------------------
# flutter boundary on a Mach timeline

BOUNDARY_MACHS = (0.6, 0.7, 0.8)
BOUNDARY_REGION = circle(0.0, 0.5, 0.3)


@pytest.fixture(scope="module")
def boundary_recorded(tmp_path_factory, rerun_env):
    path = tmp_path_factory.mktemp("bd") / "boundary.rrd"
    t0 = time.perf_counter()
    code, out, err = run_cli(["record", "boundary", "--airfoil", AIRFOIL, "--alpha", str(ALPHA), "--mach",
                              ",".join(map(str, BOUNDARY_MACHS)), "--grid", f"{GRID[0]}x{GRID[1]}", "--states",
                              str(STATES), "--circle", "0,0.5,0.3", "-o", str(path)])
    seconds = time.perf_counter() - t0
    assert code == 0, err
    assert out.splitlines()[-1].startswith(f"saved {path}")
    verify(path, rerun_env)
    return path, read(path), seconds


def test_boundary_matches_flutter_boundary(boundary_recorded):
    from eigenfoil.core.flutter_boundary import flutter_boundary

    _, ents, seconds = boundary_recorded
    rows = flutter_boundary(AIRFOIL, ALPHA, list(BOUNDARY_MACHS), grid=GRID, states=STATES, workers=0,
                            far_field=EIGEN_FAR_FIELD)  # record's default
    pts = ents["/boundary/points"]
    np.testing.assert_array_equal(values(pts, "mach")[0], BOUNDARY_MACHS)
    assert values(pts, "status")[0] == [r["status"] for r in rows]
    for key in ("speed_index", "frequency_ratio", "omega_bar", "reduced_velocity"):
        ref = [float(r[key]) if r[key] else math.nan for r in rows]
        np.testing.assert_allclose(values(pts, key)[0], ref, **TIGHT, err_msg=key)
        series = timed(ents[f"/boundary/{key}"], R.TL_MACH, "Scalars:scalars")
        want = {round(1000 * m): [v] for m, v in zip(BOUNDARY_MACHS, ref) if math.isfinite(v)}
        assert series.keys() == want.keys()
        np.testing.assert_allclose([series[k][0] for k in sorted(want)], [want[k][0] for k in sorted(want)], **TIGHT)
    print(f"\n3-point boundary recording (65x25): {boundary_recorded[0].stat().st_size / 1e6:.2f} MB in "
          f"{seconds:.1f} s")


def test_boundary_points_on_the_mach_timeline(boundary_recorded):
    _, ents, _ = boundary_recorded
    seqs = [round(1000 * m) for m in BOUNDARY_MACHS]
    assert sorted(timed(ents["/case/steady/mach"], R.TL_MACH, "mach")) == seqs
    assert sorted(timed(ents["/case/spectrum/eigenvalues"], R.TL_MACH, "re")) == seqs
    assert sorted(timed(ents["/case/locus/branch_00"], R.TL_MACH, "re")) == seqs
    assert sorted(timed(ents["/boundary/status"], R.TL_MACH, "TextDocument:text")) == seqs
    # the Newton steps of every point, numbered on across the sweep and placed on the Mach timeline too
    steps = timed(ents["/case/steady/newton/log10_residual"], R.TL_NEWTON, "Scalars:scalars")
    by_mach = timed(ents["/case/steady/newton/log10_residual"], R.TL_MACH, "Scalars:scalars")
    assert sorted(steps) == list(range(1, len(steps) + 1)) and sorted(by_mach) == seqs
    # one point against the API: steady field, eigenvalues in the region, Ritz values, root locus
    m = BOUNDARY_MACHS[1]
    with blas_threads(1):
        case = run_case(load_airfoil(AIRFOIL), m, ALPHA, grid=GRID, states=STATES,
                            far_field=EIGEN_FAR_FIELD)  # record's defaults: shift "auto", local far field
        ops = case.ops
        spec = eigenmodes(QuadraticPencil(ops.A0, ops.A1, ops.A2), region=BOUNDARY_REGION, left=False)
    k = round(1000 * m)
    np.testing.assert_allclose(timed(ents["/case/steady/mach"], R.TL_MACH, "mach")[k], case.steady.node_mach.ravel(),
                               **TIGHT)
    ev = ents["/case/spectrum/eigenvalues"]
    lam = np.array(timed(ev, R.TL_MACH, "re")[k]) + 1j * np.array(timed(ev, R.TL_MACH, "im")[k])
    np.testing.assert_allclose(lam, spec.eigenvalues, **TIGHT)
    ritz = ents["/case/spectrum/ritz"]
    np.testing.assert_allclose(np.array(timed(ritz, R.TL_MACH, "re")[k]) + 1j * np.array(timed(ritz, R.TL_MACH, "im")[k]),
                               case.rom.info["ritz"], **TIGHT)
    for b in range(case.locus.eigenvalues.shape[1]):
        bat = ents[f"/case/locus/branch_{b:02d}"]
        got = np.array(timed(bat, R.TL_MACH, "re")[k]) + 1j * np.array(timed(bat, R.TL_MACH, "im")[k])
        np.testing.assert_allclose(got, case.locus.eigenvalues[:, b], **TIGHT)
    fl = timed(ents["/case/locus/flutter"], R.TL_MACH, "reduced_velocity")
    if case.flutter is not None:
        np.testing.assert_allclose(fl[k], [case.flutter.reduced_velocity], **TIGHT)


@pytest.mark.parametrize("spec, text", [
    ("0.7:0.5:0.1", "the third field of start:stop:count is the number of Mach numbers, an integer >= 2, got '0.1' "
                    "(for steps of 0.1 write 0.7:0.5:3)"),
    ("0.5:0.85:0.025", "(for steps of 0.025 write 0.5:0.85:15)"),
    ("0.5:0.85:1", "the count of start:stop:count must be at least 2, got 1"),
    ("0.5:0.85", "expected start:stop:count"),
])
def test_boundary_bad_mach(tmp_path, spec, text):
    """a:b:c of --mach is start:stop:count (count an integer >= 2), as for --omega; other forms are one-line errors."""
    code, out, err = run_cli(["record", "boundary", "--airfoil", AIRFOIL, "--alpha", "0", "--mach", spec,
                              "--grid", "65x25", "-o", str(tmp_path / "b.rrd")])
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith("eigenfoil: error: argument --mach: ") and text in err, err
    assert list(tmp_path.iterdir()) == []


def test_port_in_use_is_bad_input(recorded, tmp_path):
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        busy = s.getsockname()[1]
        code, out, err = run_cli(["view", str(recorded[0]), "--port", str(busy), "--grpc-port", str(V.free_port())])
        assert code == 2 and out == "" and "in use" in err and err.count("\n") == 1, err
        code, out, err = run_cli(["record", *RECORD_ARGS, "-o", str(tmp_path / "x.rrd"), "--serve", "--port",
                                  str(V.free_port()), "--grpc-port", str(busy)])
        assert code == 2 and out == "" and "in use" in err and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []


def test_interrupting_a_served_recording_leaves_nothing(tmp_path, rerun_env):
    w, g = _ports()
    proc = subprocess.Popen([sys.executable, "-m", "eigenfoil.explorer", "record", *RECORD_ARGS, "-o", str(tmp_path / "x.rrd"),
                             "--serve", "--port", str(w), "--grpc-port", str(g)],
                            cwd=ROOT, env=rerun_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=interruptible)
    try:
        read_line(proc, "viewer: ", 60)
        children = tree(proc.pid) - {proc.pid}
        time.sleep(0.5)  # computing now
    finally:
        code = stop(proc)
    assert code == 130, proc.stderr.read()  # interrupted before the file was complete
    assert list(tmp_path.iterdir()) == []  # neither the final name nor the temporary file
    for c in children:
        assert not psutil.pid_exists(c) or psutil.Process(c).status() == psutil.STATUS_ZOMBIE
    assert listeners_on(w) == [] and listeners_on(g) == []


# ----------------------------------------------------------------------------------------------------------------------
# progress on a terminal

# --far-field local given: without it the eigenmode search takes local with a note line on stderr (issue 38)
SMALL = ["--airfoil", "naca0012", "--alpha", "0", "--grid", "33x13", "--states", "12", "--count", "4", "--far-field",
         "local"]
SMALL_CASE = ["record", *SMALL, "--mach", "0.5", "--omega", "0:1:3", "--modes", "1", "--phases", "2"]
SMALL_SWEEP = ["record", "boundary", *SMALL, "--mach", "0.5,0.6"]


def run_on_a_terminal(argv, cwd) -> tuple[int, str, str]:
    """Run ``python -m eigenfoil.explorer ARGV`` with stderr on a pseudo-terminal: (exit code, stdout, stderr)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    p, err = with_stderr_on_a_terminal(lambda fd: subprocess.run(
        [sys.executable, "-m", "eigenfoil.explorer", *argv], cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=fd,
        stdin=subprocess.DEVNULL, text=True, timeout=300))
    return p.returncode, p.stdout, err


@pytest.mark.parametrize("argv, stages", [
    (SMALL_CASE, ["Newton step", "steady", "linearise", "rom", "locus", "eigenmodes in count(4 nearest",
                  "Krylov round", "recording 4 eigenvalues and 1 mode shapes", "frequency 3/3",
                  "eigenmode model: 4 modes", "recording the responses and the root locus", "writing "]),
    (SMALL_SWEEP, ["M = 0.5 (1/2) steady", "Newton step", "M = 0.6 (2/2) linearise", "M = 0.6 (2/2) rom",
                   "M = 0.6 (2/2) locus", "M = 0.6 (2/2) eigenmodes in", "Krylov round", "writing "]),
], ids=["record", "record boundary"])
def test_record_shows_its_progress_on_a_terminal(tmp_path, argv, stages):
    """record once printed nothing for a minute: on a terminal every stage shows on the progress line (stderr,
    rewritten in place, cleared at the end); stdout has the results only."""
    code, out, err = run_on_a_terminal([*argv, "-o", str(tmp_path / "p.rrd")], tmp_path)
    assert code == 0, err
    missing = [s for s in stages if s not in err]
    assert not missing, (missing, err)
    assert "\n" not in err.replace("\r\n", "\r").replace("\r", "") and err.endswith("\r\033[K")  # one line, cleared
    assert out.splitlines()[-1].startswith(f"saved {tmp_path / 'p.rrd'}") and "Newton" not in out


@pytest.mark.parametrize("argv, lines", [(SMALL_CASE, 1), (SMALL_SWEEP, 3)], ids=["record", "record boundary"])
def test_record_without_a_terminal_prints_only_its_results(tmp_path, argv, lines):
    code, out, err = run_cli([*argv, "-o", str(tmp_path / "q.rrd")])
    assert code == 0 and err == "", err
    assert len(out.splitlines()) == lines and out.splitlines()[-1].startswith(f"saved {tmp_path / 'q.rrd'}"), out
