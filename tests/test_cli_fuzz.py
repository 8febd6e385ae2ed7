"""A seeded fuzz test of the command line (issue 38's acceptance): a few hundred runs of every command with random
and adversarial values of its options (non-finite and huge numbers, Unicode minus, comma decimals, malformed ranges
and grids, devices, FIFOs, folders and huge files as inputs and outputs, read-only places), each of which must end
with exit 0, 2 or 3, no traceback, every line on stderr an ``eigenfoil: ...`` line (the last one the error of a
failed run), no temporary, lock or half-written file, no output at all from a failed run, within its time limit,
and within a memory cap (RLIMIT_AS of the child process that runs them: a MemoryError is a failure).

The cases run in one child process through ``eigenfoil.explorer.cli.main`` (in-process, so the few hundred cost
one interpreter start), each in a folder of its own and under an alarm. Valid values are tiny (grids 17x5, 17x7,
33x13; a handful of states and frequencies; local workers 0), so the runs that do work take well under a second.
"""
from __future__ import annotations

import io
import json
import os
import random
import re
import resource
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

import pytest

SEED = 38
CASES = 400
CASE_SECONDS = 20  # alarm of one case (the slowest valid case takes about 2 s)
MEMORY = 4_000_000_000  # RLIMIT_AS of the child, bytes (rerun maps about 1 GB of address space beside numpy)
HERE = Path(__file__).resolve().parent

# ------------------------------------------------------------------------------------------------- values of options

NUMBERS_BAD = ["nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e999", "1e-320", "", " ", "abc", "\u22120.5", "0,5",
               "0.8.1", "1e3", "0x10", "9" * 400, "-1", "0", "-0", "1_0", "--1", "None", "1j"]
AIRFOILS_GOOD = ["naca0012", "naca2412", "naca0012-closed", "naca64a010", "{fix}/good.dat"]
AIRFOILS_BAD = ["naca0000", "naca9999", "naca12", "mbba3", "/dev/zero", "/dev/null", "{fix}/fifo.dat", "{fix}",
                "{fix}/big.dat", "{fix}/binary.dat", "{fix}/flat.dat", "{fix}/missing.dat", "{fix}/lednicer.dat",
                "", "-", "naca0012" * 100, "\u22120012"]
GRIDS_GOOD = ["17x7", "17x5", "17X7", "33x13"]
GRIDS_BAD = ["100001x101", "1025x4001", "0x0", "17x7x3", "x", "-17x7", "1e3x5", "18x7", "15x7", "17x4",
             "99999999999999999999x5", "17 x 7", "", "nan", "17x7.0"]
MACHS_GOOD = ["0.3", "0.5", "0.6"]
MACHS_BAD = NUMBERS_BAD + ["1", "1.2", "1e-9", "0.95", "0.999999"]
ALPHAS_GOOD = ["0", "1", "-1.5"]
ALPHAS_BAD = NUMBERS_BAD + ["16", "-90", "1e5"]
OMEGAS_GOOD = ["0.5", "0:1:3", "0.1,0.5,1", "0:2:5"]
OMEGAS_BAD = NUMBERS_BAD + ["0:2:0.5", "0:2:1", "2:0:1e9", "0:1:100001", "-1", "0:0:3", "1e10", "0.5,nan", ",", ":::",
                            "0:1:3:4", "0,,1"]
MACH_RANGES_GOOD = ["0.5", "0.5,0.6", "0.5:0.6:2"]
MACH_RANGES_BAD = MACHS_BAD + ["0.5:0.85:0.025", "0.5:0.6:1", "0.5:1.5:3", "0.6:0.6:2", "0.5:0.6:99999999", ":"]
STATES_GOOD = ["6", "8", "12"]
STATES_BAD = ["0", "5", "-3", "2001", "2000", "99999999999999999999", "1e2", "12.5", "", "nan", "240"]
SHIFTS = ["0.5,0.5", "auto", "nan,1", "1", "1,2,3", "", "inf,0", "\u22120.2,1", "0.5;0.5", "0.1,0.3"]
REGIONS = [["--count", "2"], ["--count", "0"], ["--count", "-1"], ["--count", "99999"], ["--count", "abc"],
           ["--circle", "0,0.5,0.3"], ["--circle", "0,0.5,-1"], ["--circle", "nan,0,1"], ["--circle", "0,0.5"],
           ["--box", "-0.5,0.5,0,1"], ["--box", "1,0,0,1"], ["--box", "inf,0,0,1"], []]
RADII = ["10", "2", "5", "1", "0", "-5", "1e9", "nan", "inf", "1001", ""]
OUTPUTS_OK = {"csv": "{case}/out.csv", "rrd": "{case}/out.rrd", "svg": "{case}/plot.svg", "html": "{case}/plot.html",
              "npz": "{case}/model.npz"}
OUTPUTS_BAD = ["{case}", "{case}/missing/out.{ext}", "/proc/eigenfoil-fuzz.{ext}", "{fix}/fifo.{ext}",
               "{case}/out.txt", "", "{fix}/readonly.{ext}", "/dev/null"]


def pick(rng: random.Random, good, bad, p_bad: float):
    """A good value, or a bad one with probability p_bad."""
    return rng.choice(bad) if rng.random() < p_bad else rng.choice(good)


def output(rng: random.Random, ext: str, p_bad: float) -> str:
    """The path of an output option: a fresh file of the case's folder, or an adversarial place."""
    if rng.random() < p_bad:
        return rng.choice(OUTPUTS_BAD).replace("{ext}", ext)
    return OUTPUTS_OK[ext]


def case_options(rng: random.Random, p: float, mach_range: bool = False) -> list[str]:
    """--airfoil, --mach, --alpha, --grid, --radius and sometimes --max-iter and --shock-model."""
    argv = ["--airfoil", pick(rng, AIRFOILS_GOOD, AIRFOILS_BAD, p),
            "--mach", pick(rng, MACH_RANGES_GOOD if mach_range else MACHS_GOOD,
                           MACH_RANGES_BAD if mach_range else MACHS_BAD, p),
            "--alpha", pick(rng, ALPHAS_GOOD, ALPHAS_BAD, p), "--grid", pick(rng, GRIDS_GOOD, GRIDS_BAD, p)]
    if rng.random() < 0.3:
        argv += ["--radius", rng.choice(RADII)]
    if rng.random() < 0.2:
        argv += ["--max-iter", rng.choice(["1", "0", "-1", "40", "99999999999", "x"])]
    if rng.random() < 0.3:
        argv += ["--shock-model", rng.choice(["vorticity", "entropy", "isentropic", "euler", ""])]
    if rng.random() < 0.3:
        argv += ["--far-field", rng.choice(["layer", "local", "LOCAL", "none"])]
    return argv


def structure_options(rng: random.Random) -> list[str]:
    """Sometimes a preset or a parameter of the typical section, good or bad."""
    argv = []
    if rng.random() < 0.2:
        argv += ["--structure", rng.choice(["isogai-a", "theodorsen-check", "nonsense", ""])]
    if rng.random() < 0.2:
        argv += [f"--{rng.choice(['a', 'x-alpha', 'r-alpha2', 'mu', 'omega-ratio'])}",
                 rng.choice(["1", "-1", "0", "nan", "1e308", "60", "-2"])]
    if rng.random() < 0.15:
        argv += ["--u-max", rng.choice(["0.1", "5", "1e5", "nan", "20"])]
    return argv


def make_case(rng: random.Random) -> list[str]:
    """The argv of one random case (placeholders {case} and {fix} for its folder and the shared fixtures)."""
    p = rng.choice([0.0, 0.03, 0.1, 0.3, 0.7])  # the share of bad values: from valid runs to garbage
    command = rng.choice(["steady", "steady", "response", "eigen", "flutter", "flutter", "boundary", "boundary",
                          "record", "record boundary", "explore", "view", "nonsense"])
    if command == "steady":
        return ["steady", *case_options(rng, p), *(["--json"] if rng.random() < 0.5 else [])]
    if command == "response":
        argv = ["response", *case_options(rng, p), "--motion", pick(rng, ["pitch", "plunge"], ["yaw", ""], p),
                "--omega", pick(rng, OMEGAS_GOOD, OMEGAS_BAD, p)]
        method = rng.choice(["direct", "direct", "arnoldi", "eigen", "eigenmode", "magic"])
        argv += ["--method", method]
        if rng.random() < 0.3:
            argv += ["--axis", rng.choice(["0.25", "-0.5", "nan", "1e300", "2000"])]
        if method in ("arnoldi", "magic") or rng.random() < 0.1:
            argv += ["--states", pick(rng, STATES_GOOD, STATES_BAD, p)]
        if method in ("eigen", "eigenmode"):
            argv += rng.choice(REGIONS[:6])
            if rng.random() < 0.3:
                argv += ["--corrections", rng.choice(["0", "5", "11", "-1"])]
        if rng.random() < 0.3:
            argv += ["--check", rng.choice(["1", "2", "0", "-5"])]
        if rng.random() < 0.3:
            argv += ["--save-model", output(rng, "npz", p)]
        return argv + (["--json"] if rng.random() < 0.5 else [])
    if command == "eigen":
        region = rng.choice(REGIONS[:-1]) if rng.random() > p else rng.choice(REGIONS)
        argv = ["eigen", *case_options(rng, p), *region]
        if rng.random() < 0.3:
            argv += [f"--shift={rng.choice(SHIFTS)}"]
        return argv + (["--json"] if rng.random() < 0.5 else [])
    if command == "flutter":
        argv = ["flutter", *case_options(rng, p), *structure_options(rng)]
        method = rng.choice(["rom", "rom", "vg", "other"])
        argv += ["--method", method]
        if method != "vg" or rng.random() < p:
            argv += ["--states", pick(rng, STATES_GOOD, STATES_BAD, p)]
        if rng.random() < 0.2:
            argv += [f"--shift={rng.choice(SHIFTS)}"]
        if method == "vg" and rng.random() < 0.5:
            argv += ["--omega", pick(rng, ["0.1:2:8", "0.05:1.5:10"], OMEGAS_BAD, p)]
        if rng.random() < 0.3:
            argv += ["--plot", output(rng, rng.choice(["svg", "html"]), p)]
        if rng.random() < 0.2:
            argv += ["--locus"]
        return argv + (["--json"] if rng.random() < 0.5 else [])
    if command == "boundary":
        argv = ["boundary", *case_options(rng, p, mach_range=True), *structure_options(rng),
                "--states", pick(rng, STATES_GOOD, STATES_BAD, p), "-o", output(rng, "csv", p),
                "--workers", pick(rng, ["0"], ["-1", "257", "x", "1e3"], p)]
        if rng.random() < 0.2:
            argv += ["--plot", output(rng, rng.choice(["svg", "html"]), p)]
        return argv + (["--json"] if rng.random() < 0.5 else [])
    if command == "record":
        argv = ["record", *case_options(rng, p), "--states", pick(rng, STATES_GOOD, STATES_BAD, p),
                *rng.choice([["--count", "2"], ["--count", "3"], ["--circle", "0,0.5,0.3"]] if rng.random() > p
                            else REGIONS),
                "--omega", pick(rng, ["0:1:3", "0.5"], OMEGAS_BAD, p), "--modes", pick(rng, ["1", "0"], ["65", "-1"], p),
                "--phases", pick(rng, ["2"], ["0", "361", "nan"], p), "-o", output(rng, "rrd", p)]
        return argv + (["--force"] if rng.random() < 0.3 else [])
    if command == "record boundary":
        argv = ["record", "boundary", *case_options(rng, p, mach_range=True), "--states",
                pick(rng, STATES_GOOD, STATES_BAD, p), "-o", output(rng, "rrd", p)]
        return argv + (["--no-eigenmodes"] if rng.random() < 0.6 else ["--count", "2"])
    if command == "explore":  # always one value the explorer refuses: a valid case would start a server
        bad = rng.choice([["--mach", rng.choice(["0.95", "0.01", "nan", "2"])], ["--host", rng.choice(
            ["999.1.1.1", "192.0.2.77", "", "not a host", "::12345", "256.0.0.1"])], ["--port", rng.choice(
                ["0", "70000", "-1"])], ["--states", rng.choice(["5", "161", "2001"])], ["--alpha", "10"],
            ["--grid", rng.choice(GRIDS_BAD[:-1])], ["--airfoil", rng.choice(AIRFOILS_BAD[:8])],
            ["--shift", rng.choice(["nan", "1,2,3", "x"])]])
        good = rng.choice([[], ["--grid", "17x7"], ["--mach", "0.5"], ["--far-field", "local"]])
        return ["explore", *good, *bad]
    if command == "view":
        return ["view", rng.choice(["{case}/missing.rrd", "{fix}/fifo.rrd", "{fix}/big.dat", "{fix}", "/dev/zero",
                                    "{fix}/binary.dat", ""]), *rng.choice([[], ["--port", "0"], ["--port", "99999"]])]
    return [rng.choice(["nonsense", "", "--help-me", "-x"]), *case_options(rng, p)]


def all_cases(seed: int = SEED, n: int = CASES) -> list[list[str]]:
    """The n cases of the seed."""
    rng = random.Random(seed)
    return [make_case(rng) for _ in range(n)]


# ----------------------------------------------------------------------------------------------- the child's side


def make_fixtures(fix: Path) -> None:
    """The shared input files of the cases: a good and a flat coordinate file, a miscounted Lednicer file, a FIFO,
    a sparse 50 MB file, a binary file, a read-only file."""
    import numpy as np

    fix.mkdir(parents=True, exist_ok=True)
    t = np.linspace(0.0, np.pi, 41)
    x = 0.5 * (1 + np.cos(t))
    yt = 0.6 * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3 - 0.1015 * x ** 4)
    rows = [f"{a:.6f} {b:.6f}" for a, b in zip(np.concatenate([x, x[::-1][1:]]), np.concatenate([yt, -yt[::-1][1:]]))]
    (fix / "good.dat").write_text("GOOD\n" + "\n".join(rows) + "\n")
    (fix / "flat.dat").write_text("FLAT\n" + "\n".join(f"{a:.6f} 0" for a in np.concatenate([x, x[::-1][1:]])) + "\n")
    (fix / "lednicer.dat").write_text("LED\n41. 41.\n" + "\n".join(rows[:40]) + "\n")
    for name in ("fifo.dat", "fifo.csv", "fifo.rrd", "fifo.svg", "fifo.html", "fifo.npz"):
        os.mkfifo(fix / name)
    with open(fix / "big.dat", "wb") as fh:
        fh.truncate(50_000_000)
    (fix / "binary.dat").write_bytes(bytes(range(256)) * 40)
    for ext in ("csv", "rrd", "svg", "html", "npz"):
        ro = fix / f"readonly.{ext}"
        ro.write_text("read-only\n")
        ro.chmod(0o444)


def run_case(argv: list[str], case: Path, fix: Path) -> dict:
    """Run one case in-process in its folder, under an alarm; its outcome (exit code, stdout, stderr, an escaped
    exception's traceback, the files left, the seconds)."""
    from eigenfoil.explorer import cli

    class Alarm(BaseException):
        pass

    def ring(signum, frame):
        raise Alarm(f"no result after {CASE_SECONDS} s")

    argv = [a.replace("{case}", str(case)).replace("{fix}", str(fix)) for a in argv]
    case.mkdir()
    out, err = io.StringIO(), io.StringIO()
    escaped = None
    t0 = time.perf_counter()
    old = signal.signal(signal.SIGALRM, ring)
    signal.alarm(CASE_SECONDS)
    cwd = os.getcwd()
    os.chdir(case)
    try:
        code = cli.main(argv, stdout=out, stderr=err)
    except BaseException:  # noqa: B902 (everything that escapes main is a failure of the test)
        code, escaped = None, traceback.format_exc()
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
        os.chdir(cwd)
    files = sorted(str(p.relative_to(case)) for p in case.rglob("*"))
    outputs = [argv[k + 1] for k, a in enumerate(argv[:-1]) if a in ("-o", "--output", "--plot", "--save-model")]
    written = {o: os.path.getsize(o) for o in outputs if o.startswith(str(case) + os.sep) and os.path.isfile(o)}
    return {"argv": argv, "code": code, "stdout": out.getvalue(), "stderr": err.getvalue(), "escaped": escaped,
            "files": files, "seconds": time.perf_counter() - t0, "outputs": outputs, "written": written}


def child_main() -> None:
    """The child: read {"cases": [...], "root": folder} on stdin, run every case, print the outcomes as JSON."""
    job = json.loads(sys.stdin.read())
    root = Path(job["root"])
    fix = root / "fixtures"
    make_fixtures(fix)
    outcomes = []
    for k, argv in enumerate(job["cases"]):
        sys.stderr.write(f"case {k}: {argv}\n")  # (the parent shows the last ones if the child dies)
        sys.stderr.flush()
        outcomes.append(run_case(argv, root / f"case{k:03d}", fix))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    sys.stdout.write(json.dumps({"outcomes": outcomes, "peak_rss": peak}))


# ------------------------------------------------------------------------------------------------------- the test


def problems(o: dict) -> list[str]:
    """What is wrong with one outcome (an empty list if nothing)."""
    found = []
    if o["escaped"]:
        found.append(f"escaped main: {o['escaped'].strip().splitlines()[-1]}")
        return found
    if o["code"] not in (0, 2, 3):
        found.append(f"exit {o['code']}")
    err = o["stderr"]
    if "Traceback" in err:
        found.append("traceback on stderr")
    lines = err.splitlines()
    point = o["argv"][0] == "boundary"  # (boundary prints each finished point on stderr: 'M = 0.5000  flutter ...')
    if any(not (line.startswith("eigenfoil: ") or point and re.match(r"M = [0-9.]+  \S", line)) for line in lines):
        found.append(f"a stderr line that is not 'eigenfoil: ...': {err[:300]!r}")
    if o["code"] in (2, 3) and not (lines and lines[-1].startswith("eigenfoil: error: ")):
        found.append(f"exit {o['code']} without a last 'eigenfoil: error:' line: {err[:300]!r}")
    others = [line for line in lines if not line.startswith(("eigenfoil: warning: ", "M = "))]
    if o["code"] in (2, 3) and len(others) != 1:  # (notes only after a success; warnings come before the work)
        found.append(f"not one error line: {err[:300]!r}")
    junk = [f for f in o["files"] if f.endswith((".part", ".lock", ".probe")) or ".probe" in f]
    if junk:
        found.append(f"temporary files left: {junk}")
    if o["code"] != 0 and o["files"]:
        found.append(f"files left by a failed run: {o['files']}")
    if o["code"] == 0 and any(o["written"].get(out, 0) == 0 for out in o["outputs"]):
        found.append(f"an output missing or empty after exit 0: {o['outputs']}, written {o['written']}")
    if o["seconds"] > CASE_SECONDS:
        found.append(f"{o['seconds']:.0f} s")
    return found


def test_the_generator_is_seeded_and_covers_every_command():
    """The same seed gives the same cases; every command (and a wrong one) is among them."""
    a, b = all_cases(), all_cases()
    assert a == b and len(a) == CASES
    firsts = {c[0] if c[0] != "record" or c[1] != "boundary" else "record boundary" for c in a}
    assert {"steady", "response", "eigen", "flutter", "boundary", "record", "record boundary", "explore",
            "view"} <= firsts


def test_fuzz_the_command_line(tmp_path):
    """CASES seeded runs of random and adversarial options across the commands, in one child process with a memory
    cap: every run ends with exit 0, 2 or 3 and one-line messages, leaves no temporary or half-written file and
    nothing at all when it fails, and stays under the cap. Prints how many ran, how many did work, the time."""
    t0 = time.perf_counter()
    job = json.dumps({"cases": all_cases(), "root": str(tmp_path)})

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))

    p = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(HERE)!r}); "
                        "import test_cli_fuzz; test_cli_fuzz.child_main()"], input=job, capture_output=True,
                       text=True, cwd=tmp_path, env=dict(os.environ, OPENBLAS_NUM_THREADS="1", MALLOC_ARENA_MAX="2"), timeout=900,
                       preexec_fn=cap)
    assert p.returncode == 0, p.stderr[-3000:]
    result = json.loads(p.stdout)
    outcomes = result["outcomes"]
    bad = [(o["argv"], problems(o)) for o in outcomes if problems(o)]
    codes = {c: sum(o["code"] == c for o in outcomes) for c in (0, 2, 3)}
    seconds = time.perf_counter() - t0
    print(f"\n{len(outcomes)} command lines in {seconds:.1f} s (exit 0: {codes[0]}, 2: {codes[2]}, 3: {codes[3]}); "
          f"child peak RSS {result['peak_rss'] / 1e6:.0f} MB under an address-space cap of {MEMORY / 1e9:g} GB; "
          f"slowest {max(o['seconds'] for o in outcomes):.1f} s")
    assert not bad, f"{len(bad)} of {len(outcomes)} runs failed:\n" + "\n".join(f"{a}: {w}" for a, w in bad[:30])
    assert codes[0] >= 20 and codes[2] >= 100  # the cases exercise both the work and the refusals
