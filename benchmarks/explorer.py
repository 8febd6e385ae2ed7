"""Latency of the explorer (explorer/app.py), server side, in one run: the aims of issue 17.

    OPENBLAS_NUM_THREADS=1 python benchmarks/explorer.py [--grid 129x51]

A real viser server on 127.0.0.1 (no browser), the default case (NACA 64A010, M 0.75, alpha 1 deg, Isogai A, the
default far field FAR_FIELDS[0] and the default model: Arnoldi-Ritz, DEFAULT_STATES states, the shift tuned to the
flutter frequency as by ``eigenfoil flutter``). Setting a handle's value runs its callbacks as a client's change does.
"on screen" is the time until the callback returned with the change on screen (model, plots, readouts, mode
surface queued to the clients), or, for work done in the background, until the new case or model is shown;
"complete" adds what follows in the background (the root locus of a new model, the tuning of the shift, the direct
reference response of a new case). With the shift tuned, a new case shows first the model about the previous case's
tuned shift ("on screen"), then the tuned model and its flutter point ("its tuned flutter point", on screen at
the first column's time).

Aims: u_bar under 50 ms; states or modes under 300 ms; a new (fixed) shift under 2 s; a Mach step of 0.01 under 5 s.
Measured 2026-12-17, 129x51, NACA 64A010 M 0.75 alpha 1, far field layer, quiet 2-core machine (on screen / complete):
u_bar 17.8 / 17.8 ms; states, fixed shift 82.8 ms / 1.68 s (root locus); states, tuned, seen before 74.6 / 74.6 ms;
modes, spectrum cached 127 ms / 2.49 s; new shift, 121 states 1.46 / 6.22 s; Mach + 0.01, fixed shift 2.01 / 9.18 s;
Mach - 0.01, tuned shift 2.00 / 7.60 s (its re-tuned flutter point at 5.95 s).
"""
from __future__ import annotations

import argparse
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default="129x51")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    from eigenfoil.core.eigenmodes import blas_threads
    from eigenfoil.core.grid import parse_grid
    from eigenfoil.explorer.analysis import Analysis, CaseSpec
    from eigenfoil.explorer.app import Explorer

    def timed(set_value, shown):
        """(seconds until on screen, seconds until complete) of one change."""
        t = time.perf_counter()
        set_value()
        while not shown():
            time.sleep(0.002)
        t_screen = time.perf_counter() - t
        ex.wait_idle(600)
        return t_screen, time.perf_counter() - t

    def row(name, pairs, aim):
        s = [1e3 * p[0] for p in pairs]
        c = [1e3 * p[1] for p in pairs]
        print(f"{name:>28} {statistics.median(s):>12.1f} {statistics.median(c):>12.1f}   aim {aim}")

    with blas_threads(1):
        t0 = time.perf_counter()
        an = Analysis(CaseSpec("naca64a010", 0.75, 1.0, parse_grid(args.grid)))
        ex = Explorer(analysis=an, port=8765, animate=False)
        try:
            ex.wait_idle(900)
            print(f"case {an.spec.describe()}: {an.ops.size} unknowns; analysis and tuned model "
                  f"{time.perf_counter() - t0:.1f} s (steady {an.timings['steady']:.2f}, linearise "
                  f"{an.timings['linearise']:.2f}, {len(an.omega_direct)} direct solves {an.timings['direct']:.2f})")
            print(f"{'change':>28} {'on screen ms':>12} {'complete ms':>12}   (median of {args.repeat})")
            pairs = []
            for i in range(20 * args.repeat):
                u = round(2.0 + 0.37 * i % 20, 2)
                u = u if u != ex.ubar_in.value else round(u + 0.01, 2)
                pairs.append(timed(lambda: setattr(ex.ubar_in, "value", u), lambda: True))
            row("u_bar", pairs, "< 50 ms")
            # states: back to a number seen before (cached tuned model), or a new one whose model at the tuned shift is
            # the leading part of the prefetched one (the tuned one then follows in the background)
            ex.shift_mode_in.value = "fixed: the sliders"
            ex.wait_idle(900)
            pairs = []
            for r in range(args.repeat):
                k = 60 + 10 * r
                n0 = ex.model_updates
                pairs.append(timed(lambda: setattr(ex.states_in, "value", k), lambda: ex.model_updates > n0))
            row("states (fixed shift)", pairs, "< 300 ms")
            ex.shift_mode_in.value = "auto: tuned to the flutter frequency"
            ex.wait_idle(900)
            pairs = []
            for r in range(args.repeat):
                k = 121 if r % 2 else 80
                ex.states_in.value = k
                ex.wait_idle(900)
                n0 = ex.model_updates
                pairs.append(timed(lambda: setattr(ex.states_in, "value", 201 - k), lambda: ex.model_updates > n0))
            row("states (tuned, seen before)", pairs, "< 300 ms")
            ex.far_field_in.value = "local"  # the eigenmodes of the local far field (the layer's crowd the origin)
            ex.wait_idle(900)
            ex.method_in.value = "Eigenmodes + static corrections"
            ex.modes_in.value = 60
            ex.wait_idle(900)
            pairs = []
            for r in range(args.repeat):
                n0 = ex.model_updates
                m = 40 + 5 * r
                pairs.append(timed(lambda: setattr(ex.modes_in, "value", m), lambda: ex.model_updates > n0))
            row("modes (spectrum cached)", pairs, "< 300 ms")
            ex.method_in.value = "Arnoldi-Ritz"
            ex.far_field_in.value = "layer"
            ex.wait_idle(900)
            ex.states_in.value = 121
            ex.wait_idle(900)
            pairs = []
            for r in range(args.repeat):
                n0 = ex.model_updates
                v = round(0.55 + 0.05 * r, 2)
                pairs.append(timed(lambda: setattr(ex.shift_re_in, "value", v), lambda: ex.model_updates > n0))
            row(f"new shift ({ex.view.n_states} states)", pairs, "< 2 s")
            pairs = []
            for r in range(args.repeat):
                an0 = ex.analysis
                m = round(0.75 + 0.01 * (r + 1), 3)
                pairs.append(timed(lambda: setattr(ex.mach_in, "value", m),
                                   lambda: ex.analysis is not an0 and ex.view is not None))
            row("Mach + 0.01 (fixed shift)", pairs, "< 5 s")
            ex.shift_mode_in.value = "auto: tuned to the flutter frequency"
            ex.wait_idle(900)
            pairs, tuned = [], []
            for r in range(args.repeat):
                an0 = ex.analysis
                m = round(ex.analysis.spec.mach - 0.01, 3)
                t = time.perf_counter()
                pairs.append(timed(lambda: setattr(ex.mach_in, "value", m),
                                   lambda: ex.analysis is not an0 and ex.view is not None))
                tuned.append((ex.last_tuned_at - t, pairs[-1][1]))
            row("Mach - 0.01 (tuned shift)", pairs, "< 5 s")
            row("  its tuned flutter point", tuned, "(one pass from the previous case's shift)")
        finally:
            ex.stop()


if __name__ == "__main__":
    main()
