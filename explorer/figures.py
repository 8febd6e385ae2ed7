"""The explorer's plots as plotly figure JSON (viser only needs an object with ``to_json``): the eigenvalues and
poles of the model, its frequency response against the direct solution, and the root locus."""
from __future__ import annotations

import json
import math

import numpy as np
from eigenfoil.core.conventions import MOTIONS

from .analysis import NEAR_FLUTTER, OMEGA_MAX, Analysis, ModelView

OUTPUTS = ("c_l", "c_m")  # the labels of core.conventions.OUTPUTS on the page

__all__ = ["Figure", "json_default", "eigenvalue_figure", "response_figure", "locus_figure", "cp_figure",
           "critical_cp"]


class Figure(dict):
    """A plotly figure as a plain dict ({'data': [...], 'layout': {...}}): what plotly.js renders, without the
    validation cost of plotly.graph_objects (milliseconds per update instead of tens)."""

    def to_json(self) -> str:
        """The figure as a JSON string (arrays through json_default; NaN refused)."""
        return json.dumps(self, default=json_default, allow_nan=False)


def json_default(o):
    """``default`` of json.dumps: numpy arrays as lists (non-finite floats as null), numpy scalars as Python ones."""
    if isinstance(o, np.ndarray):
        return [None if (isinstance(v, float) and not math.isfinite(v)) else v for v in o.tolist()]
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(type(o).__name__)


def _clean(a) -> list:
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(a, float).ravel()]


LEGEND_ROW = 18  # px per row of a legend (font 9, two entries a row)
AXIS_BELOW = 46  # px below the plot area for the x-axis's tick labels and title
TITLE_LINE = 15  # px per line of a title (font 11)
LEGEND_NAME = 26  # characters: a legend with a longer name has one entry a row (else two, which would clip it)


def _layout(title: str, xtitle: str, ytitle: str, data: list, **kw) -> dict:
    """The page's plot layout. Nothing covers the data: the title (lines separated by <br>) sits in a top margin of
    its height, the legend at the bottom of the figure (two entries a row, or one if a name is longer than
    LEGEND_NAME) in a bottom margin of its height, below the
    x-axis's ticks and title (AXIS_BELOW); the axes' automargin makes room for their tick labels and titles."""
    names = [str(t.get("name", "")) for t in data if t.get("showlegend", True)]
    per_row = 2 if max(map(len, names), default=0) <= LEGEND_NAME else 1
    rows = math.ceil(len(names) / per_row)
    lines = title.count("<br>") + 1
    lay = {"title": {"text": title, "font": {"size": 11}, "x": 0.02, "xanchor": "left", "xref": "container",
                     "y": 1.0, "yref": "paper", "yanchor": "bottom", "pad": {"b": 6 + 6 * lines}},
           "margin": {"l": 52, "r": 12, "t": (TITLE_LINE + 6) * lines + 12, "b": AXIS_BELOW + LEGEND_ROW * rows + 4},
           "xaxis": {"title": {"text": xtitle, "standoff": 4}, "automargin": True},
           "yaxis": {"title": {"text": ytitle}, "automargin": True},
           "legend": {"font": {"size": 9}, "orientation": "h", "x": 0, "xanchor": "left", "y": 0, "yref": "container",
                      "yanchor": "bottom", "entrywidth": 1.0 / per_row, "entrywidthmode": "fraction",
                      "itemsizing": "constant",
                      "tracegroupgap": 0},
           "showlegend": True, "paper_bgcolor": "white", "plot_bgcolor": "#f6f6f6", "font": {"size": 10}}
    for k, v in kw.items():
        if isinstance(v, dict) and isinstance(lay.get(k), dict):
            lay[k] = {**lay[k], **v}
        else:
            lay[k] = v
    return lay


def eigenvalue_figure(view: ModelView) -> Figure:
    """The model's poles near the shift in the lam plane, with the shift, its region and j omega_bar, 0..2."""
    s = view.model.shift
    th = np.linspace(0, 2 * np.pi, 73)
    R = view.region_radius
    lam = view.poles
    near = np.abs(lam - s) <= 4 * max(R, 0.5)  # Ritz values far from the shift are inaccurate and off the plot
    data = [
        {"type": "scatter", "mode": "markers", "name": "eigenvalues" if view.spec.method == "eigen"
         else "Ritz values", "x": _clean(lam[near].real), "y": _clean(lam[near].imag),
         "marker": {"size": 5, "color": "#1f77b4"}},
        {"type": "scatter", "mode": "lines", "name": f"region: {view.region_label}",
         "x": _clean(s.real + R * np.cos(th)), "y": _clean(s.imag + R * np.sin(th)),
         "line": {"color": "#ff7f0e", "dash": "dot"}},
        {"type": "scatter", "mode": "markers", "name": "shift", "x": [s.real], "y": [s.imag],
         "marker": {"symbol": "x", "size": 9, "color": "#d62728"}},
        {"type": "scatter", "mode": "lines", "name": "j omega_bar, 0..2", "x": [0, 0], "y": [0, OMEGA_MAX],
         "line": {"color": "black", "width": 3}},
    ]
    return Figure(data=data, layout=_layout(f"Eigenvalues ({view.n_states} states)", "Re lambda", "Im lambda", data,
                                            yaxis={"scaleanchor": "x"}))


def response_figure(an: Analysis, view: ModelView, motion: str = "pitch") -> Figure:
    """c_l and c_m of one motion: the model against the direct solves, and the model's error (right axis); the
    flutter frequency (dotted, of the root locus, else of V-g) in the band of omega_bar where the readouts take the
    error near flutter (yellow, NEAR_FLUTTER either side)."""
    k = MOTIONS.index(motion)
    data = []
    colours = {"Re c_l": "#1f77b4", "Im c_l": "#aec7e8", "Re c_m": "#2ca02c", "Im c_m": "#98df8a"}
    for o, out in enumerate(OUTPUTS):  # labels as the page writes them
        for part, f in (("Re", np.real), ("Im", np.imag)):
            name = f"{part} {out}"
            data.append({"type": "scatter", "mode": "lines", "name": f"{name} model",
                         "x": _clean(an.omega_model), "y": _clean(f(view.y_model[:, o, k])),
                         "line": {"color": colours[name]}})
            first = o == 0 and part == "Re"  # one legend entry for the dots of every direct solve
            if an.y_direct is None:  # not yet computed (Analysis.direct_response)
                continue
            data.append({"type": "scatter", "mode": "markers", "name": "direct solves (dots)" if first else
                         f"{name} direct", "showlegend": first, "legendgroup": "direct",
                         "x": _clean(an.omega_direct), "y": _clean(f(an.y_direct[:, o, k])),
                         "marker": {"size": 5, "color": colours[name], "line": {"color": "black", "width": 1}}})
    data.append({"type": "scatter", "mode": "lines+markers", "name": "relative error (right axis)",
                 "x": _clean(an.omega_direct), "y": _clean(np.maximum(view.error, 1e-16)), "yaxis": "y2",
                 "line": {"color": "#d62728", "dash": "dash"}, "marker": {"size": 4}})
    dots = "direct solves (dots)" if an.y_direct is not None else "direct solves: computing"
    err = np.asarray(view.error, float)
    err = err[np.isfinite(err)]
    lo, hi = (math.floor(math.log10(max(err.min(), 1e-16))), math.ceil(math.log10(max(err.max(), 1e-16)))) \
        if err.size else (-6, 0)
    lay = _layout(f"Response to {motion} about x/c = {an.axis:g} (elastic axis)<br>model (lines), {dots}; "
                  "flutter: dotted",
                  "omega_bar = omega c / V", "coefficient per unit motion", data,
                  yaxis2={"type": "log", "overlaying": "y", "side": "right", "showgrid": False,
                          "dtick": max(1, math.ceil((hi - lo) / 5)), "exponentformat": "power",
                          "tickfont": {"size": 9}, "automargin": True,
                          "title": {"text": "relative error", "standoff": 4}})
    fl = view.flutter()
    wf = fl["omega_bar"] if math.isfinite(fl["omega_bar"]) else fl["vg_omega_bar"]
    if math.isfinite(wf) and 0 <= wf <= OMEGA_MAX:  # where the readout's "near flutter" error is taken
        lay["shapes"] = [{"type": "rect", "xref": "x", "yref": "paper", "x0": max(wf - NEAR_FLUTTER, 0.0),
                          "x1": min(wf + NEAR_FLUTTER, OMEGA_MAX), "y0": 0, "y1": 1, "layer": "below",
                          "fillcolor": "rgba(255, 200, 0, 0.18)", "line": {"width": 0}},
                         {"type": "line", "xref": "x", "yref": "paper", "x0": wf, "x1": wf, "y0": 0, "y1": 1,
                          "layer": "below", "line": {"color": "#b58900", "width": 1, "dash": "dot"}}]
    return Figure(data=data, layout=lay)


def locus_figure(view: ModelView, u_bar: float, state: dict) -> Figure:
    """Root locus of (27) (structural branches, structural units) with markers at the current u_bar, or the V-g
    damping against u_bar when there is no root locus (yet)."""
    lo = view.locus
    data = []
    if lo is not None:
        ev = np.asarray(lo.eigenvalues)
        for b in lo.structural_branches:
            data.append({"type": "scatter", "mode": "lines", "name": f"branch {b}",
                         "x": _clean(ev[:, b].real), "y": _clean(ev[:, b].imag)})
        fp = lo.flutter
        if fp is not None:
            data.append({"type": "scatter", "mode": "markers", "name": f"flutter u_bar = {fp.reduced_velocity:.4g}",
                         "x": [float(np.real(fp.eigenvalue))], "y": [float(np.imag(fp.eigenvalue))],
                         "marker": {"size": 11, "symbol": "star", "color": "black"}})
        if state.get("all") is not None:
            lam = np.asarray(state["all"])
            sel = (lam.imag >= -0.05) & (np.abs(lam) < 1.5 * max(1.0, float(np.abs(ev).max())))
            data.append({"type": "scatter", "mode": "markers", "name": f"at u_bar = {u_bar:.3g}",
                         "x": _clean(lam[sel].real), "y": _clean(lam[sel].imag),
                         "marker": {"size": 6, "color": "#d62728"}})
            e = state["eigenvalue"]
            data.append({"type": "scatter", "mode": "markers", "name": f"branch {state['branch']}",
                         "x": [e.real], "y": [e.imag],
                         "marker": {"size": 13, "color": "#d62728", "symbol": "circle-open", "line": {"width": 2}}})
        re_max = float(np.nanmax(np.abs(ev[:, lo.structural_branches].real))) if lo.structural_branches.size else 1.0
        im_max = float(np.nanmax(np.abs(ev[:, lo.structural_branches].imag))) if lo.structural_branches.size else 1.0
        return Figure(data=data, layout=_layout(
            "Root locus of equation (27), structural units", "Re lambda_tau (damping)",
            "Im lambda_tau = omega / omega_alpha", data, xaxis={"range": [-1.1 * re_max, 0.6 * re_max + 0.05]},
            yaxis={"range": [-0.05, 1.15 * im_max]}))
    v = view.vg
    for b in range(2):
        data.append({"type": "scatter", "mode": "lines", "name": f"V-g branch {b}",
                     "x": _clean(v.branch_u_bar[b]), "y": _clean(v.branch_g[b])})
    data.append({"type": "scatter", "mode": "lines", "name": f"u_bar = {u_bar:.3g}", "x": [u_bar, u_bar],
                 "y": [-1.0, 0.5], "line": {"color": "#d62728"}})
    title = "V-g (equation 31) on the model: " + ("root locus computing" if view.aeroelastic is not None else
                                         "no root locus")
    return Figure(data=data, layout=_layout(title, "u_bar = V / (b omega_alpha)", "damping g", data,
                                            yaxis={"range": [-1.0, 0.5]}))



def critical_cp(mach: float, gamma: float = 1.4) -> float:
    """The critical pressure coefficient Cp* (isentropic, where the local Mach number is 1):
    2/(gamma M^2) (((2 + (gamma - 1) M^2)/(gamma + 1))^(gamma/(gamma - 1)) - 1)."""
    m2 = float(mach) ** 2
    return 2.0 / (gamma * m2) * (((2.0 + (gamma - 1.0) * m2) / (gamma + 1.0)) ** (gamma / (gamma - 1.0)) - 1.0)


def cp_figure(an: Analysis) -> Figure:
    """-Cp(x/c) of the steady flow on the upper and lower surface, the critical -Cp* (sonic) line and the shocks."""
    surf, flow = an.steady.surface, an.steady
    data = []
    for side, col in (("upper", "#d62728"), ("lower", "#1f77b4")):
        x, cp, _ = surf.side(side)
        data.append({"type": "scatter", "mode": "lines", "name": f"-Cp {side}", "x": _clean(x), "y": _clean(-cp),
                     "line": {"color": col}})
    cs = critical_cp(an.spec.mach)
    data.append({"type": "scatter", "mode": "lines", "name": f"-Cp* = {-cs:.3f} (sonic)", "x": [0.0, 1.0],
                 "y": [-cs, -cs], "line": {"color": "black", "dash": "dash", "width": 1}})
    for s_ in flow.shocks:
        x, cp, _ = surf.side(s_["surface"])
        data.append({"type": "scatter", "mode": "markers", "name": f"shock {s_['surface']} x/c = {s_['x']:.3f}",
                     "x": [s_["x"]], "y": [float(-np.interp(s_["x"], x, cp))],
                     "marker": {"size": 9, "symbol": "diamond", "color": "#ff7f0e",
                                "line": {"color": "black", "width": 1}}})
    return Figure(data=data, layout=_layout(f"Surface pressure, M = {an.spec.mach:g}, alpha = {an.spec.alpha:g} deg",
                                            "x/c", "-Cp", data))
