"""The project's conventions, spelled once (docs/conventions.md states them in full).

* Lengths in chords (leading edge at (0, 0), trailing edge at (1, 0)), speeds in free-stream speed, density in
  free-stream density, time in c/V.
* Reduced frequency omega_bar = omega c / V (chord based; k = omega b / V = omega_bar / 2), time factor exp(+j w t);
  the Laplace variable of the pencil is lam = j omega_bar.
* Inputs, in this order: MOTIONS -- plunge h positive down (per unit h/c), pitch alpha positive nose-up (per radian)
  about the pitch axis x_p (chords from the leading edge).
* Outputs, in this order: OUTPUTS -- c_l positive up (normal to the free stream), c_m positive nose-up about the
  pitch axis; reference length c. Unsteady coefficients are complex amplitudes per unit motion.
* Reduced-order methods: ROM_METHODS, with the older spellings of ROM_ALIASES accepted everywhere.
* Far fields of the unsteady flow: FAR_FIELDS, the first the default -- "layer" (the absorbing layer beyond the outer
  circle, core.absorbing_layer) and "local" (the one-way condition on the outer circle itself, core.far_field) --
  except for analyses that compute every eigenmode of a region of the complex plane, whose default is
  EIGEN_FAR_FIELD ("local": the layer's own modes would crowd such a region).
"""
from __future__ import annotations

__all__ = ["MOTIONS", "OUTPUTS", "ROM_METHODS", "ROM_ALIASES", "ROM_NAMES", "rom_method", "FAR_FIELDS", "EIGEN_FAR_FIELD", "far_field_name"]

MOTIONS = ("plunge", "pitch")
OUTPUTS = ("cl", "cm")
#: Reduced-order models of the airfoil loads: eigenmodes with static corrections (equations (10)-(13), (28)-(30))
#: and block Arnoldi-Ritz vectors ((14)-(23)).
ROM_METHODS = ("eigen", "arnoldi")
ROM_ALIASES = {"eigenmode": "eigen", "eigenmodes": "eigen", "arnoldi-ritz": "arnoldi"}
ROM_NAMES = {"eigen": "Eigenmodes + static corrections", "arnoldi": "Arnoldi-Ritz"}


def rom_method(name: str) -> str:
    """The canonical name of a reduced-order method (ROM_METHODS) from it or one of its aliases; ValueError else."""
    key = ROM_ALIASES.get(str(name).lower(), str(name).lower())
    if key not in ROM_METHODS:
        raise ValueError(f"unknown reduced-order model {name!r}: choose {' or '.join(ROM_METHODS)}")
    return key


#: Far fields of the linearised unsteady flow, the default first.
FAR_FIELDS = ("layer", "local")
#: The default far field of the analyses that compute every eigenmode in a region (the eigen command, the eigenmode
#: model, recordings and the explorer, which show spectra): the absorbing layer adds four auxiliary unknowns per layer
#: element whose eigenvalues lie on and near the negative real axis from -0.1 to about -4.7, hundreds of them within
#: |lambda - 0.5j| < 0.8 on 33 x 13 already (the paper's ROM1 circle), so that a region near the origin holds mostly
#: the layer's modes. Also the response's fixed-shift Arnoldi-Ritz models (about 0.5 + 0.5j over 0..2) use it: with
#: the layer their error below omega_bar 0.2 grew tenfold (NACA 64A010 M 0.79, 37 and 73 states). The flutter
#: models, whose shift is tuned to the flutter frequency, and the direct response use the layer.
EIGEN_FAR_FIELD = "local"


def far_field_name(name: str) -> str:
    """The far field named ``name`` (one of FAR_FIELDS, any case); ValueError else."""
    key = str(name).lower()
    if key not in FAR_FIELDS:
        raise ValueError(f"unknown far field {name!r}: choose {' or '.join(FAR_FIELDS)}")
    return key
