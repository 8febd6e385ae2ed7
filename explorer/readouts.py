"""The explorer's readouts of the model on screen: the numbers (``Explorer.readouts``, which the tests compare with
the command line's JSON) and the markdown of the Flutter folder. Units: docs/conventions.md."""
from __future__ import annotations

import math

import numpy as np

from .analysis import METHODS, NEAR_FLUTTER, OMEGA_MAX, Analysis, ModelView

__all__ = ["readouts", "model_errors", "NEAR_FLUTTER"]


def model_errors(an: Analysis, view: ModelView, omega_f: float) -> dict:
    """The model's error against the direct solves (ModelView.errors: the largest over c_l and c_m, plunge and pitch,
    of |model - direct| / max over the band of |direct|), near the flutter frequency ``omega_f`` (the solves within
    NEAR_FLUTTER of it; NaN if none or no flutter frequency) and over the band 0 <= omega_bar <= OMEGA_MAX, with the
    omega_bar of the band's largest error. NaN while the direct response is computed."""
    w = np.asarray(an.omega_direct, float)
    e = np.asarray(view.error, float)
    out = {"error_band": math.nan, "error_band_at": math.nan, "error_near_flutter": math.nan,
           "near_flutter_omega": float(omega_f), "near_flutter_solves": []}
    if an.y_direct is None or not np.isfinite(e).any():
        return out
    k = int(np.nanargmax(e))
    out.update(error_band=float(e[k]), error_band_at=float(w[k]))
    if math.isfinite(omega_f):
        near = np.abs(w - omega_f) <= NEAR_FLUTTER + 1e-12
        if near.any():
            out.update(error_near_flutter=float(np.max(e[near])), near_flutter_solves=[float(x) for x in w[near]])
    return out


def _error_line(r: dict, computing: bool) -> str:
    """The readout of the model's errors against the direct solves (model_errors), the band named."""
    band = f"0 <= omega_bar <= {OMEGA_MAX:g}"
    if computing:
        return f"**Error vs direct solves**: computing (near the flutter frequency and over the band {band})"
    wf = r["near_flutter_omega"]
    if not math.isfinite(wf):
        near = "near flutter: n/a (no flutter frequency)"
    elif not r["near_flutter_solves"]:
        near = f"near flutter (omega_bar {wf:.3g}): n/a (outside the band)"
    else:
        solves = ", ".join(f"{x:g}" for x in r["near_flutter_solves"])
        near = (f"near flutter (omega_bar_f = {wf:.3g} of the {r.get('near_flutter_from', 'root locus')}; the "
                f"solves at omega_bar {solves}): "
                f"**{_fmt(r['error_near_flutter'], '.2e')}**")
    return (f"**Error vs direct solves** (relative to each coefficient's largest value): {near}; over the band "
            f"{band}: {_fmt(r['error_band'], '.2e')}, largest at omega_bar {_fmt(r['error_band_at'], '.3g')}")


def _fmt(v, spec=".4g") -> str:
    """A number for the readouts ('n/a' when missing or not finite)."""
    try:
        return "n/a" if v is None or not math.isfinite(float(v)) else format(float(v), spec)
    except (TypeError, ValueError):
        return str(v)


def readouts(an: Analysis, view: ModelView, u: float, st: dict) -> tuple[dict, str]:
    """(numbers, markdown) of the case and model on screen at reduced velocity ``u``; ``st``: the selected branch
    there (analysis.branch_state, or {} before the root locus)."""
    fl = view.flutter()
    sec = an.section
    r = {
        "case": an.spec.describe(), "method": METHODS[view.spec.method], "states": view.n_states,
        "shift": view.model.shift, "build_ms": 1e3 * view.seconds, "max_error": view.max_error,
        "locus_ready": fl["locus_ready"], "flutter_message": fl["message"],
        "flutter_u_bar": fl["reduced_velocity"], "flutter_speed_index": fl["speed_index"],
        "flutter_frequency_ratio": fl["frequency_ratio"], "flutter_omega_bar": fl["omega_bar"],
        "flutter_branch": fl["branch"],
        "vg_u_bar": fl["vg_reduced_velocity"], "vg_frequency_ratio": fl["vg_frequency_ratio"],
        "u_bar": u, "speed_index": u / math.sqrt(sec.mu), "branch": st.get("branch"),
        "branch_damping": st.get("damping", math.nan), "branch_frequency_ratio": st.get("frequency_ratio",
                                                                                         math.nan),
    }
    if view.spec.method == "eigen":
        r["modes"] = int(view.model.info["n_modes"])
        r["corrections"] = int(view.model.info["n_corrections"])
    s = view.model.shift
    r["shift_mode"] = "auto" if view.spec.tuned else "fixed"
    r["far_field"] = an.spec.far_field
    r["shock_model"] = an.spec.shock_model
    r["moment_axis"] = an.axis
    tuned = (" (tuned to the flutter frequency from " + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in
                                                                  view.shifts[:-1]) + ")") if view.spec.tuned \
        and len(view.shifts) > 1 else ""
    if view.provisional:
        tuned = " (the previous case's tuned shift, shown while the shift is tuned)"
    r["provisional"] = view.provisional
    wf = fl["omega_bar"] if math.isfinite(fl["omega_bar"]) else fl["vg_omega_bar"]
    r.update(model_errors(an, view, wf))
    r["near_flutter_from"] = "root locus" if math.isfinite(fl["omega_bar"]) else "V-g"
    lines = [
        f"**Case**: {an.spec.describe()}; c_l and c_m per unit motion, pitch and c_m about the elastic axis "
        f"x/c = {an.axis:g}",
        f"**Model**: {r['method']}, **{r['states']}** states, shift "
        f"{s.real:.4g}{s.imag:+.4g}j{tuned}, built in {r['build_ms']:.0f} ms",
        _error_line(r, an.y_direct is None),
        f"**Flutter** (root locus): u_bar = {_fmt(r['flutter_u_bar'], '.5f')}, "
        f"speed index {_fmt(r['flutter_speed_index'], '.5f')}, omega/omega_alpha "
        f"{_fmt(r['flutter_frequency_ratio'], '.5f')}, omega_bar "
        f"{_fmt(r['flutter_omega_bar'], '.5f')} ({r['flutter_message']})",
        f"V-g check: u_bar = {_fmt(r['vg_u_bar'], '.4f')}, omega/omega_alpha {_fmt(r['vg_frequency_ratio'], '.4f')}",
        f"**At u_bar = {u:.2f}** (speed index {r['speed_index']:.4f}), branch "
        f"{r['branch'] if r['branch'] is not None else '-'}: damping "
        f"{_fmt(r['branch_damping'], '.5f')}, omega/omega_alpha "
        f"{_fmt(r['branch_frequency_ratio'], '.5f')}",
    ]
    return r, "\n\n".join(lines)
