"""Typical-section V-g flutter with the compressible flat-plate (Possio) aerodynamics of core.references.flat_plate.

Only core.references.flat_plate and core.typical_section are used (no full-potential solver): a thin-airfoil reference for the
flutter boundaries. Conventions as core.typical_section: speed index u_bar / sqrt(mu), u_bar = V / (b omega_alpha),
frequency ratio omega / omega_alpha, omega_bar = omega c / V.
"""
from __future__ import annotations

import numpy as np

from ..typical_section import PRESETS, qhat_from_coefficients, vg_flutter_refined
from .flat_plate import flat_plate_coefficients

ISOGAI_MACHS = (0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85)
OMEGA_SAMPLES = np.geomspace(0.05, 3.0, 40)  # enough to track Isogai case A (Theodorsen: 2e-9 from 200 samples)


def flat_plate_qhat(section, mach, omega_bar, n=None):
    """Qhat (31) of the flat plate at Mach `mach` about the section's elastic axis, shape (len(omega_bar), 2, 2).

    The compressible counterpart of core.typical_section.theodorsen_qhat: [[-cl_h, -cl_alpha], [cm_h, cm_alpha]],
    per unit h/c and per radian, moment and pitch about x_ea = (1 + a)/2 chords.
    """
    wb = np.atleast_1d(np.asarray(omega_bar, dtype=float))
    c = flat_plate_coefficients(mach, wb, axis=section.elastic_axis, n=n)
    return qhat_from_coefficients(c["cl_h"], c["cl_alpha"], c["cm_h"], c["cm_alpha"])


def flat_plate_flutter(mach, section=None, omega_bar=OMEGA_SAMPLES, n=None, rtol=1e-6):
    """V-g flutter point (core.typical_section.vg_flutter_refined) with flat-plate aerodynamics at Mach `mach`.

    section: a TypicalSection (default Isogai's case A, PRESETS["isogai-a"]); omega_bar: the V-g samples (the
    crossing is then refined by Brent's method on the aerodynamics themselves). Returns a VgResult.
    """
    s = PRESETS["isogai-a"] if section is None else section
    return vg_flutter_refined(s, lambda w: flat_plate_qhat(s, mach, w, n), omega_bar, rtol)


def isogai_flat_plate_boundary(machs=ISOGAI_MACHS, n=None):
    """Isogai case A flutter boundary with flat-plate aerodynamics, one V-g solution per Mach number.

    Returns a dict of float arrays: mach, speed_index (u_bar / sqrt(mu)), frequency_ratio (omega / omega_alpha),
    reduced_velocity (u_bar), omega_bar (at flutter); NaN where V-g finds no crossing in the sampled range.
    """
    machs = np.atleast_1d(np.asarray(machs, dtype=float))
    res = [flat_plate_flutter(m, n=n) for m in machs]
    return {
        "mach": machs,
        "speed_index": np.array([r.speed_index for r in res]),
        "frequency_ratio": np.array([r.frequency_ratio for r in res]),
        "reduced_velocity": np.array([r.reduced_velocity for r in res]),
        "omega_bar": np.array([r.omega_bar for r in res]),
    }
