"""Plot files of the command line (``--plot FILE``): the flutter boundary (``eigenfoil boundary``) and the root locus
(``eigenfoil flutter --locus``), as a self-contained HTML page (plotly.js inlined, no network) or an SVG drawn here
(no browser, no kaleido).

A plot is a :class:`Plot`: panels side by side, each with its series (x, y lists, lines or markers). The HTML file
carries the plotly figure JSON in ``<script type="application/json" id="eigenfoil-figure">`` (the page draws exactly
that); the SVG states each panel's axis ranges and pixel box (``data-x0``, ``data-x1``, ``data-y0``, ``data-y1``,
``data-box``) so that the numbers can be read back from the drawn points (tests/test_cli.py does).

Units as the command line's JSON (docs/conventions.md): speed index u_bar / sqrt(mu), frequency ratio
omega / omega_alpha, lam_tau the eigenvalues of (27) in structural time tau = omega_alpha t.
"""
from __future__ import annotations

import html
import json
import math
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

from eigenfoil.core.files import atomic_write

FORMATS = (".html", ".svg")
COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
FIGURE_ID = "eigenfoil-figure"
TITLE_WRAP = 80  # characters per line of an HTML plot's title (font 14: 700 px wide)

__all__ = ["FORMATS", "Plot", "Panel", "Series", "check_plot_path", "boundary_plot", "locus_plot", "write_plot",
           "plotly_figure", "svg_text"]


@dataclass
class Series:
    """One curve or set of markers: x and y (None or NaN where there is no value), drawn as 'lines' or 'markers'."""

    name: str
    x: list
    y: list
    mode: str = "lines"
    colour: str = COLOURS[0]
    dash: bool = False


@dataclass
class Panel:
    """One set of axes with its series."""

    xtitle: str
    ytitle: str
    series: list = field(default_factory=list)


@dataclass
class Plot:
    """A title (lines separated by newlines) and panels drawn side by side."""

    title: str
    panels: list


def check_plot_path(value: str) -> Path:
    """The path of ``--plot``, checked before any work: ValueError naming the problem (an extension other than
    FORMATS, a folder that does not exist, a directory)."""
    path = Path(value).expanduser()
    ext = path.suffix.lower()
    if ext not in FORMATS:
        raise ValueError(f"{value}: unknown plot format {ext or '(no extension)'!r}; use "
                         f"{' or '.join(FORMATS)}")
    if path.is_dir():
        raise ValueError(f"{path} is a directory")
    if not path.parent.is_dir():
        raise ValueError(f"the folder {path.parent} does not exist")
    return path


def _num(v):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def boundary_plot(rows, title: str) -> Plot:
    """The flutter boundary of ``eigenfoil boundary``'s rows: speed index and frequency ratio against Mach number
    (points without flutter are left out; the title counts them)."""
    fl = sorted((r for r in rows if r["status"] == "flutter"), key=lambda r: float(r["mach"]))
    m = [float(r["mach"]) for r in fl]
    other = len(rows) - len(fl)
    note = f" ({other} point{'s' * (other != 1)} without flutter)" if other else ""
    return Plot(title + note, [
        Panel("Mach number M", "flutter speed index u_bar / sqrt(mu)",
              [Series("speed index", m, [float(r["speed_index"]) for r in fl], "lines+markers")]),
        Panel("Mach number M", "frequency ratio omega / omega_alpha",
              [Series("frequency ratio", m, [float(r["frequency_ratio"]) for r in fl], "lines+markers",
                      COLOURS[1])])])


def locus_branches(result: dict) -> list[dict]:
    """The branches a locus plot draws: the structural ones with Im lam_tau > 0 (their conjugates mirror them) and
    the flutter branch."""
    keep = []
    for b in result["branches"]:
        im = [v for v in (_num(x) for x in b["im"]) if v is not None]
        if (b["structural"] and im and sum(im) / len(im) > 0) or b["branch"] == result.get("branch"):
            keep.append(b)
    return keep


def locus_plot(result: dict, title: str) -> Plot:
    """The root locus of ``eigenfoil flutter --locus --json`` (``result``): Re and Im of lam_tau of the structural
    branches against u_bar, the flutter point marked (Re = 0, Im = omega / omega_alpha at u_bar_f)."""
    u = [float(x) for x in result["u_bar"]]
    re, im = [], []
    for i, b in enumerate(locus_branches(result)):
        c = COLOURS[i % len(COLOURS)]
        name = f"branch {b['branch']}" + (" (flutter)" if b["branch"] == result.get("branch") else "")
        re.append(Series(name, u, [_num(v) for v in b["re"]], "lines", c))
        im.append(Series(name, u, [_num(v) for v in b["im"]], "lines", c))
    if result.get("flutter"):
        uf = float(result["reduced_velocity"])
        re.append(Series(f"flutter u_bar {uf:.4f}", [uf], [0.0], "markers", "black"))
        im.append(Series(f"flutter omega/omega_alpha {float(result['frequency_ratio']):.4f}", [uf],
                         [float(result["frequency_ratio"])], "markers", "black"))
    return Plot(title, [Panel("u_bar = V / (b omega_alpha)", "Re lam_tau (damping)", re),
                        Panel("u_bar = V / (b omega_alpha)", "Im lam_tau = omega / omega_alpha", im)])


# -- plotly (HTML) ------------------------------------------------------------------------------------------------
def _legend_names(plot: Plot) -> list[str]:
    """The names a plot's legend lists (each series of the first panel, and the markers of every panel)."""
    return [s.name for k, p in enumerate(plot.panels) for s in p.series if k == 0 or s.mode == "markers"]


def plotly_figure(plot: Plot) -> dict:
    """The plot as plotly figure JSON (a dict of plain lists): panels side by side as x/y axis pairs. Nothing covers
    the data at any window size from 700 x 400 px: the title (its lines, wrapped at TITLE_WRAP characters) sits in a
    top margin of its height, each panel's y-axis title above the panel (not rotated beside it, where it would run
    into the panel on its left), the legend at the bottom of the page in a bottom margin of its height, under the
    x-axis ticks and titles."""
    n = len(plot.panels)
    gap = 0.1
    width = (1.0 - gap * (n - 1)) / n
    lines = [w for t in plot.title.split("\n") for w in (textwrap.wrap(t, TITLE_WRAP) or [""])]
    names = _legend_names(plot)
    per_row = 2 if max(map(len, names), default=0) <= 40 else 1
    rows = -(-len(names) // per_row)
    data, notes = [], []
    # the title as an annotation over the panels' y-axis titles (plotly's own title misplaces lines past the first)
    notes.append({"text": "<br>".join(html.escape(t) for t in lines), "xref": "paper", "yref": "paper", "x": 0.0,
                  "y": 1.0, "xanchor": "left", "yanchor": "bottom", "yshift": 26, "align": "left", "showarrow": False,
                  "font": {"size": 14}, "name": "title"})
    layout = {"showlegend": True,
              "legend": {"orientation": "h", "x": 0.01, "xanchor": "left", "xref": "container", "y": 0,
                         "yref": "container", "yanchor": "bottom", "entrywidth": 0.98 / per_row,
                         "entrywidthmode": "fraction", "tracegroupgap": 0},
              "margin": {"l": 56, "r": 20, "t": 12 + 20 * len(lines) + 30, "b": 56 + 22 * rows},
              "paper_bgcolor": "white", "plot_bgcolor": "#f6f6f6"}
    for k, p in enumerate(plot.panels):
        sfx = "" if k == 0 else str(k + 1)
        x0 = k * (width + gap)
        layout[f"xaxis{sfx}"] = {"title": {"text": p.xtitle, "standoff": 6}, "domain": [x0, x0 + width],
                                 "anchor": f"y{sfx}", "zeroline": False, "automargin": True}
        layout[f"yaxis{sfx}"] = {"anchor": f"x{sfx}", "automargin": True}
        notes.append({"text": html.escape(p.ytitle), "xref": "paper", "yref": "paper", "x": x0, "y": 1.0,
                      "xanchor": "left", "yanchor": "bottom", "yshift": 4, "showarrow": False,
                      "font": {"size": 12}})
        for s in p.series:
            tr = {"type": "scatter", "name": s.name, "x": list(s.x), "y": [_num(v) for v in s.y],
                  "mode": s.mode, "xaxis": f"x{sfx}", "yaxis": f"y{sfx}", "showlegend": k == 0 or s.mode == "markers"}
            if "lines" in s.mode:
                tr["line"] = {"color": s.colour, "dash": "dash" if s.dash else "solid"}
            if "markers" in s.mode:
                tr["marker"] = {"color": s.colour, "size": 9 if s.mode == "markers" else 6}
            data.append(tr)
    layout["annotations"] = notes
    return {"data": data, "layout": layout}


def html_text(plot: Plot) -> str:
    """A self-contained HTML page drawing the plot with the plotly.js bundled with the plotly package."""
    from plotly.offline import get_plotlyjs

    fig = json.dumps(plotly_figure(plot), allow_nan=False).replace("</", "<\\/")
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(plot.title)}</title>\n"
            f"<script type=\"text/javascript\">{get_plotlyjs()}</script></head>\n"
            "<body style=\"margin:0\"><div id=\"plot\" style=\"width:100vw;height:100vh\"></div>\n"
            f"<script type=\"application/json\" id=\"{FIGURE_ID}\">{fig}</script>\n"
            f"<script>var f = JSON.parse(document.getElementById('{FIGURE_ID}').textContent);\n"
            "Plotly.newPlot('plot', f.data, f.layout, {responsive: true});</script></body></html>\n")


# -- SVG ----------------------------------------------------------------------------------------------------------
def nice_ticks(lo: float, hi: float, n: int = 6) -> list[float]:
    """Round tick values covering [lo, hi] (about n of them)."""
    span = hi - lo
    raw = span / max(n - 1, 1)
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    return [first + i * step for i in range(int((hi - first) / step + 1e-9) + 1)]


def _range(values) -> tuple[float, float]:
    v = [x for x in values if x is not None]
    lo, hi = (min(v), max(v)) if v else (0.0, 1.0)
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi) * 0.05, 0.05)
    return lo - pad, hi + pad


def svg_text(plot: Plot, width: int = 1100, height: int = 440) -> str:
    """The plot as a standalone SVG: axes, ticks, grid, series, legend per panel. ``height`` is that of the panels'
    part with a legend of up to three rows; a longer legend makes the picture taller, so that it never runs over
    the picture's edge, and every text has a class (title, tick, axis-title, legend; the panels' boxes plot-area) so
    that tests can check that none covers another or a panel."""
    n = len(plot.panels)
    cols = 2 if max((len(s.name) for p in plot.panels for s in p.series), default=0) <= 30 else 1
    rows = max((-(-len(p.series) // cols) for p in plot.panels), default=0)
    left, right, top, gap = 70, 20, 34 + 18 * plot.title.count("\n"), 70
    bottom = max(95, 50 + 14 * rows)
    pw = (width - left - right - gap * (n - 1)) / n
    ph = height - top - 95
    height = int(top + ph + bottom)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           ]
    for i, line in enumerate(plot.title.split("\n")):
        out.append(f'<text class="title" x="{left}" y="{22 + 18 * i}" font-size="{15 if i == 0 else 13}">'
                   f'{html.escape(line)}</text>')
    for k, p in enumerate(plot.panels):
        bx, by = left + k * (pw + gap), top
        x0, x1 = _range(_num(v) for s in p.series for v in s.x)
        y0, y1 = _range(_num(v) for s in p.series for v in s.y)

        def X(v):
            return bx + (v - x0) / (x1 - x0) * pw

        def Y(v):
            return by + ph - (v - y0) / (y1 - y0) * ph

        out.append(f'<g class="panel" data-x0="{x0!r}" data-x1="{x1!r}" data-y0="{y0!r}" data-y1="{y1!r}" '
                   f'data-box="{bx!r} {by!r} {pw!r} {ph!r}">')
        out.append(f'<rect class="plot-area" x="{bx:.2f}" y="{by:.2f}" width="{pw:.2f}" height="{ph:.2f}" '
                   'fill="#f6f6f6" stroke="#888"/>')
        for t in nice_ticks(x0, x1):
            out.append(f'<line x1="{X(t):.2f}" y1="{by:.2f}" x2="{X(t):.2f}" y2="{by + ph:.2f}" stroke="#ddd"/>'
                       f'<text class="tick" x="{X(t):.2f}" y="{by + ph + 16:.2f}" text-anchor="middle">{t:g}</text>')
        for t in nice_ticks(y0, y1):
            out.append(f'<line x1="{bx:.2f}" y1="{Y(t):.2f}" x2="{bx + pw:.2f}" y2="{Y(t):.2f}" stroke="#ddd"/>'
                       f'<text class="tick" x="{bx - 6:.2f}" y="{Y(t) + 4:.2f}" text-anchor="end">{t:.4g}</text>')
        if y0 < 0 < y1:
            out.append(f'<line x1="{bx:.2f}" y1="{Y(0):.2f}" x2="{bx + pw:.2f}" y2="{Y(0):.2f}" stroke="#666" '
                       'stroke-dasharray="4 3"/>')
        out.append(f'<text class="axis-title" x="{bx + pw / 2:.2f}" y="{by + ph + 36:.2f}" text-anchor="middle">'
                   f'{html.escape(p.xtitle)}</text>')
        out.append(f'<text class="axis-title" transform="translate({bx - 52:.2f},{by + ph / 2:.2f}) rotate(-90)" '
                   f'text-anchor="middle">{html.escape(p.ytitle)}</text>')
        for j, s in enumerate(p.series):
            name = html.escape(s.name, quote=True)
            pts = [(X(float(a)), Y(float(b))) for a, b in zip(s.x, s.y) if _num(a) is not None and _num(b) is not None]
            if "lines" in s.mode:
                dash = ' stroke-dasharray="6 4"' if s.dash else ""
                out.append(f'<polyline class="series" data-name="{name}" fill="none" stroke="{s.colour}" '
                           f'stroke-width="1.6"{dash} points="'
                           + " ".join(f"{a:.3f},{b:.3f}" for a, b in pts) + '"/>')
            if "markers" in s.mode:
                r = 5 if s.mode == "markers" else 3
                out.append(f'<g class="markers" data-name="{name}" fill="{s.colour}">'
                           + "".join(f'<circle cx="{a:.3f}" cy="{b:.3f}" r="{r}"/>' for a, b in pts) + "</g>")
            ly = by + ph + 54 + 14 * (j // cols)
            lx = bx + (j % cols) * pw / 2
            out.append(f'<line x1="{lx:.2f}" y1="{ly - 4:.2f}" x2="{lx + 18:.2f}" y2="{ly - 4:.2f}" '
                       f'stroke="{s.colour}" stroke-width="{5 if s.mode == "markers" else 2}"/>'
                       f'<text class="legend" x="{lx + 24:.2f}" y="{ly:.2f}">{name}</text>')
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def write_plot(path: Path | str, plot: Plot) -> Path:
    """Write the plot to ``path`` (.html or .svg, by its extension) atomically (core.files.atomic_write)."""
    path = Path(path)
    text = html_text(plot) if path.suffix.lower() == ".html" else svg_text(plot)
    return atomic_write(path, text)
