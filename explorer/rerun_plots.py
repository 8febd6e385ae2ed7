"""Static x-y plots drawn with 2D primitives in a Rerun recording: frame, ticks, labels, legend and series, visible
whatever the timeline (a time-series view needs its timeline). The data are mapped to a PLOT_W x PLOT_H box with y
up (the 2D view's y axis points down); PLOT_BOUNDS frames it in a view."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["PLOT_W", "PLOT_H", "PLOT_BOUNDS", "nice_ticks", "log_plot"]

PLOT_W, PLOT_H = 1.6, 1.0
PLOT_BOUNDS = ([-0.34, PLOT_W + 0.78], [-PLOT_H - 0.2, 0.26])  # (x_range, y_range) of a plot's 2D view


def nice_ticks(lo: float, hi: float, n: int = 5) -> np.ndarray:
    """About n round tick values (steps 1, 2, 2.5, 5 x 10^k) covering [lo, hi] (a default range if degenerate)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        lo, hi = -1.0, 1.0
    if hi - lo <= 1e-12 * max(1.0, abs(lo), abs(hi)):
        lo, hi = lo - 0.5 * max(1.0, abs(lo)), hi + 0.5 * max(1.0, abs(hi))
    raw = (hi - lo) / n
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(f * mag for f in (1.0, 2.0, 2.5, 5.0, 10.0) if f * mag >= raw * (1 - 1e-9))
    t0 = math.floor(lo / step + 1e-9) * step
    t1 = math.ceil(hi / step - 1e-9) * step
    return np.round(np.arange(t0, t1 + 0.5 * step, step), 12)


def log_plot(rec, path: str, series: list[dict], x_label: str, y_label: str, static: bool = True) -> None:
    """An x-y plot drawn with 2D primitives: frame, grid, tick labels, axis labels, legend, and one LineStrips2D
    (style 'line') or Points2D (style 'points') per series at path/series/NAME. series: dicts with name, x, y,
    colour, style. The data coordinates are mapped to a PLOT_W x PLOT_H box (y up: the view's y axis points down);
    each series also carries its exact x, y as AnyValues."""
    import rerun as rr

    xs = np.concatenate([np.asarray(d["x"], float) for d in series]) if series else np.zeros(0)
    ys = np.concatenate([np.asarray(d["y"], float) for d in series]) if series else np.zeros(0)
    ok = np.isfinite(xs) & np.isfinite(ys)
    xt = nice_ticks(float(xs[ok].min()) if ok.any() else 0.0, float(xs[ok].max()) if ok.any() else 1.0)
    yt = nice_ticks(float(ys[ok].min()) if ok.any() else 0.0, float(ys[ok].max()) if ok.any() else 1.0)
    x0, x1, y0, y1 = xt[0], xt[-1], yt[0], yt[-1]

    def X(x):
        return (np.asarray(x, float) - x0) / (x1 - x0) * PLOT_W

    def Y(y):
        return -(np.asarray(y, float) - y0) / (y1 - y0) * PLOT_H

    grey, light = (60, 60, 60), (215, 215, 215)
    grid = [[[X(t), 0.0], [X(t), -PLOT_H]] for t in xt[1:-1]] + [[[0.0, Y(t)], [PLOT_W, Y(t)]] for t in yt[1:-1]]
    if grid:
        rec.log(f"{path}/grid", rr.LineStrips2D(grid, colors=[light], radii=rr.Radius.ui_points(0.5)), static=static)
    rec.log(f"{path}/frame", rr.LineStrips2D([[[0, 0], [PLOT_W, 0], [PLOT_W, -PLOT_H], [0, -PLOT_H], [0, 0]]],
                                             colors=[grey], radii=rr.Radius.ui_points(1.0)), static=static)
    fmt = lambda t: f"{t:.4g}"  # noqa: E731
    ticks = np.concatenate([np.stack([X(xt), np.full(xt.size, 0.06)], 1), np.stack([np.full(yt.size, -0.13), Y(yt)], 1)])
    rec.log(f"{path}/ticks", rr.Points2D(ticks, radii=rr.Radius.ui_points(0.1), colors=[grey],
                                         labels=[fmt(t) for t in xt] + [fmt(t) for t in yt], show_labels=True),
            static=static)
    rec.log(f"{path}/axis_labels", rr.Points2D([[0.5 * PLOT_W, 0.17], [0.5 * PLOT_W, -PLOT_H - 0.1]],
                                               radii=rr.Radius.ui_points(0.1), colors=[grey],
                                               labels=[x_label, y_label], show_labels=True), static=static)
    legend_pos, legend_lab, legend_col = [], [], []
    for k, d in enumerate(series):
        x, y = np.asarray(d["x"], float), np.asarray(d["y"], float)
        good = np.isfinite(x) & np.isfinite(y)
        pts = np.stack([X(x[good]), Y(y[good])], 1)
        name = d["name"]
        key = name.replace(" ", "_").replace("/", "_")
        col = tuple(int(c) for c in d["colour"])
        if d.get("style", "line") == "line":
            arch = rr.LineStrips2D([pts], colors=[col], radii=rr.Radius.ui_points(d.get("width", 1.5)))
        else:
            arch = rr.Points2D(pts, colors=[col], radii=rr.Radius.ui_points(d.get("width", 2.5)))
        rec.log(f"{path}/series/{key}", arch, rr.AnyValues(x=x, y=y, name=name), static=static)
        legend_pos.append([PLOT_W + 0.4, -PLOT_H + 0.04 + 0.11 * k])
        legend_lab.append(name)
        legend_col.append(col)
    if series:
        rec.log(f"{path}/legend", rr.Points2D(legend_pos, colors=legend_col, radii=rr.Radius.ui_points(4.0),
                                              labels=legend_lab, show_labels=True), static=static)

