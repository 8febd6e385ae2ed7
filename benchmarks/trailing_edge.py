"""The entropy model's lift against the height of the cells at the trailing edge, measured (issue 16).

    python3 benchmarks/trailing_edge.py                    (NACA 0012, M 0.85, alpha 1, 129x51; about 1 min)
    python3 benchmarks/trailing_edge.py --mach 0.75 --alpha 2
    python3 benchmarks/trailing_edge.py --exact            (and benchmarks/clebsch.py's exact form; +2 min)
    python3 benchmarks/trailing_edge.py --euler            (and the Euler equations at two spacings; +4 min)

The O-grid's wall spacing h0 (core.grid.make_ogrid, default 0.25 / (nj - 1)) is the height of the wall cells, and so
of the two trailing-edge elements in which the entropy model's Kutta row asks for equal pressure P T^(gamma/(gamma-1))
(core.entropy.kutta_row). Changing h0 alone, at the same ni x nj, shows how much of the model's lift that row sets,
beside three rows and models that do not depend on it:

* "equal speed": the entropy model with the isentropic Kutta row (core.entropy.kutta_row without its P term, put in
  its place here, and its P derivatives out of the Newton matrix);
* the vorticity model (``--shock-model vorticity``, core.entropy): u = f grad Phi, whose pressure is the isentropic one
  of |grad Phi|, so that its equal-pressure row is an equal-speed row and the wake carries no pressure jump;
* "exact form" (--exact): the same velocity in benchmarks/clebsch.py, where it was first tried (its flux term and the
  Mach number of its transport and switch differ in detail);
* the Euler equations (--euler, core.references.euler) at the largest and the default spacing (smaller ones need a
  lower CFL number than its default).

Why the row depends on the cells' shape: the potential's velocity is continuous across the wake, so with different
total pressures P_u != P_l on the two sides equal pressure can only hold at a point, and the row takes it at the two
elements' centroids, where the velocity is that of the corner flow at the edge (nearly finite at NACA 0012's edge
angle, and varying with the direction from the edge). Where the centroids lie relative to the edge, i.e. the cells'
length along the wall over their height, sets how far the circulation moves. The Euler equations have no such
choice: their slip line leaves the edge with the low-total-pressure stream at rest and the pressure continuous,
which an irrotational flow cannot do.

Printed per h0: the upper trailing-edge element's length along the wall over its height, the entropy model's c_l and
shocks, the equal-speed row's c_l, the vorticity model's c_l and shocks, the exact form's (--exact); then the range of
each over the spacings.

Measured 2026-12-24 (129x51, R 10; h0 0.02, 0.01, 0.005 (the default), 0.0025, 0.00125; c_l):

    NACA 0012          entropy model                            equal speed    vorticity      Euler (h0 0.02, 0.005)
    M 0.85, alpha 1    0.3217 0.4248 0.4960 0.5396 0.5657 (76 %)  0.6147-0.6312  0.3754-0.4082  0.3798, 0.3875
    M 0.8, alpha 1.25  0.2488 0.3076 0.3581 0.3949 0.4191 (68 %)  0.5117-0.5157  0.3154-0.3407  -, 0.3587
    M 0.75, alpha 2    0.3732 0.4082 0.4370 0.4576 0.4705 (26 %)  0.5135-0.5157  0.4073-0.4216  0.4279, 0.4377

(in brackets: how far apart the largest and the smallest are; the exact form: M 0.85 0.4314-0.4434, M 0.75
0.4125-0.4250). From h0 0.005 to 0.02 the Euler solution loses 2 % of its lift, the entropy model 35 % and 15 %
(M 0.85, M 0.75), the vorticity model gains 4.5 % and 1.9 %. Over all five spacings the equal-speed row moves by
2.7 % (M 0.85) and under 1 %, the vorticity model (its shock factors per edge, since 2026-12-24; at M 0.85 and h0
0.01 Newton's method stalls at 3e-8) by 8.4 %, 7.7 % and 3.5 %, the exact form by 3 %, the entropy model
by 26-76 %: its agreement with Euler at M 0.8 and M 0.75 holds at the default spacing only. At M 0.75 it goes on to
0.4779, 0.4816, 0.4831 at h0 0.000625, 0.0003125, 0.00015625 (the cells then longer than tall: their length along
the wall, set by ni, takes over). Refining both directions together keeps the shape: 257x101 moves the entropy
model's c_l by -0.5 % (M 0.85), +3.9 % (M 0.8), +1.3 % (M 0.75); 257x51 (cells half as long) by -17 % and -7.5 %
(M 0.85, M 0.75; Euler -2.5 %, -1.3 %), 129x101 (half as tall) by +10 % and +5.5 % (Euler +0.3 %, +0.2 %).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.sparse as sp
from eigenfoil.core import full_potential as fp
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid, parse_grid
from timing import add_case_arguments, cold_start, euler_shocks, shock_list  # benchmarks/timing.py, beside this script

_KUTTA_ROW, _ENTROPY_BLOCKS = fp.kutta_row, fp.entropy_blocks


def equal_speed_row(temp_u, temp_l, ptot_u, ptot_l, gamma, c):
    """core.entropy.kutta_row without its total-pressure term: (ln T_l - ln T_u) / c, equal speed."""
    return np.log(temp_l / temp_u) / c


def equal_speed_blocks(disc, st, flow):
    """core.full_potential.entropy_blocks with the Kutta row's P derivatives zero (the row has no P term)."""
    R_P, T_U, T_P = _ENTROPY_BLOCKS(disc, st, flow)
    keep = np.ones(disc.n + 1)
    keep[disc.n] = 0.0
    return sp.diags(keep) @ R_P, T_U, T_P


def use(row: str) -> None:
    """Put the model's Kutta row ("pressure", core's) or the equal-speed row in place."""
    fp.kutta_row, fp.entropy_blocks = ((_KUTTA_ROW, _ENTROPY_BLOCKS) if row == "pressure"
                                       else (equal_speed_row, equal_speed_blocks))


def te_aspect(grid) -> float:
    """Length along the wall over height of the upper trailing-edge element (i = 0, j = 0)."""
    x, y = grid.x, grid.y
    along = np.hypot(x[1, 0] - x[0, 0], y[1, 0] - y[0, 0])
    height = np.hypot(x[0, 1] - x[0, 0], y[0, 1] - y[0, 0])
    return float(along / height)


def exact_form(base) -> tuple[float, list]:
    """c_l and shocks of benchmarks/clebsch.py's exact form (s_c 0.5, 1) from the entropy model's flow ``base``."""
    from clebsch import Exact  # noqa: PLC0415 (a sibling benchmark, needed only with --exact)

    model = Exact(base.disc, base.flow, 3e-3)
    P = np.real(fp.element_state(base.disc, np.array(base.U), base.flow).ptot)
    X = np.concatenate([np.array(base.U), P, np.zeros(base.disc.ne)])
    for s in (0.5, 1.0):
        model.s = s
        X, res, _ = model.newton(X)
    sl = model.loads(X)
    return sl.cl, shock_list(sl)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_case_arguments(ap)
    ap.add_argument("--spacings", default="0.02,0.01,0.005,0.0025,0.00125",
                    help="wall spacings h0 in chords, halving (default 0.02 .. 0.00125; 0.005 is 129x51's default)")
    ap.add_argument("--exact", action="store_true", help="also the exact form of benchmarks/clebsch.py")
    ap.add_argument("--euler", action="store_true", help="also the Euler equations at the largest and smallest h0")
    args = ap.parse_args(argv)
    ni, nj = parse_grid(args.grid)
    spacings = sorted(float(v) for v in args.spacings.split(","))[::-1]
    airfoil = load_airfoil(args.airfoil)
    t0 = time.perf_counter()
    print(f"{args.airfoil}, M {args.mach:g}, alpha {args.alpha:g}, {args.grid}, R 10: c_l (shocks) against the wall "
          f"spacing h0")
    head = f"  {'h0':>8} {'TE cell':>8}  {'entropy model':<30} {'equal speed':<12} {'vorticity model':<30}"
    print(head + (f" {'exact form':<30}" if args.exact else ""))
    ent, eq, vo, ex = [], [], [], []
    for h0 in spacings:
        grid = make_ogrid(airfoil, ni, nj, 10.0, wall_spacing=h0)
        use("pressure")
        s, a = cold_start(grid, args.mach, args.alpha, "entropy")
        use("speed")
        s2, b = cold_start(grid, args.mach, args.alpha, "entropy")
        use("pressure")
        v, c = cold_start(grid, args.mach, args.alpha, "vorticity")
        for values, flow in ((ent, s), (eq, s2), (vo, v)):
            values.append(flow.cl if flow else np.nan)
        line = f"  {h0:8.5f} {te_aspect(grid):8.2f}  {a:<30} {(b.split()[0]):<12} {c:<30}"
        if args.exact and s is not None:
            cl, sh = exact_form(s)
            ex.append(cl)
            line += f" {cl:.4f} {sh}"
        print(line + f"  ({time.perf_counter() - t0:.0f} s)", flush=True)
    for name, v in (("entropy model", ent), ("equal speed", eq), ("vorticity model", vo)) + (
            (("exact form", ex),) if args.exact else ()):
        v = np.array(v)
        print(f"  {name}: c_l {np.nanmin(v):.4f} .. {np.nanmax(v):.4f} over h0 {spacings[0]:g} .. {spacings[-1]:g} "
              f"({100 * (np.nanmax(v) / np.nanmin(v) - 1):.1f} % apart)")
    if args.euler:
        from eigenfoil.core.references.euler import solve_euler  # noqa: PLC0415

        for h0 in (spacings[0], 0.25 / (nj - 1)):  # the largest and the default (smaller ones need a lower CFL)
            g = make_ogrid(airfoil, ni, nj, 10.0, wall_spacing=h0)
            try:
                e = solve_euler(g.x, g.y, args.mach, args.alpha)
            except FloatingPointError as err:
                print(f"  Euler, h0 {h0:g}: {err}")
                continue
            sh = euler_shocks(e)
            print(f"  Euler, h0 {h0:g}: c_l {e.cl:.4f}, shocks {sh} ({e.drop:.1f} orders; "
                  f"{time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
