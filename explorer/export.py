"""What the explorer's export button writes: the meshes on screen (a GLB scene and a PLY file per mesh), the state
of the page as JSON and a Rerun recording of the current case and model (the entities of ``eigenfoil record``), each
file written atomically (core.files.atomic_write) into one folder."""
from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict
from pathlib import Path

from eigenfoil.core.conventions import MOTIONS
from eigenfoil.core.files import atomic_write

from . import recording as R
from .blueprint import case_blueprint
from .figures import json_default

log = logging.getLogger("eigenfoil.explorer")

__all__ = ["export", "record", "state_dict"]


def export(ex, folder: Path | str | None = None) -> dict[str, Path]:
    """Write the explorer's current meshes, state and recording into ``folder`` (default ex.recordings); the paths
    written."""
    import trimesh  # optional dependency: only the export needs it

    folder = Path(folder) if folder is not None else ex.recordings
    folder.mkdir(parents=True, exist_ok=True)
    an, view = ex.analysis, ex.view
    if an is None or view is None:
        ex.export_md.content = "nothing to export yet"
        return {}
    stem = (f"explore-{Path(an.spec.airfoil).stem}-M{an.spec.mach:g}-a{an.spec.alpha:g}-"
            f"{view.spec.method}-{view.n_states}-{time.strftime('%Y%m%d-%H%M%S')}")
    meshes = dict(ex.meshes)
    mode = ex.mode_mesh(0.0)
    if mode is not None:
        meshes["mode"] = mode
    out: dict[str, Path] = {}
    scene = trimesh.Scene()
    for name, m in meshes.items():
        scene.add_geometry(m, node_name=name, geom_name=name)
    out["glb"] = atomic_write(folder / f"{stem}.glb", scene.export(file_type="glb"))
    for name, m in meshes.items():
        out[f"ply_{name}"] = atomic_write(folder / f"{stem}-{name}.ply", m.export(file_type="ply"))
    out["state"] = atomic_write(folder / f"{stem}.json", json.dumps(state_dict(ex), indent=1,
                                                                      default=json_default).encode())
    rec = record(ex, folder / f"{stem}.rrd")
    if rec is not None:
        out["recording"] = rec
    ex.export_md.content = "Exported to recordings/: " + ", ".join(p.name for p in out.values()) + (
        "" if rec is not None else f" (no .rrd: {ex.errors[-1] if ex.errors else 'unknown error'})")
    return out


def record(ex, path: Path) -> Path | None:
    """A Rerun recording of the explorer's current state with explorer/recording.py (grid, steady flow, the current
    model's spectrum (eigenmode method), responses direct vs the current model, root locus, info). None, with the
    reason in ex.errors, if it could not be written."""
    an, view = ex.analysis, ex.view
    try:
        method = "eigenmode" if view.spec.method == "eigen" else view.spec.method  # the recording's entity name
        with R.Recording(path, blueprint=case_blueprint(modes=[], has_locus=view.locus is not None,
                                                        methods=("direct", method))) as rf:
            rec = rf.rec
            R.log_grid(rec, an.grid)
            R.log_steady(rec, an.steady)
            if view.spec.method == "eigen":
                sp = an.cached_spectrum(view.spec.shift, view.spec.modes)
                if sp is not None:
                    R.log_spectrum(rec, sp)
            w = an.omega_direct
            an.direct_response()
            resp = {"direct": {m: (an.y_direct[:, 0, k], an.y_direct[:, 1, k]) for k, m in enumerate(MOTIONS)},
                    method: {m: (view.y_model_at_direct[:, 0, k], view.y_model_at_direct[:, 1, k])
                             for k, m in enumerate(MOTIONS)}}
            R.log_response(rec, w, resp)
            if view.locus is not None:
                R.log_locus(rec, view.locus)
            params = {k: (f"{v.real:g}{v.imag:+g}j" if isinstance(v, complex) else str(v))
                      for k, v in ex.readouts.items()}
            R.log_info(rec, R.info_markdown(f"eigenfoil explore: {an.spec.describe()}", params,
                                            dict(an.timings, model=view.seconds)))
            rf.commit()
    except Exception as exc:
        log.warning("recording failed: %s: %s", type(exc).__name__, exc)
        ex.errors.append(f"recording failed: {type(exc).__name__}: {exc}")
        return None
    return path if path.exists() else None


def state_dict(ex) -> dict:
    """Case, model settings, readouts, u_bar, pitch c_l (direct and model) and poles: the exported JSON state."""
    an, view = ex.analysis, ex.view
    return {"case": {**asdict(an.spec), "grid": list(an.spec.grid)},
            "rom": {**asdict(view.spec), "shift": [view.spec.shift.real, view.spec.shift.imag]},
            "readouts": {k: ([v.real, v.imag] if isinstance(v, complex) else v) for k, v in ex.readouts.items()},
            "u_bar": float(ex.ubar_in.value), "omega_direct": an.omega_direct,
            "y_direct_pitch_cl": [[c.real, c.imag] for c in an.direct_response()[:, 0, 1]],
            "y_model_pitch_cl": [[c.real, c.imag] for c in view.y_model_at_direct[:, 0, 1]],
            "poles": [[c.real, c.imag] for c in view.poles]}
