"""Aeroelastic reduced-order model, root locus, flutter point, V-g cross-checks, boundaries on Dask, CLI input checks.

Grids are coarse (65x25) so that the file runs in well under a minute; benchmarks/flutter.py measures the 129x51
figures. References (docs/validation.md, docs/equations.md):

* typical section a = -0.2, x_alpha = 0.1, r_alpha^2 = 0.24, mu = 20, omega_h/omega_alpha = 0.4 with Theodorsen
  aerodynamics: u_bar = 2.184, omega/omega_alpha = 0.649 (two independent codes). The full-potential chain with
  NACA 0006 at M = 0.1 must give u_bar within 4% (issue 5; thickness and compressibility make the small difference;
  65x25 gave 2.1765, 129x51 2.1609).
* Isogai case A wind-off coupled frequencies 0.7134 and 5.3377 omega_alpha.
"""
from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

from eigenfoil.core.aeroelastic import (aeroelastic_model, complete_locus, find_flutter, qhat_rom, root_locus,  # noqa: E402
                              vg_from_direct, vg_from_rom)
from eigenfoil.core.flutter_boundary import BoundarySpec, COLUMNS, compute_point, parse_mach, read_rows, run_boundary  # noqa: E402
from eigenfoil.core.flutter_case import default_u_bar, flutter_rom, run_case  # noqa: E402
from eigenfoil.core.geometry import load_airfoil  # noqa: E402
from eigenfoil.core.reductors import arnoldi_rom  # noqa: E402
from eigenfoil.core.typical_section import PRESETS, TypicalSection  # noqa: E402
from eigenfoil.explorer.cli import main  # noqa: E402

GRID = (65, 25)
THEODORSEN_U = 2.184
THEODORSEN_FREQ = 0.649
ISOGAI_WIND_OFF = (0.7134, 5.3377)


def cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out, err)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def theodorsen_case():
    return run_case("naca0006", 0.1, 0.0, grid=GRID, section="theodorsen-check", states=73)


# ----------------------------------------------------------------------------------------------------------------------
# The full-potential chain against the classical reference


def test_theodorsen_section_full_potential_within_4_percent(theodorsen_case):
    f = theodorsen_case.flutter
    assert f is not None, theodorsen_case.locus.message
    assert abs(f.reduced_velocity / THEODORSEN_U - 1) < 0.04, f.reduced_velocity
    assert abs(f.frequency_ratio / THEODORSEN_FREQ - 1) < 0.04, f.frequency_ratio
    assert f.speed_index == pytest.approx(f.reduced_velocity / np.sqrt(20.0))
    assert f.omega_bar == pytest.approx(2 * f.frequency_ratio / f.reduced_velocity)
    assert f.structural  # the branch that starts at the wind-off modes flutters
    assert set(theodorsen_case.timings) >= {"steady", "linearise", "rom", "locus", "total"}


def test_root_locus_agrees_with_vg_of_the_same_model_and_of_the_direct_response(theodorsen_case):
    """(27) as an eigenproblem against (31) evaluated from the same reduced-order model: the same physics by two
    different algorithms (eigenvalues of the (k+4) pencil vs a frequency sweep and g = 0), so they must agree to the
    bisection tolerance; and against V-g from the direct (full-order) response, within 0.5%."""
    c = theodorsen_case
    u_locus = c.flutter.reduced_velocity
    vr = vg_from_rom(c.rom, c.section, np.geomspace(0.05, 3.0, 60), c.ops.axis)
    assert vr.found
    assert u_locus == pytest.approx(vr.reduced_velocity, rel=2e-4)
    assert c.flutter.frequency_ratio == pytest.approx(vr.frequency_ratio, rel=2e-4)
    vd = vg_from_direct(c.ops, c.section, np.geomspace(0.1, 2.0, 16))
    assert vd.found
    assert u_locus == pytest.approx(vd.reduced_velocity, rel=5e-3)


def test_isogai_37_and_181_states_agree_with_the_direct_vg():
    """Issue 5: NACA 64A010, M = 0.75, alpha = 1 deg, Isogai case A, 129x51: the root loci of the Arnoldi-Ritz models
    with 37 and 181 states (shift tuned to the flutter frequency, core.flutter_case; both of the same linearised
    flow) and V-g from the direct response (a second method on the full-order aerodynamics) give the same flutter
    u_bar within 0.5%. Measured (benchmarks/flutter.py agreement): 37 states -0.006%, 181 states 0.000%; about the
    paper's fixed shift 0.5 + 0.5j the 37-state model is +3.46% off. (In the transonic dip, M 0.8-0.87, the tuned
    37-state models against V-g: tests/test_entropy.py.)"""
    c37 = run_case("naca64a010", 0.75, 1.0, states=37)
    _, _, loc181, _, _ = flutter_rom(c37.ops, c37.section, 181, "auto", default_u_bar(c37.section))
    vd = vg_from_direct(c37.ops, c37.section, np.linspace(0.05, 1.0, 20))
    assert vd.found and c37.flutter is not None and loc181.flutter is not None
    assert len(c37.shifts) >= 2  # the shift was tuned
    for f in (c37.flutter, loc181.flutter):
        assert f.reduced_velocity == pytest.approx(vd.reduced_velocity, rel=5e-3)
        assert f.omega_bar == pytest.approx(vd.omega_bar, rel=5e-3)


def test_flutter_mode_solves_the_harmonic_equations(theodorsen_case):
    """At the flutter point the eigenvector [h/c, alpha] satisfies (31) with g = 0:
    [-Omega^2 M_s + K_s - Omega^2 (2/(pi mu omega_bar^2)) Qhat(omega_bar)] x = 0."""
    c = theodorsen_case
    f, s = c.flutter, c.section
    q = qhat_rom(c.rom, s, [f.omega_bar], c.ops.axis)[0]
    W = f.frequency_ratio
    D = -W**2 * s.mass_matrix + s.stiffness_matrix - W**2 * 2 / (np.pi * s.mu * f.omega_bar**2) * q
    x = f.mode
    assert x[1] == pytest.approx(1.0)
    # the residual of a unit vector; the matrix entries are O(0.1-1), the bisection leaves Re lam ~ 1e-5
    assert np.linalg.norm(D @ x) / (np.linalg.norm(D) * np.linalg.norm(x)) < 1e-3


def test_wind_off_limit_gives_the_structural_frequencies(theodorsen_case):
    """With a huge mass ratio the aerodynamics vanish: the structural branches are the coupled wind-off modes of
    Isogai's case A (validation.md: 0.7134 and 5.3377 omega_alpha), undamped."""
    heavy = TypicalSection(a=-2.0, x_alpha=1.8, r_alpha2=3.48, mu=1e9, omega_ratio=1.0)
    ops = __import__("core.unsteady", fromlist=["linearise"]).linearise(theodorsen_case.steady, heavy.elastic_axis)
    b, d = ops.inputs, ops.feedthrough
    rom = arnoldi_rom((ops.A0, ops.A1, ops.A2), b, 37, shift=0.5 + 0.5j, T=ops.T0, T1=ops.T1, d=d)
    loc = root_locus(aeroelastic_model(rom, heavy, ops.axis), np.linspace(1.0, 3.0, 5))
    s = loc.eigenvalues[:, loc.branch_is_structural]
    assert s.shape[1] == 4
    pos = np.sort(s[0].imag[s[0].imag > 0])
    np.testing.assert_allclose(pos, ISOGAI_WIND_OFF, atol=6e-5)
    assert np.max(np.abs(s.real)) < 1e-5
    assert loc.flutter is None and loc.message == "no flutter below u_bar = 3"


def test_locus_stopped_at_flutter_and_completed_equals_the_whole_locus(theodorsen_case):
    """root_locus(stop_at_flutter=True) tracks in pieces and stops after the flutter point; complete_locus goes on
    from there. The reference is one root_locus over the whole range: the same flutter point and ignored crossings,
    and the completed eigenvalues equal bit for bit (the same tracking steps)."""
    c = theodorsen_case
    u = np.linspace(0.5, 6.0, 120)
    whole = root_locus(c.model, u)
    part = root_locus(c.model, u, stop_at_flutter=True)
    assert whole.flutter is not None and part.flutter is not None
    assert part.u_bar.size < u.size and part.u_bar[-1] >= part.flutter.reduced_velocity
    assert part.flutter.reduced_velocity == whole.flutter.reduced_velocity and part.ignored == whole.ignored
    done = complete_locus(c.model, part, u)
    assert done.resume is None and np.array_equal(done.u_bar, u)
    assert np.array_equal(done.eigenvalues, whole.eigenvalues)
    assert complete_locus(c.model, whole, u) is whole
    with pytest.raises(ValueError, match="continue"):
        complete_locus(c.model, part, u[1:])


def test_no_flutter_below_the_search_range_and_model_checks(theodorsen_case):
    c = theodorsen_case
    assert find_flutter(c.model, 0.5, 1.5) is None
    loc = root_locus(c.model, np.linspace(0.5, 1.5, 20))
    assert loc.message == "no flutter below u_bar = 1.5"
    with pytest.raises(ValueError, match="elastic axis"):
        aeroelastic_model(c.rom, PRESETS["isogai-a"], c.ops.axis)
    with pytest.raises(ValueError, match="increasing"):
        root_locus(c.model, [2.0, 1.0])
    with pytest.raises(ValueError, match="undamped"):
        aeroelastic_model(c.rom, TypicalSection(-0.2, 0.1, 0.24, 20, 0.4, damping_alpha=0.01), c.ops.axis)


# ----------------------------------------------------------------------------------------------------------------------
# Boundaries: serial, and on a real Dask cluster (scheduler and workers in their own processes)


def _numbers(rows):
    keys = ("mach", "reduced_velocity", "speed_index", "frequency_ratio", "omega_bar", "steady_cl")
    return [(r["status"],) + tuple(float(r[k]) for k in keys) for r in rows]


@pytest.fixture(scope="module")
def small_boundary():
    return BoundarySpec(load_airfoil("naca0012"), 0.0, PRESETS["isogai-a"], GRID, 10.0, 37)


def test_boundary_on_a_dask_cluster_matches_the_local_run(tmp_path, small_boundary):
    pytest.importorskip("distributed")
    machs = [0.5, 0.6]
    serial = run_boundary(small_boundary, machs, tmp_path / "serial.csv", workers=0)
    assert [r["status"] for r in serial] == ["flutter", "flutter"]
    assert all(0 <= float(r["rom_error"]) < 0.2 for r in serial)  # checked against direct solves (37 states: coarse)
    script = ("import sys, logging\n"
              "from distributed import LocalCluster\n"
              "c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, "
              "scheduler_port=0, silence_logs=logging.ERROR)\n"
              "print(c.scheduler_address, flush=True)\n"
              "sys.stdin.read()\n"
              "c.close()\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=env, cwd=ROOT)
    try:
        address = proc.stdout.readline().strip()
        assert address.startswith("tcp://"), address
        seen = []
        path = tmp_path / "cluster.csv"
        rows = run_boundary(small_boundary, machs, path, scheduler=address,
                            progress=lambda d, n, r: seen.append((d, n, r is not None)))
        assert _numbers(rows) == _numbers(serial)  # the same numbers, to the last digit
        assert {r["worker"] for r in rows} != {r["worker"] for r in serial}  # computed elsewhere
        assert seen == [(0, 2, False), (1, 2, True), (2, 2, True)]
        # a rerun skips the finished points (nothing is computed: no row reported)
        seen.clear()
        again = run_boundary(small_boundary, machs, path, scheduler=address,
                             progress=lambda d, n, r: seen.append((d, n, r is not None)))
        assert seen == [(2, 2, False)] and _numbers(again) == _numbers(rows)
    finally:
        proc.stdin.close()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()


def test_neighbour_starts_give_the_cold_start_rows(small_boundary):
    """Each point of a sweep starts from its finished neighbour (steady flow, tuned shift): the reference is the same
    boundary with every point from a cold start. Newton's method converges to 1e-10 either way; the tuned shift then
    differs within AUTO_SHIFT_TOL, and the 37-state tuned models agree with V-g to about 1e-4 in u_bar (benchmarks/
    flutter.py agreement), so 1e-4 is the tolerance. The warm starts must have been used (fewer Newton steps)."""
    machs = [0.5, 0.525, 0.55, 0.7]
    warm = run_boundary(small_boundary, machs, None, workers=0)
    cold = run_boundary(small_boundary, machs, None, workers=0, neighbours=False)
    assert [r["status"] for r in warm] == [r["status"] for r in cold] == ["flutter"] * 4
    for a, b in zip(warm, cold):
        for k in ("speed_index", "frequency_ratio", "steady_cl"):
            assert float(a[k]) == pytest.approx(float(b[k]), rel=1e-4, abs=1e-9), (a["mach"], k)
    steps = [(int(a["newton_steps"]), int(b["newton_steps"])) for a, b in zip(warm, cold)]
    assert steps[0][0] == steps[0][1] and steps[3][0] == steps[3][1]  # no neighbour within 0.05: cold starts
    assert all(w < c for w, c in steps[1:3]), steps


def test_chained_points_on_workers_start_from_a_finished_neighbour():
    """core.flutter_boundary._chains: two slots start at the two ends and grow towards each other; every point but the
    two seeds is submitted with the future of a finished neighbour. A real (in-process) Dask client with one thread
    per slot runs a stand-in point function that records the neighbour it was given."""
    distributed = pytest.importorskip("distributed")
    import eigenfoil.core.flutter_boundary as fb

    machs = [0.5 + 0.025 * k for k in range(7)]
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        original = fb._chained_point
        fb._chained_point = _recording_point
        try:
            rows = list(fb._chains(client, None, machs, 2))
        finally:
            fb._chained_point = original
    got = {r["mach"]: r["from"] for r in rows}
    assert sorted(got) == machs
    assert got[machs[0]] is None and got[machs[-1]] is None  # the seeds
    for m, nb in got.items():
        if nb is not None:
            assert abs(nb - m) == pytest.approx(0.025)  # always an adjacent, finished point


def _recording_point(case, mach, start=None):
    time.sleep(0.05)
    return {"mach": mach, "from": None if start is None else start[0]["mach"]}, None


def test_boundary_file_resume_partial_row_and_other_case(tmp_path, small_boundary):
    path = tmp_path / "b.csv"
    rows = run_boundary(small_boundary, [0.5], path, workers=0)
    text = path.read_text()
    path.write_text(text + "0.55,flutter,1.2")  # a crash in the middle of writing a row
    assert len(read_rows(path)) == 1
    seen = []
    rows2 = run_boundary(small_boundary, [0.5, 0.55], path, workers=0,
                         progress=lambda d, n, r: seen.append((d, r and r["mach"])))
    assert seen == [(1, None), (2, "0.55")]  # 0.5 skipped, the partial 0.55 recomputed
    assert [r["mach"] for r in rows2] == ["0.5", "0.55"] and rows2[0] == rows[0]
    assert path.read_text().count("\n") == 3 and list(csv.reader(io.StringIO(path.read_text())))[0] == list(COLUMNS)
    other = BoundarySpec(small_boundary.airfoil, 1.0, small_boundary.section, GRID, 10.0, 37)
    with pytest.raises(ValueError, match="another boundary"):
        run_boundary(other, [0.5], path, workers=0)


def test_non_converged_steady_point_is_reported_in_its_row(small_boundary):
    case = BoundarySpec(small_boundary.airfoil, 0.0, small_boundary.section, GRID, 10.0, 37, max_iter=1)
    row = compute_point(case, 0.5)
    assert row["status"] == "no-convergence"
    assert "converge" in row["message"] and row["speed_index"] == ""


def test_parse_mach():
    """a:b:c is start:stop:count (inclusive, as numpy.linspace), as --omega reads it; never a step."""
    np.testing.assert_allclose(parse_mach("0.5:0.85:15"), 0.5 + 0.025 * np.arange(15), rtol=0, atol=1e-12)
    np.testing.assert_allclose(parse_mach("0.6:0.8:2"), [0.6, 0.8])
    np.testing.assert_allclose(parse_mach("0.8:0.6:3"), [0.8, 0.7, 0.6])
    assert list(parse_mach("0.6,0.7")) == [0.6, 0.7] and list(parse_mach("0.7")) == [0.7]
    for bad in ("0.5:0.85", "0.5:0.85:0", "0.5:0.85:1", "0.8:0.5:0.1", "0.5:0.85:0.025", "0.5:0.85:15.0",
                "0.5:0.85:1e1", "0.5:0.85:x", "0.5:0.5:3", "0.5:1.2:3", "0:0.8:3", "0.5:nan:3", "0.5:0.9:1001",
                "1.2", "0.5,0.5", "x", "0.5:0.9:-1", "0.5:0.7:3:1"):
        with pytest.raises(ValueError):
            parse_mach(bad)
    with pytest.raises(ValueError, match=r"number of Mach numbers, an integer >= 2, got '0.025' \(for steps of "
                                         r"0.025 write 0.5:0.85:15\)"):
        parse_mach("0.5:0.85:0.025")


def test_cli_boundary_reads_mach_as_start_stop_count(tmp_path, monkeypatch):
    """--mach 0.5:0.85:15 runs 15 points (it once read the third field as a step and ran one)."""
    import eigenfoil.core.flutter_boundary as fb

    seen = {}

    def fake_run_boundary(case, machs, out, **kwargs):
        seen["machs"] = machs
        return []

    monkeypatch.setattr(fb, "run_boundary", fake_run_boundary)
    code, out, err = cli("boundary", "--airfoil", "naca0012", "--alpha", "0", "--grid", "65x25", "--mach",
                         "0.5:0.85:15", "-o", str(tmp_path / "b.csv"), "--workers", "0")
    assert code == 0, err
    np.testing.assert_allclose(seen["machs"], np.linspace(0.5, 0.85, 15))


# ----------------------------------------------------------------------------------------------------------------------
# Command line


def test_cli_flutter_json_and_no_flutter():
    code, out, err = cli("flutter", "--airfoil", "naca0006", "--mach", "0.1", "--alpha", "0", "--grid", "65x25",
                         "--structure", "theodorsen-check", "--json", "--locus")
    assert code == 0, err
    r = json.loads(out)
    assert {"reduced_velocity", "speed_index", "frequency_ratio", "omega_bar", "method", "states"} <= set(r)
    from eigenfoil.core.airfoil_rom import DEFAULT_STATES

    assert r["method"] == "rom" and r["states"] == DEFAULT_STATES
    assert max(r["rom_error_near_flutter"]["relative_error"]) < 0.01  # the ROM is checked near the flutter frequency
    assert abs(r["reduced_velocity"] / THEODORSEN_U - 1) < 0.04
    assert len(r["u_bar"]) == len(r["branches"][0]["re"]) > 10
    code, out, err = cli("flutter", "--airfoil", "naca0006", "--mach", "0.1", "--alpha", "0", "--grid", "65x25",
                         "--structure", "theodorsen-check", "--u-max", "1.5", "--json")
    assert code == 0, err
    r = json.loads(out)
    assert r["reduced_velocity"] is None and r["message"] == "no flutter below u_bar = 1.5"


def test_cli_flutter_vg_method():
    code, out, err = cli("flutter", "--airfoil", "naca0006", "--mach", "0.1", "--alpha", "0", "--grid", "65x25",
                         "--structure", "theodorsen-check", "--method", "vg", "--omega", "0.1:2:12", "--json")
    assert code == 0, err
    r = json.loads(out)
    assert r["method"] == "vg" and abs(r["reduced_velocity"] / THEODORSEN_U - 1) < 0.04


@pytest.mark.parametrize("extra, text", [
    (["--mu", "0"], "--mu must be > 0"),
    (["--mu", "-3"], "--mu must be > 0"),
    (["--r-alpha2", "0"], "--r-alpha2 must be > 0"),
    (["--r-alpha2", "1"], "--r-alpha2 must exceed --x-alpha^2"),
    (["--omega-ratio", "0"], "--omega-ratio must be > 0"),
    (["--a", "nan"], "--a: must be a finite number"),
    (["--structure", "nope"], "unknown preset"),
    (["--states", "2"], "--states"),
    (["--u-max", "0.3"], "--u-max"),
    (["--method", "rom", "--omega", "0.1:1:10"], "only with --method vg"),
    (["--damping-alpha", "0.01"], "needs --method vg"),
    (["--method", "vg", "--damping-h", "-0.01"], "damping must be >= 0"),
])
def test_cli_flutter_bad_input(extra, text):
    code, out, err = cli("flutter", "--airfoil", "naca0006", "--mach", "0.1", "--alpha", "0", "--grid", "65x25",
                         *extra)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("eigenfoil: error:") and text in err, err


@pytest.mark.parametrize("extra, text", [
    (["--mach", "0.5:0.9"], "--mach"),
    (["--mach", "0.5,1.1"], "--mach"),
    (["--mach", "0.5:0.85:0.025"], "argument --mach: the third field of start:stop:count is the number of Mach "
                                   "numbers, an integer >= 2, got '0.025' (for steps of 0.025 write 0.5:0.85:15)"),
    (["--mach", "0.5:0.85:1"], "argument --mach: the count of start:stop:count must be at least 2, got 1"),
    (["--mach", "0.5:0.85:2.5"], "argument --mach: the third field of start:stop:count is the number of Mach"),
    (["--mach", "0.5:1.2:3"], "argument --mach: Mach numbers must lie in 0 < M < 1"),
    (["--mu", "0", "--mach", "0.5"], "--mu must be > 0"),
    (["--mach", "0.5", "--workers", "-1"], "--workers"),
])
def test_cli_boundary_bad_input_writes_nothing(tmp_path, extra, text):
    out_csv = tmp_path / "b.csv"
    code, out, err = cli("boundary", "--airfoil", "naca0012", "--alpha", "0", "--grid", "65x25", "-o", str(out_csv),
                         *extra)
    assert code == 2 and out == "" and err.count("\n") == 1 and text in err, err
    assert err.startswith("eigenfoil: error: ")
    assert not out_csv.exists()


def test_cli_boundary_unreachable_scheduler_fails_fast(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    out_csv = tmp_path / "b.csv"
    monkeypatch.setenv("EIGENFOIL_SCHEDULER", "tcp://127.0.0.1:9")  # discard port: nothing listens
    t0 = time.perf_counter()
    code, out, err = cli("boundary", "--airfoil", "naca0012", "--alpha", "0", "--grid", "65x25", "--mach", "0.5",
                         "-o", str(out_csv))
    assert time.perf_counter() - t0 < 10
    assert code == 2 and err.count("\n") == 1 and "scheduler" in err and "127.0.0.1:9" in err, err
    assert not out_csv.exists()


def test_linearisation_about_an_axis_ahead_of_the_airfoil(theodorsen_case):
    """Isogai's elastic axis is half a chord ahead of the leading edge. Pitch about x = -0.5 is pitch about the
    quarter chord plus a plunge (rigid motion, linear in the axis), so the coefficients of operators linearised about
    -0.5 must equal those about 0.25 moved by transfer_pitch_axis (core/typical_section.py), up to the one term that
    formula neglects: the steady chordwise force (pressure drag c_d, numerically 1.4e-4 here) times the vertical
    displacement of the new moment reference in pitch, d = 0.25 - (-0.5) chords per radian: cm_alpha -= d c_d."""
    from eigenfoil.core.typical_section import transfer_pitch_axis
    from eigenfoil.core.unsteady import frequency_response, linearise

    w = [0.2, 0.8]
    r = {}
    for axis in (0.25, -0.5):
        fr = frequency_response(linearise(theodorsen_case.steady, axis), w)
        r[axis] = fr
    a, b = r[0.25], r[-0.5]
    moved = transfer_pitch_axis(a["plunge"].cl, a["pitch"].cl, a["plunge"].cm, a["pitch"].cm, 0.25, -0.5)
    scale = np.abs(moved["cm_alpha"]).max()
    moved["cm_alpha"] = moved["cm_alpha"] - 0.75 * theodorsen_case.steady.cd
    for key, val in (("cl_h", b["plunge"].cl), ("cl_alpha", b["pitch"].cl), ("cm_h", b["plunge"].cm),
                     ("cm_alpha", b["pitch"].cm)):
        np.testing.assert_allclose(val, moved[key], rtol=0, atol=1e-7 * scale, err_msg=key)


def test_boundary_file_from_before_the_shock_model_column(tmp_path, small_boundary):
    """A CSV written before the shock_model column is read as isentropic, resumed (its finished point skipped) and
    rewritten with the column before new rows are appended."""
    path = tmp_path / "b.csv"
    small_boundary = dataclasses.replace(small_boundary, shock_model="isentropic")  # what such a file holds
    run_boundary(small_boundary, [0.5], path, workers=0)
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    old = io.StringIO()
    w = csv.DictWriter(old, fieldnames=COLUMNS[:-1], lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    path.write_text(old.getvalue())
    assert [r["shock_model"] for r in read_rows(path)] == ["isentropic"]
    seen = []
    run_boundary(small_boundary, [0.5, 0.55], path, workers=0,
                 progress=lambda d, n, r: seen.append((d, r and r["mach"])))
    assert seen == [(1, None), (2, "0.55")]
    table = list(csv.reader(io.StringIO(path.read_text())))
    assert table[0] == list(COLUMNS) and len(table) == 3 and all(len(r) == len(COLUMNS) for r in table)
    assert [r["shock_model"] for r in read_rows(path)] == ["isentropic", "isentropic"]
