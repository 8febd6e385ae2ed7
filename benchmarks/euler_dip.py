"""The transonic dip against the Euler equations: the full potential's three shock models beside the unsteady Euler
reference (core.references.euler_unsteady), NACA 64A010 with its sharp trailing edge, on the same O-grid.

    OMP_NUM_THREADS=1 python3 benchmarks/euler_dip.py response   [--mach 0.5,0.75,0.8,0.85,0.875] [--alpha 0,1]
    OMP_NUM_THREADS=1 python3 benchmarks/euler_dip.py boundary   [--mach ...] [--alpha 0,1]
    OMP_NUM_THREADS=1 python3 benchmarks/euler_dip.py grids      [--mach 0.85] [--alpha 1] [--grids 129x51,257x101]
    OMP_NUM_THREADS=1 python3 benchmarks/euler_dip.py cost       [--mach 0.8] [--alpha 1]

The full potential solves on --grid (R 10, its default far field); the Euler reference on its own grid with the
same nodes around and wall spacing and its outward spacing continued to --euler-radius (default 60) chords, since
its characteristic far field reflects (docs/validation.md).

response: c_l and c_m for pitch about c/4 and for plunge at --omega (omega_bar), every method; printed per case and
model, the largest |y - y_euler| over the band relative to the band's largest |y_euler| (per motion and output)
and the largest phase difference (degrees, where |y_euler| is at least a tenth of its largest).
boundary: the Isogai case A flutter point (V-g from the direct response of each method: speed index and
omega/omega_alpha) at each Mach number; grids: one such point on each grid (is the reference converged?); cost:
the linearised Euler response per frequency beside the full potential's (the default model, layer) and one Euler
V-g flutter point, in one run.

Every case is kept in a JSON file of benchmarks/results (--out, one per table), with the commands that made it;
a rerun skips the cases already there, so a long table can be built in pieces.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from eigenfoil.core.aeroelastic import vg_from_direct  # noqa: E402
from eigenfoil.core.conventions import SHOCK_MODELS  # noqa: E402
from eigenfoil.core.geometry import load_airfoil  # noqa: E402
from eigenfoil.core.grid import make_ogrid, parse_grid  # noqa: E402
from eigenfoil.core.references import euler_unsteady as eu  # noqa: E402
from eigenfoil.core.steady import ConvergenceError, solve_steady  # noqa: E402
from eigenfoil.core.typical_section import PRESETS  # noqa: E402
from eigenfoil.core.unsteady import frequency_response, linearise  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
AIRFOIL = "naca64a010"
SECTION = PRESETS["isogai-a"]
VG_OMEGA = np.geomspace(0.02, 2.0, 48)  # the full potential's V-g samples (eigenfoil flutter --method vg)
METHODS = (*SHOCK_MODELS, "euler")


def _store(path: Path, command: str) -> dict:
    """The results file's data (a new one if there is none), with ``command`` added to the commands that made it."""
    data = json.loads(path.read_text()) if path.exists() else {}
    commands = data.setdefault("commands", [])
    for c in (data.pop("command", None), command):
        if c and c not in commands:
            commands.append(c)
    data.setdefault("cases", {})
    return data


def _save(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".part")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(path)


def _pairs(z) -> list:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(z)]


def _complex(pairs) -> np.ndarray:
    return np.array([complex(a, b) for a, b in pairs])


def _grid(spec: str):
    ni, nj = parse_grid(spec)
    return make_ogrid(load_airfoil(AIRFOIL), ni, nj)


def _euler_grid(g, radius: float):
    """The Euler reference's grid for the full potential's grid ``g``: its nodes around and wall spacing, to
    ``radius`` chords (core.references.euler_unsteady.reference_shape)."""
    nj, h0 = eu.reference_shape(g.shape[1], g.radius, radius)
    return make_ogrid(load_airfoil(AIRFOIL), g.shape[0], nj, radius, wall_spacing=h0)


def potential_response(g, mach, alpha, model, omega, axis=0.25):
    """{motion: (cl, cm)} of the full potential with shock model ``model`` (None if its steady flow fails)."""
    try:
        flow = solve_steady(g, mach, alpha, shock_model=model)
    except ConvergenceError as exc:
        return None, f"no convergence ({exc.residual:.2g})"
    fr = frequency_response(linearise(flow, axis), omega)
    return {m: (fr[m].cl, fr[m].cm) for m in ("plunge", "pitch")}, f"c_l {flow.cl:.4f}"


def euler_response(g, mach, alpha, omega, axis=0.25):
    """{motion: (cl, cm)} of the linearised Euler reference on the grid ``g`` and its steady c_l."""
    flow = eu.steady_euler(g.x, g.y, mach, alpha)
    r = eu.LinearisedEuler(flow, axis).response(omega)
    return {m: (r[m].cl, r[m].cm) for m in ("plunge", "pitch")}, f"c_l {flow.cl:.4f} (residual {flow.residual:.1e})"


def compare(y, ref) -> dict:
    """Largest |y - ref| over the band / largest |ref|, and the largest phase difference in degrees where |ref| is
    at least a tenth of its largest, per motion and output."""
    out = {}
    for m in ("plunge", "pitch"):
        for k, name in enumerate(("cl", "cm")):
            a, b = _complex(y[m][k]), _complex(ref[m][k])
            big = np.max(np.abs(b))
            keep = np.abs(b) >= 0.1 * big
            out[f"{m} {name}"] = (float(np.max(np.abs(a - b)) / big),
                                  float(np.max(np.abs(np.degrees(np.angle(a[keep] / b[keep]))))))
    return out


def table_response(args) -> None:
    path = Path(args.out or RESULTS / "euler_response.json")
    data = _store(path, "python3 benchmarks/euler_dip.py " + " ".join(sys.argv[1:]))
    omega = np.array([float(v) for v in args.omega.split(",")])
    data["omega"] = omega.tolist()
    g = _grid(args.grid)
    ge = _euler_grid(g, args.euler_radius)
    data["euler_grid"] = [*ge.shape, ge.radius]
    for alpha in args.alpha:
        for mach in args.mach:
            key = f"M{mach:g} a{alpha:g} {args.grid}"
            case = data["cases"].setdefault(key, {})
            for method in METHODS:
                if method in case:
                    continue
                t0 = time.perf_counter()
                if method == "euler":
                    y, note = euler_response(ge, mach, alpha, omega)
                else:
                    y, note = potential_response(g, mach, alpha, method, omega)
                case[method] = {"note": note, "seconds": time.perf_counter() - t0,
                                "y": None if y is None else {m: [_pairs(y[m][0]), _pairs(y[m][1])] for m in y}}
                print(f"  {key} {method}: {note} ({time.perf_counter() - t0:.0f} s)", flush=True)
                _save(path, data)
    print_response(data)


def print_response(data: dict) -> None:
    """The response table of a results file: per case and model, error (% of the band's largest) / phase (deg)."""
    cols = ("plunge cl", "plunge cm", "pitch cl", "pitch cm")
    print(f"\nomega_bar {', '.join(f'{w:g}' for w in data['omega'])}; error = max |y - y_euler| / max |y_euler| "
          "(%), phase = max phase difference (deg)")
    print(f"{'case':<22} {'model':<11} " + " ".join(f"{c:>15}" for c in cols) + f" {'worst':>7}")
    for key, case in data["cases"].items():
        ref = case.get("euler", {}).get("y")
        for method in SHOCK_MODELS:
            c = case.get(method)
            if c is None or ref is None:
                continue
            if c["y"] is None:
                print(f"{key:<22} {method:<11} {c['note']}")
                continue
            e = compare(c["y"], ref)
            worst = max(v[0] for v in e.values())
            print(f"{key:<22} {method:<11} " + " ".join(f"{100 * e[k][0]:7.1f}%/{e[k][1]:5.1f}" for k in cols)
                  + f" {100 * worst:6.1f}%")


def flutter_point(g, mach, alpha, method):
    """(speed index, omega/omega_alpha, seconds) of Isogai case A by V-g of ``method``'s direct response."""
    t0 = time.perf_counter()
    if method == "euler":
        flow = eu.steady_euler(g.x, g.y, mach, alpha)
        vg = eu.vg_flutter(eu.LinearisedEuler(flow, SECTION.elastic_axis), SECTION)
    else:
        try:
            flow = solve_steady(g, mach, alpha, shock_model=method)
        except ConvergenceError:
            return None, None, time.perf_counter() - t0
        vg = vg_from_direct(linearise(flow, SECTION.elastic_axis), SECTION, VG_OMEGA)
    found = vg.found
    return (float(vg.speed_index) if found else None, float(vg.frequency_ratio) if found else None,
            time.perf_counter() - t0)


def table_boundary(args, grids=None) -> None:
    name = "euler_grids.json" if grids else "euler_boundary.json"
    path = Path(args.out or RESULTS / name)
    data = _store(path, "python3 benchmarks/euler_dip.py " + " ".join(sys.argv[1:]))
    for spec in grids or [args.grid]:
        g = _grid(spec)
        ge = _euler_grid(g, args.euler_radius)
        data.setdefault("euler_grids", {})[spec] = [*ge.shape, ge.radius]
        for alpha in args.alpha:
            for mach in args.mach:
                key = f"M{mach:g} a{alpha:g} {spec}"
                case = data["cases"].setdefault(key, {})
                for method in args.methods:
                    if method in case:
                        continue
                    si, fr, sec = flutter_point(ge if method == "euler" else g, mach, alpha, method)
                    case[method] = {"speed_index": si, "frequency_ratio": fr, "seconds": sec}
                    print(f"  {key} {method}: speed index {si}, omega/omega_alpha {fr} ({sec:.0f} s)", flush=True)
                    _save(path, data)
    print_boundary(data)


def print_boundary(data: dict) -> None:
    """The flutter table of a results file: speed index (and omega/omega_alpha) per method, the difference to
    Euler's in %."""
    print(f"\n{'case':<22} " + " ".join(f"{m:>22}" for m in METHODS))
    for key, case in data["cases"].items():
        ref = (case.get("euler") or {}).get("speed_index")
        cells = []
        for m in METHODS:
            c = case.get(m)
            if c is None or c["speed_index"] is None:
                cells.append(f"{'-' if c is None else 'none':>22}")
                continue
            d = "" if ref is None or m == "euler" else f" {100 * (c['speed_index'] / ref - 1):+5.1f}%"
            cells.append(f"{c['speed_index']:.4f} ({c['frequency_ratio']:.3f}){d}".rjust(22))
        print(f"{key:<22} " + " ".join(cells))


def table_cost(args) -> None:
    """Side by side in one run: seconds per frequency of the linearised Euler response and of the full potential's
    direct response (default model and far field), and one Euler V-g flutter point."""
    g = _grid(args.grid)
    mach, alpha = args.mach[0], args.alpha[0]
    omega = np.array([0.1, 0.5, 1.0])
    flow = solve_steady(g, mach, alpha)
    ops = linearise(flow, 0.25)
    t0 = time.perf_counter()
    frequency_response(ops, omega)
    fp = (time.perf_counter() - t0) / omega.size
    ge = _euler_grid(g, args.euler_radius)
    t0 = time.perf_counter()
    ef = eu.steady_euler(ge.x, ge.y, mach, alpha)
    t_steady = time.perf_counter() - t0
    t0 = time.perf_counter()
    lin = eu.LinearisedEuler(ef, 0.25)
    t_lin = time.perf_counter() - t0
    t0 = time.perf_counter()
    lin.response(omega)
    e = (time.perf_counter() - t0) / omega.size
    t0 = time.perf_counter()
    flutter_point(ge, mach, alpha, "euler")
    t_vg = time.perf_counter() - t0
    print(f"NACA 64A010 M {mach:g} alpha {alpha:g} {args.grid}, both motions per frequency:")
    print(f"  full potential ({flow.flow.shock_model}, {ops.far_field}) {fp:.3f} s per frequency ({ops.size} unknowns)")
    print(f"  linearised Euler {e:.3f} s per frequency ({lin.n} unknowns): {e / fp:.1f} x; steady Euler "
          f"{t_steady:.1f} s, its linearisation {t_lin:.1f} s")
    print(f"  one Euler V-g flutter point (steady, linearisation, {eu.VG_SAMPLES[2]} samples and the refinement): "
          f"{t_vg:.0f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("table", choices=("response", "boundary", "grids", "cost"))
    ap.add_argument("--mach", default=None, help="comma list")
    ap.add_argument("--alpha", default="0,1", help="comma list, degrees")
    ap.add_argument("--grid", default="129x51")
    ap.add_argument("--grids", default="129x51,257x101")
    ap.add_argument("--omega", default="0.05,0.1,0.2,0.4,0.7,1.0")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--euler-radius", type=float, default=eu.REFERENCE_RADIUS,
                    help="outer radius of the Euler reference's grid (chords; default REFERENCE_RADIUS)")
    ap.add_argument("--out", default=None, help="results file (default benchmarks/results/euler_TABLE.json)")
    ap.add_argument("--show", action="store_true", help="print the table of the results file, compute nothing")
    args = ap.parse_args()
    default_mach = {"response": "0.5,0.75,0.8,0.85,0.875", "boundary": "0.5,0.6,0.7,0.75,0.8,0.825,0.85,0.875,0.9",
                    "grids": "0.85", "cost": "0.8"}[args.table]
    args.mach = [float(v) for v in (args.mach or default_mach).split(",")]
    args.alpha = [float(v) for v in args.alpha.split(",")]
    args.methods = args.methods.split(",")
    if args.show:
        path = Path(args.out or RESULTS / f"euler_{args.table}.json")
        data = json.loads(path.read_text())
        (print_response if args.table == "response" else print_boundary)(data)
        return
    if args.table == "response":
        table_response(args)
    elif args.table == "boundary":
        table_boundary(args)
    elif args.table == "grids":
        table_boundary(args, grids=args.grids.split(","))
    else:
        table_cost(args)


if __name__ == "__main__":
    main()
