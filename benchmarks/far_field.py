"""Far-field benchmarks (issue 14): how much the outer boundary moves the unsteady response and the flutter point.

    OPENBLAS_NUM_THREADS=1 python benchmarks/far_field.py response|flutter|thin|timing|all [--json FILE]

(``benchmarks/flutter.py radius`` runs ``all``.) Every case is computed on the default grid (129 x 51, R = 10) and on
the reference: that grid continued by circular rings to R = 40 (``extended``: the same nodes inside R = 10, rings
0.5 chords apart beyond it, on the continuations of its radial lines, which meet the outer circle radially; the
grid motion blended out by r = 6 on both), so that the two differ only in where the domain ends. Both far fields
("layer": core.absorbing_layer beyond the outer circle; "local": the one-way condition on it) are run on both; the
reference is the layer at R = 40. (Rings of the grid's own last spacing, 1 chord, do not carry the upstream waves
of omega_bar > 1 at M >= 0.7, 1.35 chords long at M 0.7 and omega_bar 2: such a reference was itself off by up to 1 %
there, while the layer's cells are 0.5 chords.)

response: c_l and c_m of pitch about c/4 and plunge for 0.05 <= omega_bar <= 2 (24 frequencies), for NACA
    0006-closed at M 0.5 and 0.7 (alpha 0) and NACA 64A010 at M 0.79 (alpha 0 and 1). Errors, the largest over the
    band: | |c_l| - |c_l,ref| | / |c_l,ref|, the phase of c_l / c_l,ref (degrees), | |c_m| - |c_m,ref| | over the
    band's largest |c_m,ref|, and the phase of c_m where |c_m,ref| is at least a fifth of the band's largest.
flutter: Isogai case A (the tuned-shift Arnoldi-Ritz model of the flutter commands) at M 0.5, 0.7, 0.75 and 0.8 for
    NACA 64A010 (alpha 1) and NACA 0002-closed (alpha 0): speed index and frequency ratio.
thin: the zero-thickness limit on the default grid with the layer: the Isogai A speed index of NACA 0004, 0002 and
    0001 (closed edges) at M 0.5, 0.7, 0.8, extrapolated to zero thickness (the quadratic through the three), against
    the compressible flat plate (core.references.flat_plate_flutter); and the pitch and plunge response at M 0.5
    extrapolated the same way against the published Possio table (core.references.possio_m05; omega_bar
    0.1 to 1.6, its k = 1 row being off).
timing: the direct solve of (7) per frequency (LU and both motions' solves), 129 x 51, NACA 0012 at M 0.5 and 0.8,
    the layer against the local far field interleaved in one run: medians of 5 at omega_bar = 0, 0.5, ..., 2.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
from eigenfoil.core.airfoil_rom import DEFAULT_STATES
from eigenfoil.core.conventions import FAR_FIELDS, MOTIONS
from eigenfoil.core.eigenmodes import blas_threads
from eigenfoil.core.flutter_case import default_u_bar, flutter_rom, resolve_section
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import OGrid, make_ogrid
from eigenfoil.core.references import possio_m05
from eigenfoil.core.references.flat_plate_flutter import flat_plate_flutter
from eigenfoil.core.steady import solve_steady
from eigenfoil.core.unsteady import frequency_response, linearise

OMEGA = np.concatenate([np.geomspace(0.05, 0.3, 7), np.linspace(0.4, 2.0, 17)])
R_REF = 40.0
RING_SPACING = 0.5  # chords, of the extension (the layer's radial cells)
BLEND_OUTER = 6.0  # the default grid's (0.6 R), kept on the extended grid
RESPONSE_CASES = [("naca0006-closed", 0.5, 0.0), ("naca0006-closed", 0.7, 0.0), ("naca64a010", 0.79, 0.0),
                  ("naca64a010", 0.79, 1.0)]
FLUTTER_CASES = [("naca64a010", 1.0), ("naca0002-closed", 0.0)]
FLUTTER_MACHS = (0.5, 0.7, 0.75, 0.8)
THIN_FOILS = (("naca0004-closed", 0.04), ("naca0002-closed", 0.02), ("naca0001-closed", 0.01))
THIN_MACHS = (0.5, 0.7, 0.8)
RUNS = [(ff, where) for where in ("default", "extended") for ff in FAR_FIELDS]


def extended(grid: OGrid, radius: float = R_REF, spacing: float = RING_SPACING) -> OGrid:
    """``grid`` continued by circular rings to ``radius``: the same nodes inside, rings ``spacing`` chords apart, the
    nodes on the rays from the outer circle's centre (x = 0.5) through its outer nodes."""
    rings = np.linspace(grid.radius, radius, int(np.ceil((radius - grid.radius) / spacing)) + 1)[1:]
    ang = np.arctan2(grid.y[:, -1], grid.x[:, -1] - 0.5)
    x = 0.5 + rings[None, :] * np.cos(ang)[:, None]
    y = rings[None, :] * np.sin(ang)[:, None]
    x[-1], y[-1] = x[0], y[0]
    return OGrid(np.concatenate([grid.x, x], 1), np.concatenate([grid.y, y], 1), grid.t, float(radius), grid.airfoil)


def operators(foil: str, mach: float, alpha: float, far_field: str, where: str, axis: float):
    """The linearised operators of one case on the default grid or its extension to R_REF."""
    g = make_ogrid(load_airfoil(foil))
    g = g if where == "default" else extended(g)
    return linearise(solve_steady(g, mach, alpha), axis, blend_outer=BLEND_OUTER, far_field=far_field)


def response(foil, mach, alpha, far_field, where) -> np.ndarray:
    """(motion in MOTIONS, load cl/cm, omega) complex, pitch about c/4."""
    r = frequency_response(operators(foil, mach, alpha, far_field, where, 0.25), OMEGA)
    return np.array([[r[m].cl, r[m].cm] for m in MOTIONS])


def errors(a, b) -> dict:
    """Largest errors of a against the reference b over the band, per motion: (|c_l|, phase c_l, |c_m|, phase c_m)."""
    out = {}
    for k, m in enumerate(MOTIONS):
        cla, clb, cma, cmb = a[k, 0], b[k, 0], a[k, 1], b[k, 1]
        big = np.abs(cmb) >= 0.2 * np.abs(cmb).max()
        out[m] = (float(np.max(np.abs(np.abs(cla) - np.abs(clb)) / np.abs(clb))),
                  float(np.max(np.abs(np.degrees(np.angle(cla / clb))))),
                  float(np.max(np.abs(np.abs(cma) - np.abs(cmb))) / np.abs(cmb).max()),
                  float(np.max(np.abs(np.degrees(np.angle(cma[big] / cmb[big]))))))
    return out


def run_response(results: dict) -> None:
    print(f"\nResponse, pitch about c/4 and plunge, {OMEGA[0]:g} <= omega_bar <= {OMEGA[-1]:g} ({OMEGA.size} "
          f"frequencies): default grid (R 10) against it extended to R {R_REF:g}; largest errors over the band "
          "(acceptance: 1 % and 1 degree)")
    print(f"  {'':<30}" + "".join(f"{m + ' |cl|':>13} {'ph':>6} {'|cm|':>7} {'ph':>6} " for m in MOTIONS))
    for foil, mach, alpha in RESPONSE_CASES:
        name = f"{foil} M {mach:g} alpha {alpha:g}"
        r = {run: response(foil, mach, alpha, *run) for run in RUNS}
        rows = {}
        for ff in FAR_FIELDS:
            e = errors(r[(ff, "default")], r[("layer", "extended")])
            rows[ff] = e
            print(f"  {name:<22} {ff:<7}" + "".join(f" {100 * v[0]:6.2f}% {v[1]:5.2f}d {100 * v[2]:6.2f}% "
                                                    f"{v[3]:5.2f}d " for v in e.values()), flush=True)
        e = errors(r[("local", "extended")], r[("layer", "extended")])
        print(f"  {'':<22} {'R40 loc':<7}" + "".join(f" {100 * v[0]:6.2f}% {v[1]:5.2f}d {100 * v[2]:6.2f}% "
                                                    f"{v[3]:5.2f}d " for v in e.values()), flush=True)
        results.setdefault("response", {})[name] = {**rows, "extended local vs layer": e}
    print("  (rows: the default grid with each far field; 'R40 loc': the two far fields on the extended grid)")


def flutter_point(foil, mach, alpha, far_field, where):
    sec = resolve_section("isogai-a")
    ops = operators(foil, mach, alpha, far_field, where, sec.elastic_axis)
    f = flutter_rom(ops, sec, DEFAULT_STATES, "auto", default_u_bar(sec))[2].flutter
    return None if f is None else (f.speed_index, f.frequency_ratio)


def run_flutter(results: dict) -> None:
    print(f"\nFlutter, Isogai case A, {DEFAULT_STATES}-state Arnoldi-Ritz model, tuned shift: speed index and "
          f"omega/omega_alpha on the default grid and extended to R {R_REF:g} (acceptance: 0.5 %)")
    print(f"  {'':<24}" + "".join(f"{ff + ' R10':>18} {ff + ' R40':>18} {'diff':>15}" for ff in FAR_FIELDS))
    for foil, alpha in FLUTTER_CASES:
        for mach in FLUTTER_MACHS:
            name = f"{foil} a{alpha:g} M {mach:g}"
            p = {run: flutter_point(foil, mach, alpha, *run) for run in RUNS}
            cells = []
            for ff in FAR_FIELDS:
                a, b = p[(ff, "default")], p[(ff, "extended")]
                if a is None or b is None:
                    cells.append(f"{'no flutter':>53}")
                    continue
                cells.append(f"{a[0]:9.4f} {a[1]:8.4f} {b[0]:9.4f} {b[1]:8.4f} "
                             f"{100 * (a[0] / b[0] - 1):+6.2f}% {100 * (a[1] / b[1] - 1):+6.2f}%")
            print(f"  {name:<24}" + " ".join(cells), flush=True)
            results.setdefault("flutter", {})[name] = {f"{ff} {w}": p[(ff, w)] for ff, w in RUNS}


def extrapolate(t, v):
    """The value at t = 0 of the quadratic through (t_k, v_k) (three points)."""
    return np.polyval(np.polyfit(np.asarray(t), np.asarray(v), 2), 0.0)


def run_thin(results: dict) -> None:
    sec = resolve_section("isogai-a")
    t = [th for _, th in THIN_FOILS]
    print(f"\nThin-airfoil limit, default grid with the layer: Isogai A speed index of "
          f"{', '.join(f for f, _ in THIN_FOILS)}, extrapolated to zero thickness (quadratic), against the "
          "compressible flat plate (acceptance: 1 %)")
    out = {}
    for mach in THIN_MACHS:
        si = []
        for foil, _ in THIN_FOILS:
            ops = operators(foil, mach, 0.0, "layer", "default", sec.elastic_axis)
            si.append(flutter_rom(ops, sec, DEFAULT_STATES, "auto", default_u_bar(sec))[2].flutter.speed_index)
        zero, ref = float(extrapolate(t, si)), flat_plate_flutter(mach).speed_index
        out[mach] = {"speed_index": si, "zero_thickness": zero, "flat_plate": ref}
        print(f"  M {mach:4.2f}: " + ", ".join(f"{v:.4f}" for v in si) + f" -> {zero:.4f}; flat plate {ref:.4f} "
              f"({100 * (zero / ref - 1):+.2f} %)", flush=True)
    table = possio_m05()
    keep = np.asarray(table["omega_bar"]) < 1.9  # the table's k = 1 row is off (docs/validation.md)
    w = np.asarray(table["omega_bar"])[keep]
    print("  Response at M 0.5 (pitch about c/4, plunge), extrapolated the same way, against the Possio table: "
          "largest | |c| - |c_ref| | / (the band's largest |c_ref|) per coefficient, and phase (degrees)")
    resp = []
    for foil, _ in THIN_FOILS:
        r = frequency_response(operators(foil, 0.5, 0.0, "layer", "default", 0.25), w)
        resp.append({(m, c): getattr(r[m], c) for m in MOTIONS for c in ("cl", "cm")})
    rows = {}
    symbol = {"plunge": "h", "pitch": "alpha"}
    for (m, c), ref in ((k, np.asarray(table[f"{k[1]}_{symbol[k[0]]}"])[keep]) for k in resp[0]):
        zero = np.array([extrapolate(t, [rr[(m, c)][i] for rr in resp]) for i in range(w.size)])
        mag = float(np.max(np.abs(np.abs(zero) - np.abs(ref))) / np.max(np.abs(ref)))
        ph = float(np.max(np.abs(np.degrees(np.angle(zero / ref)))[np.abs(ref) >= 0.2 * np.abs(ref).max()]))
        rows[f"{c}_{m}"] = (mag, ph)
        print(f"    {c} {m:<7} {100 * mag:6.2f} % {ph:6.2f} deg", flush=True)
    results["thin"] = {"flutter": out, "response_m05": rows, "omega_bar": w.tolist()}


def run_timing(results: dict) -> None:
    print("\nDirect solve per frequency (LU and both motions' solves), 129 x 51, NACA 0012: the layer against the "
          "local far field, interleaved, medians of 5 (acceptance: ratio <= 1.3)")
    out = {}
    for mach in (0.5, 0.8):
        flow = solve_steady(make_ogrid(load_airfoil("naca0012")), mach, 0.0)
        ops = {ff: linearise(flow, 0.25, far_field=ff) for ff in FAR_FIELDS}
        t = {ff: [] for ff in ops}
        for om in np.linspace(0.0, 2.0, 5):
            runs = {ff: [] for ff in ops}
            for _ in range(5):
                for ff, o in ops.items():
                    b = [o.rhs(m, om) for m in MOTIONS]
                    t0 = time.perf_counter()
                    F = o.factor(om)
                    for bb in b:
                        F.solve(bb)
                    runs[ff].append(time.perf_counter() - t0)
            for ff in ops:
                t[ff].append(statistics.median(runs[ff]))
        tl, tp = float(np.mean(t["local"])), float(np.mean(t["layer"]))
        out[mach] = {"local": tl, "layer": tp, "ratio": tp / tl}
        print(f"  M {mach}: N {ops['local'].size} local, {ops['layer'].size} layer (LU on "
              f"{ops['layer'].system.layer.aux0}); local {1e3 * tl:.1f} ms, layer {1e3 * tp:.1f} ms, ratio "
              f"{tp / tl:.2f} (per frequency: " + ", ".join(f"{b / a:.2f}" for a, b in zip(t["local"], t["layer"]))
              + ")", flush=True)
    results["timing"] = out


PARTS = {"response": run_response, "flutter": run_flutter, "thin": run_thin, "timing": run_timing}


def main(argv=None, what: str | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("what", nargs="?" if what else None, default=what, choices=(*PARTS, "all"))
    p.add_argument("--json", default=None, metavar="FILE", help="write the figures to FILE as JSON")
    args = p.parse_args(argv)
    results: dict = {}
    with blas_threads(1):
        for name, fn in PARTS.items():
            if args.what in (name, "all"):
                fn(results)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1, default=str)


if __name__ == "__main__":
    main()
