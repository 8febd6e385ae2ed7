"""Issue 38, the command line: nothing a user types takes the machine down, changes a number silently or loses an
output. One test per item (1, 3, 6, 7, 8), each of which fails on the code before the issue (its docstring says
how): the input, and the one-line message, exit code and files left behind expected instead.

The cases run on 17x7 and 33x13 grids, in-process through ``eigenfoil.explorer.cli.main`` where the old code could
not hang or take the machine down, else in a child process with a memory cap (RLIMIT_AS) and a timeout.
"""
from __future__ import annotations

import io
import json
import math
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from eigenfoil.explorer import cli

ROOT = Path(__file__).resolve().parents[1]
TINY = ["--airfoil", "naca0012", "--alpha", "0", "--grid", "17x7"]
CHILD_MEMORY = 2_000_000_000  # bytes of address space of a child (numpy and scipy need about 1 GB of it)


def run(argv):
    """(exit code, stdout, stderr) of the command line, in this process."""
    out, err = io.StringIO(), io.StringIO()
    code = cli.main([str(a) for a in argv], stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def run_child(argv, timeout=60, memory=CHILD_MEMORY, cwd=None, close_stdout=False, close_stderr=False):
    """(exit code, stdout, stderr) of ``python -m eigenfoil.explorer ARGV`` in a child with at most ``memory`` bytes
    of address space, started with its stdout or stderr closed if asked; TimeoutExpired after ``timeout`` s (the old
    code's hangs fail the test that way)."""
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
        for fd, closed in ((1, close_stdout), (2, close_stderr)):
            if closed:
                os.close(fd)

    p = subprocess.run([sys.executable, "-m", "eigenfoil.explorer", *map(str, argv)], cwd=cwd or ROOT,
                       env=dict(os.environ, OPENBLAS_NUM_THREADS="1"), stdin=subprocess.DEVNULL,
                       stdout=None if close_stdout else subprocess.PIPE,
                       stderr=None if close_stderr else subprocess.PIPE, text=True, timeout=timeout, preexec_fn=limit)
    return p.returncode, p.stdout or "", p.stderr or ""


def one_line_error(result, code=2) -> str:
    """The one ``eigenfoil: error: ...`` line of a refused run (nothing on stdout, no traceback)."""
    rc, out, err = result
    assert rc == code, (rc, out, err)
    assert out == "", out
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("eigenfoil: error: "), err
    return lines[0]


def read_only_folder(tmp_path) -> Path:
    """A folder no file can be created in: /proc for root (who writes anywhere else), else a folder of mode 555."""
    if os.geteuid() == 0:
        return Path("/proc")
    folder = tmp_path / "ro"
    folder.mkdir(mode=0o555)
    return folder


def naca_file(path, rotate_deg=0.0, n=61, title="NACA 0012 from a file"):
    """A Selig file of NACA 0012 (open edge) turned by ``rotate_deg`` about the leading edge."""
    t = np.linspace(0.0, np.pi, n)
    x = 0.5 * (1 + np.cos(t))
    yt = 0.6 * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3 - 0.1015 * x ** 4)
    xs, ys = np.concatenate([x, x[::-1][1:]]), np.concatenate([yt, -yt[::-1][1:]])
    c, s = math.cos(math.radians(rotate_deg)), math.sin(math.radians(rotate_deg))
    xr, yr = c * xs + s * ys, -s * xs + c * ys
    path.write_text(title + "\n" + "\n".join(f"{a:.7f} {b:.7f}" for a, b in zip(xr, yr)) + "\n")
    return path


# ---------------------------------------------------------------------------------------------------------- item 1


@pytest.mark.parametrize("kind", ["/dev/zero", "fifo"])
def test_item1_device_or_fifo_airfoil_is_refused_at_once(tmp_path, kind):
    """Item 1: ``--airfoil /dev/zero`` read without end until the kernel killed it at 24 GB, and a FIFO blocks its
    reader for ever (the old code read the whole file before any check: here a timeout or a MemoryError). Now: one
    line naming the kind of file, exit 2, within seconds."""
    path = "/dev/zero"
    if kind == "fifo":
        path = tmp_path / "coords.dat"
        os.mkfifo(path)
    t0 = time.perf_counter()
    line = one_line_error(run_child(["steady", "--airfoil", path, "--mach", "0.5", "--alpha", "1"], timeout=60))
    assert ("a device" if kind == "/dev/zero" else "a FIFO") in line and "not a regular airfoil file" in line
    assert time.perf_counter() - t0 < 30


def test_item1_huge_and_directory_airfoil_files(tmp_path):
    """Item 1: a coordinate file of 50 MB was read whole (then refused for its content, "only 0 coordinate
    points"): now refused for its size before it is read; a directory is named as one."""
    big = tmp_path / "big.dat"
    with open(big, "wb") as fh:
        fh.truncate(50_000_000)  # sparse: no disk used
    line = one_line_error(run(["steady", "--airfoil", big, "--mach", "0.5", "--alpha", "1"]))
    assert "50.0 MB" in line and "at most 2 MB" in line
    line = one_line_error(run(["steady", "--airfoil", tmp_path, "--mach", "0.5", "--alpha", "1"]))
    assert "is a directory" in line


def test_item1_grids_are_bounded_by_nodes_and_memory():
    """Item 1: ``--grid 100001x101`` had no upper bound (a 3 GB allocation, a traceback under a memory cap); a grid
    whose estimated memory exceeds the process's limit went on until a MemoryError. Now one line each, exit 2: the
    node count with the bound, and the memory estimate against what is available."""
    base = ["steady", "--airfoil", "naca0012", "--mach", "0.5", "--alpha", "1", "--grid"]
    line = one_line_error(run_child([*base, "100001x101"], timeout=60))
    assert "10,100,101 nodes, more than 420,000" in line and "GB" in line
    line = one_line_error(run_child([*base, "1025x401"], timeout=60, memory=1_500_000_000))
    assert "needs about 6.7 GB of memory, more than the 1.5 GB available" in line


# ---------------------------------------------------------------------------------------------------------- item 3


def test_item3_record_boundary_and_boundary_share_the_default_far_field(tmp_path):
    """Item 3: ``record boundary`` defaulted to the local far field and ``boundary`` to the layer, so the recording
    showed another speed index (1.148 against 1.342 at M 0.7, 65x25). Now one default: without the eigenmodes (the
    only part that cannot work on the layer) the recording's flutter point is the boundary's, with no note."""
    common = [*TINY, "--mach", "0.5", "--states", "12"]
    code, out, err = run(["record", "boundary", *common, "--no-eigenmodes", "-o", tmp_path / "b.rrd"])
    assert code == 0 and err == "", err
    recorded = float(re.search(r"speed index ([0-9.]+)", out).group(1))
    code, out, err = run(["boundary", *common, "--workers", "0", "-o", tmp_path / "b.csv", "--json"])
    assert code == 0, err
    row = json.loads(out)["rows"][0]
    assert row["far_field"] == "layer"
    assert recorded == pytest.approx(float(row["speed_index"]), abs=1e-4)


def test_item3_eigenmode_searches_say_which_far_field_they_take(tmp_path):
    """Item 3: the eigenmode search of a region cannot work on the layer (it drowns in the layer's own modes:
    ``record boundary --far-field layer`` ran over 10 minutes for one point with no warning). Now, without
    --far-field, it takes the local far field and says so in one note line; with --far-field layer it warns in one
    line before the work. The old code printed neither."""
    code, out, err = run(["eigen", *TINY, "--mach", "0.5", "--count", "2", "--json"])
    assert code == 0 and json.loads(out)["far_field"] == "local"
    assert err.count("\n") == 1 and err.startswith("eigenfoil: note: far field local, not the default layer"), err
    code, out, err = run(["record", "boundary", *TINY, "--mach", "0.5", "--states", "12", "--count", "2",
                          "--far-field", "layer", "-o", tmp_path / "l.rrd"])
    assert code == 0, err
    assert err.startswith("eigenfoil: warning: the eigenmode search on the absorbing layer") and "--no-eigenmodes" in err
    assert err.count("\n") == 1, err


# ---------------------------------------------------------------------------------------------------------- item 6


def test_item6_explore_mach_outside_the_slider_is_one_line():
    """Item 6: ``explore --mach 0.95`` gave a traceback (the page's slider runs from 0.05 to 0.88). Now one line
    naming the slider's range, exit 2, before any server starts."""
    line = one_line_error(run_child(["explore", "--mach", "0.95", "--grid", "17x7"], timeout=60))
    assert "--mach" in line and "0.05 to 0.88" in line and "0.95" in line


def test_item6_explore_bad_host_fails_fast():
    """Item 6: ``explore --host 999.1.1.1`` hung with no server (here: the timeout). Now the address is checked
    before the server starts: one line, exit 2, in seconds; an address of another machine likewise."""
    t0 = time.perf_counter()
    line = one_line_error(run_child(["explore", "--host", "999.1.1.1", "--grid", "17x7"], timeout=60))
    assert "999.1.1.1" in line and "not a valid IP address" in line
    line = one_line_error(run(["explore", "--host", "192.0.2.77", "--grid", "17x7"]))  # TEST-NET-1: not ours
    assert "cannot listen on 192.0.2.77" in line
    assert time.perf_counter() - t0 < 30


def test_item6_boundary_into_a_read_only_folder(tmp_path):
    """Item 6: ``boundary -o`` into a read-only folder ended in a PermissionError traceback after the work. Now one
    line naming the folder, exit 2, before any point is computed, and nothing written."""
    folder = read_only_folder(tmp_path)
    before = set(os.listdir(folder)) if folder != Path("/proc") else None
    target = folder / "eigenfoil-test-boundary.csv"
    line = one_line_error(run(["boundary", *TINY, "--mach", "0.5,0.6", "--states", "12", "--workers", "0", "-o",
                               target]))
    assert f"argument -o: cannot write {target}" in line and "not writable" in line
    assert not target.exists() and not Path(f"{target}.lock").exists()
    if before is not None:
        assert set(os.listdir(folder)) == before


def test_item6_closed_stdout_is_one_line():
    """Item 6: with stdout closed (``eigenfoil steady ... >&-``) the result was lost in an AttributeError traceback
    from ``emit`` after the work. Now one line before the work, exit 2. With stderr closed, the exit codes hold."""
    rc, _, err = run_child(["steady", *TINY, "--mach", "0.5"], close_stdout=True)
    assert rc == 2 and "Traceback" not in err, err
    assert err.splitlines() == ["eigenfoil: error: standard output is closed: nothing could be printed (give the "
                                "command a stdout, e.g. '> result.txt')"]
    # stderr closed (2>&-): a refused input still exits 2 (the old code: an AttributeError, exit 1), a good one 0
    rc, out, _ = run_child(["steady", *TINY, "--mach", "2"], close_stderr=True)
    assert rc == 2 and out == ""
    rc, out, _ = run_child(["steady", *TINY, "--mach", "0.5"], close_stderr=True)
    assert rc == 0 and out.startswith("airfoil   NACA 0012")


def test_item6_unwritable_plot_is_refused_before_the_work(tmp_path):
    """Item 6: ``--plot`` to an unwritable place failed only after the whole computation, naming the temporary
    ``.part`` file. Now it is refused first: with ``--max-iter 1`` (a steady solve that cannot converge, exit 3 once
    the work starts) the run ends with exit 2 and a line naming the user's path, no ``.part``."""
    target = read_only_folder(tmp_path) / "eigenfoil-test-locus.svg"
    line = one_line_error(run(["flutter", *TINY, "--mach", "0.5", "--states", "12", "--max-iter", "1", "--plot",
                               target]))
    assert f"argument --plot: cannot write {target}" in line and ".part" not in line
    assert not target.exists()


# ---------------------------------------------------------------------------------------------------------- item 7


def test_item7_two_boundary_runs_on_one_csv_leave_each_point_once(tmp_path):
    """Item 7: two ``boundary`` runs on one CSV at once both said "written" and left duplicates and a lost row (the
    old code had no lock). Now the second waits for the first (a note says so), then finds every point done: each
    Mach number is in the file exactly once, both exit 0 with the same rows, and no lock or temporary file is
    left."""
    out = tmp_path / "b.csv"
    argv = [sys.executable, "-m", "eigenfoil.explorer", "boundary", "--airfoil", "naca0012", "--alpha", "0", "--grid",
            "33x13", "--states", "12", "--workers", "0", "--mach", "0.5:0.65:6", "-o", str(out), "--json"]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    procs = [subprocess.Popen(argv, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], results
    machs = [line.split(",")[0] for line in out.read_text().splitlines()[1:]]
    assert sorted(machs, key=float) == machs and len(machs) == 6 and len(set(machs)) == 6, machs
    rows = [json.loads(o)["rows"] for o, _ in results]
    assert rows[0] == rows[1]
    assert sorted(os.listdir(tmp_path)) == ["b.csv"]


def test_item7_record_refuses_to_replace_a_recording_without_force(tmp_path):
    """Item 7: ``record`` silently replaced an existing recording. Now it is refused (one line, exit 2, the file
    untouched) unless ``--force``, which replaces it atomically (no temporary file left)."""
    target = tmp_path / "case.rrd"
    target.write_bytes(b"an earlier recording")
    argv = ["record", *TINY, "--mach", "0.5", "--states", "12", "--count", "2", "--far-field", "local", "--omega",
            "0:1:3", "--modes", "1", "--phases", "2", "-o", target]
    line = one_line_error(run(argv))
    assert f"{target} exists; --force replaces it" in line
    assert target.read_bytes() == b"an earlier recording"
    code, out, err = run([*argv, "--force"])
    assert code == 0, err
    assert target.read_bytes() != b"an earlier recording" and sorted(os.listdir(tmp_path)) == ["case.rrd"]


# ---------------------------------------------------------------------------------------------------------- item 8


def test_item8_refused_inputs_say_what_is_wrong(tmp_path):
    """Item 8: misleading messages. ``--mach 1e-9`` advised "a lower --mach" (after a failed solve, exit 3); a flat
    plate and a miscounted Lednicer file were both "self-intersecting"; a folded grid advised "another wall
    spacing", which no command offers; ``flutter --method vg --states 40`` ignored --states; ``--states 2000`` on a
    17x7 grid ran for many minutes and did not say how many states it kept (``eigen --count 2000`` on the layer
    likewise). Now one line each, exit 2, saying what is wrong and what to do."""
    steady = ["steady", "--mach", "0.5", "--alpha", "1", "--grid", "33x13", "--airfoil"]
    line = one_line_error(run(["steady", *TINY, "--mach", "1e-9"]))
    assert "below 0.001" in line and "lower --mach" not in line

    flat = tmp_path / "flat.dat"
    x = 0.5 * (1 + np.cos(np.linspace(0, 2 * np.pi, 41)))
    flat.write_text("FLAT PLATE\n" + "\n".join(f"{v:.6f} 0.0" for v in x) + "\n")
    line = one_line_error(run([*steady, flat]))
    assert "zero thickness" in line and "self-intersecting" not in line

    rows = naca_file(tmp_path / "n.dat").read_text().splitlines()[1:]
    upper, lower = rows[:61][::-1], rows[60:]
    led = tmp_path / "lednicer.dat"
    led.write_text("MISCOUNTED\n61. 61.\n\n" + "\n".join(upper) + "\n\n" + "\n".join(lower[1:]) + "\n")  # 61 + 60
    line = one_line_error(run([*steady, led]))
    assert "Lednicer count line (61 upper + 61 lower = 122 points), but 121 points follow" in line
    assert "self-intersecting" not in line

    bump = tmp_path / "bump.dat"
    t = np.linspace(0, 2 * np.pi, 201)
    x = 0.5 * (1 + np.cos(t))
    yt = 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3 - 0.1036 * x ** 4)
    y = np.where(t <= np.pi, yt, -yt) + 0.1 * np.exp(-((x - 0.5) / 0.02) ** 2) * (t <= np.pi)
    bump.write_text("BUMP\n" + "\n".join(f"{a:.6f} {b:.6f}" for a, b in zip(x, y)) + "\n")
    line = one_line_error(run(["steady", "--mach", "0.5", "--alpha", "1", "--grid", "65x25", "--airfoil", bump]))
    assert "folded cells" in line and "smooth the contour" in line and "wall spacing" not in line

    line = one_line_error(run(["flutter", *TINY, "--mach", "0.5", "--method", "vg", "--states", "40"]))
    assert "argument --states: only with --method rom" in line
    t0 = time.perf_counter()
    line = one_line_error(run(["flutter", *TINY, "--mach", "0.5", "--states", "2000"]))
    assert "argument --states: at most 238 on a 17x7 grid" in line and "got 2000" in line
    line = one_line_error(run(["eigen", *TINY, "--mach", "0.5", "--count", "2000", "--far-field", "layer"]))
    assert "argument --count: at most 238 on a 17x7 grid" in line  # (it ran for minutes on the layer)
    assert time.perf_counter() - t0 < 10


def test_item8_notes_on_results_that_need_one(tmp_path):
    """Item 8: results that needed a word and had none: ``--omega 1e10`` printed |c_l| 1e17 with nothing about the
    grid's resolution; a rotated coordinate file was turned onto the x axis silently; a blunt 10 % edge printed
    c_d -0.05 with no note. Now one warning or note line each (exit 0)."""
    code, out, err = run(["response", *TINY, "--mach", "0.5", "--motion", "pitch", "--omega", "0.5,1e10"])
    assert code == 0
    assert err.splitlines() == [
        "eigenfoil: warning: argument --omega: omega_bar up to 1e+10 is beyond what the 17x7 grid resolves (about "
        "4.09: 8 wall nodes per convected wavelength 2 pi / omega_bar); the loads above it are not those of the flow "
        "(use a finer --grid)"]
    code, out, err = run(["response", *TINY, "--mach", "0.5", "--motion", "pitch", "--omega", "0:2:3"])
    assert code == 0 and err == ""  # within what the grid resolves: no warning

    turned = naca_file(tmp_path / "turned.dat", rotate_deg=5.0)
    code, out, err = run(["steady", "--airfoil", turned, "--mach", "0.5", "--alpha", "1", "--grid", "33x13"])
    assert code == 0, err
    assert err.count("\n") == 1 and err.startswith("eigenfoil: note: ") and "at -5.00 deg to the file's x axis" in err
    code, out, err = run(["steady", "--airfoil", naca_file(tmp_path / "n.dat"), "--mach", "0.5", "--alpha", "1",
                          "--grid", "33x13"])
    assert code == 0 and err == ""

    cut = 0.7  # NACA 0012 cut at 70 % of its chord: a base of 0.095 chords
    x = 0.5 * (1 - np.cos(np.linspace(0, np.pi, 61))) * cut
    yt = 0.6 * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3 - 0.1015 * x ** 4)
    xs, ys = np.concatenate([x[::-1], x[1:]]) / cut, np.concatenate([yt[::-1], -yt[1:]]) / cut
    blunt = tmp_path / "blunt.dat"
    blunt.write_text("BLUNT\n" + "\n".join(f"{a:.6f} {b:.6f}" for a, b in zip(xs, ys)) + "\n")
    code, out, err = run(["steady", "--airfoil", blunt, "--mach", "0.3", "--alpha", "1", "--grid", "33x13"])
    assert code == 0, err
    cd = float(re.search(r"c_d\s+(-?[0-9.]+)", out).group(1))
    assert cd < 0
    assert "note      negative pressure drag" in out and "blunt trailing edge (base 0.1" in out
