"""The one sparse LU (core.sparse_lu) against the LU it replaced, and the steady solver on three grids, in one run.

    PYTHONPATH=. python3 benchmarks/lu.py            (from the repo root; about 3 minutes on 2 cores)
    PYTHONPATH=. python3 benchmarks/lu.py --quick    (129x51 and 257x101 only for the steady table)

Part 1, the direct frequency response of NACA 64A010 at M 0.79, alpha 0 (equation (7), both motions), on 129x51 and
257x101. Per frequency, as ``core.unsteady.frequency_response`` does it: matrix (A0 + j w A1 + w^2 A2 to CSC), LU,
solve (right-hand sides and back-substitution, plunge and pitch), loads. "before": ``scipy.sparse.linalg.splu`` with
``permc_spec="MMD_AT_PLUS_A"`` (what every LU of core/ was); "now": ``core.sparse_lu.factorise`` with the ordering of
the operators (``sparse_lu.ordering(A0, A1, A2)``: METIS nested dissection of their union pattern; local far
field), computed once per pattern and shown separately ("order", not in the per-frequency times). Each time is the median of REPEATS
at each of omega_bar = 0, 0.5, 1, 1.5, 2, averaged over them. fill = nnz(L + U) / nnz(matrix); LU/bef and tot/bef:
the LU and the whole per-frequency solve against "before"; max |dy|/|y|: the largest difference of c_l, c_m
between the two, relative to the largest coefficient.

Part 2, the steady solve of NACA 0012 at M 0.8, alpha 0 (``core.steady.solve_steady`` from a cold start:
discretisation and grid sequencing included, grid generation not) on 129x51, 257x101 and 513x201. "first": the first
solve on the grid in the process, with the LU orderings of all its grids (the ordering cache cleared before);
"again": the median of STEADY_REPEATS further cold starts (the orderings cached, as for every later solve on that
grid; not run on 513x201). Newton steps (all grids, and on the finest), c_l, the upper-surface shock position, and
the exponent p of t ~ N^p between consecutive grids (N unknowns; from "first").

BLAS is limited to one thread, as in the ``eigenfoil`` commands (core.eigenmodes.blas_threads).
"""
from __future__ import annotations

import argparse
import math
import statistics

import numpy as np
import scipy.sparse.linalg as spla

from eigenfoil.core import sparse_lu
from eigenfoil.core.eigenmodes import blas_threads
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid
from eigenfoil.core.steady import solve_steady
from eigenfoil.core.unsteady import MOTIONS, linearise
from timing import median_time, print_header  # benchmarks/timing.py, beside this script

RESPONSE_CASE = ("naca64a010", 0.79, 0.0)
RESPONSE_GRIDS = [(129, 51), (257, 101)]
SPLIT = np.linspace(0.0, 2.0, 5)
REPEATS = 3
STEADY_CASE = ("naca0012", 0.8, 0.0)
STEADY_GRIDS = [(129, 51), (257, 101), (513, 201)]
STEADY_REPEATS = 3


def per_frequency(ops, w: float, factorise) -> dict:
    """Median times (s) of the parts of one direct solve at w, both motions, with the LU ``factorise(K)``."""
    t_matrix, K = median_time(lambda: ops.matrix(w), REPEATS)
    t_lu, lu = median_time(lambda: factorise(K), REPEATS)
    t_solve, v = median_time(lambda: {m: lu.solve(ops.rhs(m, w)) for m in MOTIONS}, REPEATS)
    t_loads, y = median_time(lambda: {m: ops.loads(m, w, v[m]) for m in MOTIONS}, REPEATS)
    nnz = lu.nnz if hasattr(lu, "nnz") else lu.L.nnz + lu.U.nnz
    return {"matrix": t_matrix, "lu": t_lu, "solve": t_solve, "loads": t_loads, "fill": nnz / K.nnz,
            "total": t_matrix + t_lu + t_solve + t_loads, "y": np.array([y[m] for m in MOTIONS])}


def response_table() -> None:
    foil, mach, alpha = RESPONSE_CASE
    print_header(f"Part 1: direct response per frequency, {foil.upper()} M {mach} alpha {alpha}, both motions; mean "
                 f"over omega_bar = {', '.join(f'{w:g}' for w in SPLIT)} of medians of {REPEATS}; times in ms",
                 "grid:8 N:6 LU:-7 fill:5 mat:6 LU:7 solve:6 loads:6 total:7 order:6 LU/bef:6 tot/bef:7 max~|dy|/|y|:12")
    for ni, nj in RESPONSE_GRIDS:
        flow = solve_steady(make_ogrid(load_airfoil(foil), ni, nj, 10.0), mach, alpha)
        ops = linearise(flow, far_field="local")  # the LU of the whole matrix, before and now
        t_order, order = median_time(lambda: sparse_lu.Ordering.compute(ops.A0, ops.A1, ops.A2), 1)
        sparse_lu.ordering(ops.A0, ops.A1, ops.A2)  # into the cache, as frequency_response
        methods = {"before": lambda K: spla.splu(K, permc_spec="MMD_AT_PLUS_A"),
                   "now": lambda K: sparse_lu.factorise(K, order)}
        rows = {name: [per_frequency(ops, w, fn) for w in SPLIT] for name, fn in methods.items()}
        mean = {name: {k: statistics.fmean(r[k] for r in rs) for k in ("matrix", "lu", "solve", "loads", "total",
                                                                       "fill")} for name, rs in rows.items()}
        dy = max(float(np.max(np.abs(a["y"] - b["y"])) / np.max(np.abs(a["y"])))
                 for a, b in zip(rows["before"], rows["now"]))
        for name in methods:
            f = mean[name]
            ratio = f["total"] / mean["before"]["total"]
            lu_ratio = f["lu"] / mean["before"]["lu"]
            print(f"{f'{ni}x{nj}':>8} {ops.size:>6} {name:<7} {f['fill']:>5.1f} " +
                  " ".join(f"{1e3 * f[k]:>{wd}.1f}" for k, wd in (("matrix", 6), ("lu", 7), ("solve", 6),
                                                                  ("loads", 6), ("total", 7))) +
                  (f" {1e3 * t_order:>6.1f} {lu_ratio:>6.2f} {ratio:>7.2f} {dy:>12.1e}" if name == "now" else
                   f" {'':>6} {1.0:>6.2f} {1.0:>7.2f} {'':>12}"), flush=True)


def steady_table(grids) -> None:
    foil, mach, alpha = STEADY_CASE
    title = (f"\nPart 2: steady solve, {foil.upper()} M {mach} alpha {alpha}, cold start (grid sequencing); first "
             f"solve (orderings included) and median of {STEADY_REPEATS} more (not on 513x201)")
    print_header(title, "grid:8 N:7 first~s:8 again~s:8 steps:5 finest:6 c_l:10 shock~x/c:9 p:5")
    prev = None
    for ni, nj in grids:
        grid = make_ogrid(load_airfoil(foil), ni, nj, 10.0)
        sparse_lu.clear_cache()
        t, sol = median_time(lambda: solve_steady(grid, mach, alpha), 1)
        again = f"{median_time(lambda: solve_steady(grid, mach, alpha), STEADY_REPEATS)[0]:>8.2f}" if ni < 300 else \
            f"{'':>8}"
        upper = [s["x"] for s in sol.shocks if s["surface"] == "upper"]
        finest = sum(1 for h in sol.history if h.grid == (ni, nj))
        n = sol.n_unknowns
        p = "" if prev is None else f"{math.log(t / prev[1]) / math.log(n / prev[0]):5.2f}"
        print(f"{f'{ni}x{nj}':>8} {n:>7} {t:>8.2f} {again} {sol.iterations:>5} {finest:>6} {sol.cl:>10.2e} "
              f"{(upper[0] if upper else float('nan')):>9.4f} {p:>5}", flush=True)
        prev = (n, t)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="steady table without 513x201")
    args = parser.parse_args(argv)
    with blas_threads(1):
        response_table()
        steady_table(STEADY_GRIDS[:2] if args.quick else STEADY_GRIDS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
