"""The default layouts (Rerun blueprints) of a case recording and of a flutter-boundary recording: everything a
user needs first is visible without clicking; the entity tree they show is described in explorer/recording.py."""
from __future__ import annotations

import numpy as np

from .recording import MOTIONS, TL_MACH, TL_MODE, TL_UBAR
from .rerun_plots import PLOT_BOUNDS

__all__ = ["case_blueprint", "boundary_blueprint", "bounds_of"]


def _eye(target=(0.5, 0.0), distance=2.6):
    import rerun.blueprint as rrb

    return rrb.EyeControls3D(position=(target[0], target[1], distance), look_target=(target[0], target[1], 0.0),
                             eye_up=(0.0, 1.0, 0.0))


def _time_axis(seq_range) -> dict:
    """axis_x of a time-series view showing the whole (lo, hi) range of a sequence timeline."""
    import rerun.blueprint as rrb
    from rerun.encodings import TimeRange, TimeRangeBoundary

    if seq_range is None:
        return {}
    lo, hi = (int(v) for v in seq_range)
    return {"axis_x": rrb.TimeAxis(view_range=TimeRange(start=TimeRangeBoundary.absolute(seq=lo),
                                                        end=TimeRangeBoundary.absolute(seq=hi)))}


def _plot_view(name: str, origin: str):
    import rerun.blueprint as rrb

    return rrb.Spatial2DView(name=name, origin=origin, background=(255, 255, 255),
                             visual_bounds=rrb.VisualBounds2D(x_range=PLOT_BOUNDS[0], y_range=PLOT_BOUNDS[1]))


def case_blueprint(root: str = "case", modes: list[int] = (), has_locus: bool = True, motions=MOTIONS,
                   methods=("direct", "eigenmode", "arnoldi"), spectrum_bounds=None,
                   locus_bounds=None, u_range=None, omega_range=None):
    """The default layout of a case. Everything a user needs first is visible without clicking: the views of the
    first tab of every group show static data, or data on the default timeline (TL_UBAR, which drives the
    damping, frequency and current-eigenvalue views of the root locus). Rows: flow (Mach field, Cp, grid, Newton);
    spectrum and modes (static real parts; tabs for the mode and phase timelines); frequency responses (static
    plots; tabs with the omega_bar_x1000 time series); root locus. The info panel is on the right."""
    import rerun.blueprint as rrb

    white = (255, 255, 255)
    mach_view = rrb.Spatial3DView(name="Local Mach number", origin="/",
                                  contents=[f"{root}/steady/mach", f"{root}/steady/mach_scale/**",
                                            f"{root}/grid/airfoil"],
                                  eye_controls=_eye((0.5, -0.3), 1.6), background=white)
    grid_view = rrb.Spatial3DView(name="O-grid", origin="/", contents=[f"{root}/grid/**"],
                                  eye_controls=_eye((0.5, 0.0), 2.2), background=white)
    cp_view = _plot_view("Surface pressure: -Cp against x/c", f"{root}/plots/cp")
    newton = rrb.Tabs(_plot_view("Newton history", f"{root}/plots/newton"),
                      rrb.TimeSeriesView(name="Newton (timeline newton_step)", origin=f"{root}/steady/newton"))
    spec_kwargs = {}
    if spectrum_bounds is not None:
        spec_kwargs["visual_bounds"] = rrb.VisualBounds2D(x_range=list(spectrum_bounds[0]),
                                                          y_range=list(spectrum_bounds[1]))
    spec_view = rrb.Spatial2DView(name="Eigenvalues (Im up)", origin="/", background=white,
                                  contents=[f"{root}/spectrum/**", f"- {root}/spectrum/krylov/**",
                                            f"- {root}/spectrum/krylov"], **spec_kwargs)
    krylov_view = rrb.Spatial2DView(name="Krylov rounds (timeline krylov_event)", origin="/", background=white,
                                    contents=[f"{root}/spectrum/krylov", f"{root}/spectrum/region",
                                              f"{root}/spectrum/axes", f"{root}/spectrum/shift"], **spec_kwargs)

    def mode_view(name, entity):
        return rrb.Spatial3DView(name=name, origin="/", contents=[entity, f"{root}/grid/airfoil"],
                                 eye_controls=_eye((0.5, 0.0), 3.0), background=white)

    mode_tabs = [mode_view(f"mode {k}", f"{root}/modes/mode_{k:02d}") for k in modes]
    if modes:
        mode_tabs.append(mode_view("modes (timeline mode)", f"{root}/modes/shape"))
        mode_tabs += [mode_view(f"mode {k} (timeline phase)", f"{root}/modes/phase/mode_{k:02d}") for k in modes]
    rows = [
        rrb.Horizontal(mach_view, cp_view, grid_view, newton, column_shares=[3, 3, 2, 2]),
        rrb.Horizontal(rrb.Tabs(spec_view, krylov_view), *([rrb.Tabs(*mode_tabs)] if mode_tabs else []),
                       column_shares=[1, 1][:1 + bool(mode_tabs)]),
    ]
    resp = []
    for motion in motions:
        for q in ("cl", "cm"):
            title = f"{motion}: {'c_l' if q == 'cl' else 'c_m'}"
            resp.append(rrb.Tabs(
                _plot_view(f"{title} vs omega_bar", f"{root}/plots/response/{motion}_{q}"),
                rrb.TimeSeriesView(name=f"{title} (timeline omega_bar_x1000)", origin="/",
                                   contents=[f"{root}/response/{m}/{motion}/{q}_{p}" for m in methods
                                             for p in ("re", "im")], **_time_axis(omega_range))))
    rows.append(rrb.Horizontal(*resp))
    if has_locus:
        loc_kwargs = {}
        if locus_bounds is not None:
            loc_kwargs["visual_bounds"] = rrb.VisualBounds2D(x_range=list(locus_bounds[0]), y_range=list(locus_bounds[1]))
        rows.append(rrb.Horizontal(
            rrb.Spatial2DView(name="Root locus (Im = omega/omega_alpha up)", origin="/", background=white,
                              contents=[f"{root}/locus/**", f"- {root}/locus/damping/**",
                                        f"- {root}/locus/frequency/**"], **loc_kwargs),
            rrb.TimeSeriesView(name="Damping Re lam_tau vs 1000 u_bar", origin=f"{root}/locus/damping",
                               **_time_axis(u_range)),
            rrb.TimeSeriesView(name="omega/omega_alpha vs 1000 u_bar", origin=f"{root}/locus/frequency",
                               **_time_axis(u_range)),
        ))
    main = rrb.Vertical(*rows)
    return rrb.Blueprint(
        rrb.Horizontal(main, rrb.TextDocumentView(name="Case", origin=f"{root}/info"), column_shares=[5, 1]),
        rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="expanded", timeline=TL_UBAR if has_locus else TL_MODE),
    )


def bounds_of(points: np.ndarray, pad: float = 0.1, min_span: float = 0.5):
    """(x_range, y_range) of 2D positions with a margin."""
    p = np.asarray(points, float).reshape(-1, 2)
    p = p[np.all(np.isfinite(p), axis=1)]
    if p.size == 0:
        return ([-1.0, 1.0], [-1.0, 1.0])
    lo, hi = p.min(0), p.max(0)
    span = np.maximum(hi - lo, min_span)
    mid = 0.5 * (lo + hi)
    lo, hi = mid - (0.5 + pad) * span, mid + (0.5 + pad) * span
    return ([float(lo[0]), float(hi[0])], [float(lo[1]), float(hi[1])])


def boundary_blueprint(root: str = "case", boundary_root: str = "boundary", mach_range=None, spectrum_bounds=None,
                       locus_bounds=None):
    """The default layout of a boundary recording: the boundary plots on top, the current Mach point's Mach field,
    Cp, eigenvalues and root locus below (scrub the mach_x1000 timeline), the info panel on the right."""
    import rerun.blueprint as rrb

    white = (255, 255, 255)
    top = rrb.Horizontal(
        rrb.Tabs(_plot_view("Flutter speed index vs Mach", f"{boundary_root}/plots/speed_index"),
                 rrb.TimeSeriesView(name="speed index (timeline mach_x1000)", origin="/",
                                    contents=[f"{boundary_root}/speed_index"], **_time_axis(mach_range))),
        rrb.Tabs(_plot_view("Flutter frequency ratio vs Mach", f"{boundary_root}/plots/frequency_ratio"),
                 rrb.TimeSeriesView(name="omega/omega_alpha (timeline mach_x1000)", origin="/",
                                    contents=[f"{boundary_root}/frequency_ratio"], **_time_axis(mach_range))),
        rrb.TextDocumentView(name="Point status", origin=f"{boundary_root}/status"),
        column_shares=[3, 3, 2],
    )

    def bounds(b):
        return {} if b is None else {"visual_bounds": rrb.VisualBounds2D(x_range=list(b[0]), y_range=list(b[1]))}

    point = rrb.Horizontal(
        rrb.Spatial3DView(name="Local Mach number (current Mach point)", origin="/",
                          contents=[f"{root}/steady/mach", f"{root}/steady/mach_scale/**", f"{root}/grid/airfoil"],
                          eye_controls=_eye((0.5, -0.3), 1.6), background=white),
        _plot_view("-Cp against x/c (current Mach point)", f"{root}/plots/cp"),
        rrb.Spatial2DView(name="Eigenvalues and Ritz values (Im up)", origin="/", background=white,
                          contents=[f"{root}/spectrum/**", f"- {root}/spectrum/krylov/**", f"- {root}/spectrum/krylov"],
                          **bounds(spectrum_bounds)),
        rrb.Spatial2DView(name="Root locus (current Mach point)", origin="/", background=white,
                          contents=[f"{root}/locus/**"], **bounds(locus_bounds)),
    )
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(top, point), rrb.TextDocumentView(name="Boundary", origin=f"{root}/info"),
                       column_shares=[5, 1]),
        rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="expanded", timeline=TL_MACH),
    )

