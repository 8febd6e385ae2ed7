"""Timing of the unsteady frequency response (what ``eigenfoil response`` does): steady solve, linearisation, and the
direct solve of equation (7) per frequency, split into its parts, against a whole 41-frequency sweep.

    PYTHONPATH=. python3 benchmarks/response.py             (from the repo root; several minutes on 2 cores)
    PYTHONPATH=. python3 benchmarks/response.py --quick     (129x51 only; about a minute)
    PYTHONPATH=. python3 benchmarks/response.py --threaded  (leave OpenBLAS threading as it is; default: one
                                                            thread, as the CLI)

For NACA 0012 at alpha = 0, M = 0.5 (subsonic) and M = 0.8 (transonic), on 129x51 and 257x101, with each far field
(local, then the default layer: core.absorbing_layer), all in one run:

* steady: one ``solve_steady`` from a cold start (discretisation and Mach continuation included, grid generation not);
* linearise: ``core.unsteady.linearise`` about that flow (A0, A1, A2, both motions' right-hand sides, load operators);
* per frequency, as ``frequency_response`` does it: matrix (``ops.matrix(w)``: A0 + j w A1 + w^2 A2 to CSC), LU
  (``ops.factor(w)``: core.sparse_lu.factorise of that matrix with the operators' cached ordering, the layer's
  auxiliary unknowns eliminated first), solve (building the right-hand
  side and the back-substitution, for both motions), loads (``ops.loads``, both motions), and their sum. The LU's
  pivoting, and so its fill and time, change with the frequency, so each part is the mean over omega_bar = 0, 0.5, 1,
  1.5, 2 (SPLIT) of its median time at each (benchmarks/lu.py compares this LU with the one it replaced);
* sweep: ``frequency_response`` over omega_bar = 0..2 (41 frequencies) with both motions;
* sweep / (41 LU): how much of the sweep the LUs are not (1 = nothing but LUs);
* /local: the per-frequency sum against that of the local far field in the same run (the cost of the layer).

Every time is the median of a few repeats (REPEATS, SWEEP_REPEATS); the steady solve is repeated too (a cold start
each time). Sizes: N unknowns of (7), nnz of the matrix, fill = nnz(L + U) / nnz(matrix) (mean over SPLIT).
"""
from __future__ import annotations

import argparse
import statistics
from contextlib import nullcontext

import numpy as np
from eigenfoil.core.conventions import FAR_FIELDS
from eigenfoil.core.eigenmodes import blas_threads
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid
from eigenfoil.core.steady import solve_steady
from eigenfoil.core.unsteady import MOTIONS, frequency_response, linearise
from timing import median_time  # benchmarks/timing.py, beside this script

CASES = [("subsonic", 0.5, 0.0), ("transonic", 0.8, 0.0)]
GRIDS = [(129, 51), (257, 101)]
SPLIT = np.linspace(0.0, 2.0, 5)  # the frequencies of the per-frequency split (the span of the sweep)
SWEEP = np.linspace(0.0, 2.0, 41)
REPEATS = 3  # per-frequency parts, at each frequency of SPLIT
SWEEP_REPEATS = 3  # steady solve, linearise, sweep


def per_frequency(ops, w: float) -> dict:
    """Median times (s) of the parts of one direct solve at w, both motions, as frequency_response does it."""
    t_matrix, K = median_time(lambda: ops.matrix(w), REPEATS)
    t_lu, lu = median_time(lambda: ops.factor(w), REPEATS)
    t_solve, v = median_time(lambda: {m: lu.solve(ops.rhs(m, w)) for m in MOTIONS}, REPEATS)
    t_loads, _ = median_time(lambda: {m: ops.loads(m, w, v[m]) for m in MOTIONS}, REPEATS)
    return {"matrix": t_matrix, "lu": t_lu, "solve": t_solve, "loads": t_loads, "nnz": K.nnz,
            "fill": lu.nnz / K.nnz}


def mean_split(ops) -> dict:
    """per_frequency averaged over the SPLIT frequencies."""
    splits = [per_frequency(ops, w) for w in SPLIT]
    return {key: statistics.fmean(f[key] for f in splits) for key in splits[0]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the 257x101 grid")
    parser.add_argument("--threaded", action="store_true",
                        help="leave OpenBLAS threading as it is (default: one thread, as eigenfoil response)")
    args = parser.parse_args(argv)
    grids = GRIDS[:1] if args.quick else GRIDS
    foil = load_airfoil("naca0012")

    print(f"NACA 0012, alpha 0, direct frequency response; medians of {REPEATS} (per-frequency parts) and "
          f"{SWEEP_REPEATS} (steady, linearise, sweep) repeats; BLAS {'threaded' if args.threaded else '1 thread'}")
    print(f"per frequency: mean over omega_bar = {', '.join(f'{w:g}' for w in SPLIT)}, both motions; sweep: "
          f"{SWEEP.size} frequencies {SWEEP[0]:g}..{SWEEP[-1]:g}, both motions; times in s unless ms")
    header = (f"{'case':<9} {'M':>4} {'grid':>8} {'far':>5} {'N':>6} {'nnz':>7} {'fill':>5} {'steady':>7} {'linear.':>7} "
              f"{'mat ms':>7} {'LU ms':>7} {'sol ms':>7} {'load ms':>7} {'sum ms':>7} {'sweep':>7} "
              f"{'sw/41LU':>7} {'/local':>6}")
    print(header)
    print("-" * len(header), flush=True)
    with nullcontext() if args.threaded else blas_threads(1):
        for ni, nj in grids:
            grid = make_ogrid(foil, ni, nj, 10.0)
            for name, mach, alpha in CASES:
                t_steady, flow = median_time(lambda: solve_steady(grid, mach, alpha), SWEEP_REPEATS)
                local = None
                for far in reversed(FAR_FIELDS):  # local first: the ratio column is against it
                    t_lin, ops = median_time(lambda: linearise(flow, far_field=far), SWEEP_REPEATS)
                    f = mean_split(ops)
                    t_sweep, _ = median_time(lambda: frequency_response(ops, SWEEP), SWEEP_REPEATS)
                    parts = f["matrix"] + f["lu"] + f["solve"] + f["loads"]
                    local = parts if local is None else local
                    ms = [1e3 * t for t in (f["matrix"], f["lu"], f["solve"], f["loads"], parts)]
                    print(f"{name:<9} {mach:>4} {f'{ni}x{nj}':>8} {far:>5} {ops.size:>6} {round(f['nnz']):>7} "
                          f"{f['fill']:>5.1f} {t_steady:>7.2f} {t_lin:>7.2f} " + " ".join(f"{t:>7.1f}" for t in ms)
                          + f" {t_sweep:>7.2f} {t_sweep / (SWEEP.size * f['lu']):>7.2f} {parts / local:>6.2f}",
                          flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
