"""Latency of the explorer (explorer/app.py), server side: the time from a slider change to every update sent.

    OPENBLAS_NUM_THREADS=1 python benchmarks/explorer.py [--grid 129x51] [--repeat 3]

A real viser server on 127.0.0.1 (no browser). Setting a handle's value runs its callbacks synchronously, exactly as
a client's change does; the time until it returns covers the model rebuild, the response, error, eigenvalue and
V-g evaluation, the three plotly figures, the readouts and the mode surface (all queued to the clients). The root
locus of the new model (core.aeroelastic.root_locus on the explorer's LOCUS_POINTS reduced velocities, flutter
bisected to 1e-4) runs on the background worker; "locus" is the time until it too has been sent.

Rows: number of Arnoldi-Ritz states (20 to 100) at a shift where the explorer has already built (or prefetched in the
background) a larger model, whose leading part is the smaller one; a new shift (one sparse LU and the Arnoldi build of
40 states in the callback); then the reduced-velocity slider (eigenvalues of the coupled (k + 4) problem at that u_bar, root-locus marker, readouts,
airfoil pose). Aims of issue 7: under 100 ms for a model change, under 20 ms for a reduced-velocity change.
"""
from __future__ import annotations

import argparse
import statistics
import time



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default="129x51")
    ap.add_argument("--airfoil", default="naca64a010")
    ap.add_argument("--mach", type=float, default=0.75)
    ap.add_argument("--alpha", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    from eigenfoil.core.eigenmodes import blas_threads
    from eigenfoil.core.grid import parse_grid
    from eigenfoil.explorer.analysis import Analysis, CaseSpec
    from eigenfoil.explorer.app import Explorer

    with blas_threads(1):
        t0 = time.perf_counter()
        an = Analysis(CaseSpec(args.airfoil, args.mach, args.alpha, parse_grid(args.grid)))
        print(f"case {an.spec.describe()}: {an.ops.size} unknowns, analysis {time.perf_counter() - t0:.1f} s "
              f"(steady {an.timings['steady']:.2f}, linearise {an.timings['linearise']:.2f}, "
              f"{len(an.omega_direct)} direct solves {an.timings['direct']:.2f})")
        ex = Explorer(analysis=an, port=8765, animate=False)
        try:
            ex.wait_idle(600)
            print(f"\n{'change':>22} {'to every update (ms)':>22} {'+ root locus (ms)':>18}   (median of {args.repeat})")
            for k in (20, 40, 60, 80, 100):
                sync, full = [], []
                for r in range(args.repeat):
                    ex.states_in.value = k - 1 if r % 2 else k + 1  # move away, then time the change to k
                    ex.wait_idle(600)
                    t = time.perf_counter()
                    ex.states_in.value = k
                    sync.append(time.perf_counter() - t)
                    ex.wait_idle(600)
                    full.append(time.perf_counter() - t)
                print(f"{f'states -> {k}':>22} {1e3 * statistics.median(sync):>22.1f} "
                      f"{1e3 * statistics.median(full):>18.1f}")
            cold = []
            for r in range(args.repeat):  # a new shift: one sparse LU of Q(s) and the Arnoldi build of 40 states
                ex.states_in.value = 40
                ex.wait_idle(600)
                t = time.perf_counter()
                ex.shift_re_in.value = round(0.55 + 0.05 * r, 2)
                cold.append(time.perf_counter() - t)
                ex.wait_idle(600)
            print(f"{'new shift, 40 states':>22} {1e3 * statistics.median(cold):>22.1f} {'':>18}   "
                  "(LU at the shift + Arnoldi build, then larger models are prefetched in the background)")
            times = []
            for i in range(20 * args.repeat):
                u = 2.0 + 0.37 * i % 20
                t = time.perf_counter()
                ex.ubar_in.value = round(u, 2) if round(u, 2) != ex.ubar_in.value else round(u + 0.01, 2)
                times.append(time.perf_counter() - t)
            print(f"{'u_bar (40 states)':>22} {1e3 * statistics.median(times):>22.1f} {'-':>18}   "
                  f"(max {1e3 * max(times):.1f} ms)")
        finally:
            ex.stop()


if __name__ == "__main__":
    main()
