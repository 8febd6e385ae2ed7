"""Start-up time of the command line (issue 17): ``eigenfoil --version`` and ``eigenfoil response --help`` must start
fast (target < 0.3 s), so the heavy libraries (scipy, the numerical core, viser, rerun, dask, plotly) are imported
only by the command that runs.

    /work/venv/bin/python benchmarks/cli_start.py [--runs 5]

Prints the median wall time of each command (a fresh ``python -m eigenfoil.explorer`` process each run, as the
``eigenfoil`` script runs it) and its ratio to ``python -c pass`` (the interpreter's own start-up, measured in the same
run: the machine is shared, so the ratio is the steadier figure). ``python -X importtime -m eigenfoil.explorer
--version`` shows where the time goes.

Measured on the shared 2-core machine (load about 3; 5 runs each, median), before and after the command modules
imported numpy, scipy and the core only where a command runs (explorer/cli/common.py):

    command                       before            after
    python -c pass                0.031 s           0.033 s
    eigenfoil --version           1.103 s (35x)     0.133 s (4.0x)
    eigenfoil response --help     1.236 s (39x)     0.110 s (3.3x)

(--version is the slower of the two now: importlib.metadata, imported only for it, takes about 0.03 s.)
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

COMMANDS = {
    "python -c pass": ["-c", "pass"],
    "eigenfoil --version": ["-m", "eigenfoil.explorer", "--version"],
    "eigenfoil response --help": ["-m", "eigenfoil.explorer", "response", "--help"],
}


def wall_time(args: list[str], runs: int) -> float:
    """Median wall time (s) of ``runs`` runs of ``python ARGS`` in fresh processes (output discarded)."""
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    """Measure and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    wall_time(COMMANDS["eigenfoil --version"], 1)  # warm the file cache
    base = None
    print(f"{'command':<28} {'median s':>9} {'/ python':>9}")
    print("-" * 48)
    for name, cmd in COMMANDS.items():
        t = wall_time(cmd, args.runs)
        base = t if base is None else base
        print(f"{name:<28} {t:>9.3f} {t / base:>9.1f}", flush=True)


if __name__ == "__main__":
    main()
