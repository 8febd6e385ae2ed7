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
* Far fields of the unsteady flow: FAR_FIELDS, the first the one default of every command -- "layer" (the absorbing
  layer beyond the outer circle, core.absorbing_layer) and "local" (the one-way condition on the outer circle
  itself, core.far_field) -- and EIGEN_FAR_FIELD ("local"), taken with a note by the analyses that compute every
  eigenmode of a region of the complex plane, which cannot work on the layer (its own modes crowd such a region).
* Shock models of the steady full potential: SHOCK_MODELS, the first the default -- "vorticity" (the shocks'
  total-pressure loss convected downstream, the streams behind them at the isentropic pressure of the potential,
  core.entropy; since 2026-12-24 the default, nearest the Euler equations on average and in the worst case on every
  grid, and with a lift that does not depend on the trailing-edge cells, docs/validation.md), "entropy" (the same
  loss in an irrotational flow, the default from 2026-12-23) and "isentropic" (the paper's); their one-line
  descriptions SHOCK_MODEL_HELP.
* Size of the block Arnoldi-Ritz model: DEFAULT_STATES states unless told otherwise, at least MIN_STATES (its first
  block: b0, b1, b2 of each motion), checked by check_states everywhere (API, command line, explorer).
* Trailing edges: one whose base (Airfoil.te_thickness, chords) is at most SHARP_TE is sharp; a thicker base is blunt,
  closed by the grid at its midpoint (docs/validation.md: the non-isentropic models' lift then changes with the grid).
* Typical sections by name: SECTION_PRESETS (their parameters: core.typical_section.PRESETS).
* Free-stream Mach numbers: MIN_MACH < M < 1 (below MIN_MACH the flow is incompressible to round-off, and a^2 =
  1/M^2 swamps the residual).
* Remarks about an input that changes nothing but should be known (a coordinate file turned onto the x axis, a far
  field chosen for a method): warnings of class Note, one ``eigenfoil: note: ...`` line each on the command line.
* Ranges of values in one word (--mach, --omega): ``start:stop:count``, inclusive as numpy.linspace, the count an
  integer >= 2 (count_range) -- never a step.
"""
from __future__ import annotations

import math

__all__ = ["MOTIONS", "OUTPUTS", "ROM_METHODS", "ROM_ALIASES", "ROM_NAMES", "rom_method", "FAR_FIELDS", "EIGEN_FAR_FIELD",
           "far_field_name", "EQUATIONS", "SHOCK_MODELS", "SHOCK_MODEL_HELP", "count_range", "DEFAULT_STATES",
           "MIN_STATES", "check_states", "SECTION_PRESETS", "SHARP_TE", "MIN_MACH", "Note"]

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
#: The far field of the analyses that compute every eigenmode in a region (the eigen command, the eigenmode model,
#: recordings with their eigenmodes; the command line says so in a note line): the absorbing layer adds four
#: auxiliary unknowns per layer
#: element whose eigenvalues lie on and near the negative real axis from -0.1 to about -4.7, hundreds of them within
#: |lambda - 0.5j| < 0.8 on 33 x 13 already (the paper's ROM1 circle), so that a region near the origin holds mostly
#: the layer's modes. The other analyses take the layer, the one default (issue 38), the response's fixed-shift
#: Arnoldi-Ritz models too, though with the layer their error below omega_bar 0.2 grew tenfold (NACA 64A010 M 0.79,
#: 37 and 73 states: --far-field local gives the other); the flutter models, whose shift is tuned to the flutter
#: frequency, are as accurate with it.
EIGEN_FAR_FIELD = "local"
#: The flow equations of the unsteady commands, the default first: the project's full potential, or the Euler
#: equations of the reference (core.references.euler_unsteady: JST finite volumes on the same grid, the shocks
#: captured with their own entropy and vorticity, the characteristic far field).
EQUATIONS = ("full-potential", "euler")
#: Shock models of the steady full potential, the default first (core.entropy).
SHOCK_MODELS = ("vorticity", "entropy", "isentropic")
#: What each shock model is, in one sentence (the command line's and the explorer's help).
SHOCK_MODEL_HELP = ("vorticity (default): the shocks' total-pressure loss convected downstream, each stream behind a "
                    "shock slowed to the isentropic pressure of the potential (Crocco's vorticity across the layers); "
                    "entropy: that loss in an irrotational flow, with equal pressure at the trailing edge (its lift "
                    "depends on the trailing-edge cells); isentropic: the paper's full potential")


def far_field_name(name: str) -> str:
    """The far field named ``name`` (one of FAR_FIELDS, any case); ValueError else."""
    key = str(name).lower()
    if key not in FAR_FIELDS:
        raise ValueError(f"unknown far field {name!r}: choose {' or '.join(FAR_FIELDS)}")
    return key


# 121, not the paper's 37-73: about the fixed shift 0.5 + 0.5j the flutter point of NACA 64A010 (alpha 1, Isogai A,
# M 0.75 and 0.8) is within 0.035% of V-g of the direct response with 121 states, 0.14-0.64% with 73 and 2.1-3.5%
# with 37 (benchmarks/flutter.py agreement); the shift tuned to the flutter point (core.flutter_case) brings 37 states
# within 0.01%, but a fixed-shift model must cover the lightly damped far-field modes of transonic Mach numbers.
DEFAULT_STATES = 121
#: The smallest block Arnoldi-Ritz model: its first block, the starting vectors b0, b1, b2 of each motion (equations
#: (14)-(16)); a smaller one does not even hold the quasi-steady response of both motions.
MIN_STATES = 3 * len(MOTIONS)


def check_states(states) -> int:
    """The number of states of a block Arnoldi-Ritz model as an int; ValueError below MIN_STATES (the one message
    of that minimum, wherever a model size is given)."""
    k = int(states)
    if k < MIN_STATES:
        raise ValueError(f"an Arnoldi-Ritz model needs at least {MIN_STATES} states (one block: b0, b1, b2 of plunge "
                         f"and pitch), got {k}")
    return k

#: The names of core.typical_section.PRESETS, the default first (here, without numpy, for the command line's help).
SECTION_PRESETS = ("isogai-a", "theodorsen-check")
SHARP_TE = 1e-9  # chords: the largest trailing-edge base that counts as a sharp edge
#: The lowest free-stream Mach number solved: the incompressible limit is reached well above it (c_l of NACA 0012 at
#: 1 deg on 33x13 is the same to 4 digits at M 1e-3 and 1e-6), and at 1e-7 round-off already moves c_l by 2 %.
MIN_MACH = 1e-3


class Note(UserWarning):
    """A remark about an input that the command line prints as one ``eigenfoil: note: ...`` line on stderr (the
    work goes on): something was read or chosen differently from what the input may suggest."""


def count_range(spec: str, most: int, noun: str = "values") -> tuple[float, float, int]:
    """(start, stop, count) of ``start:stop:count`` (the values numpy.linspace(start, stop, count), stop included),
    the one reading of a:b:c of every option that takes a range (--mach, --omega). ValueError unless start and stop
    are finite, different numbers and count an integer 2..most; a third field that is not an integer (the step of an
    older --mach, e.g. 0.5:0.85:0.025) is refused, naming the count that step would have meant."""
    parts = spec.split(":")
    if len(parts) != 3:
        raise ValueError(f"expected start:stop:count, got {spec!r}")
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"start and stop of start:stop:count must be numbers, got {spec!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ValueError(f"start and stop of start:stop:count must be finite numbers, got {spec!r}")
    third = parts[2].strip()
    try:
        count = int(third)
    except ValueError:
        raise ValueError(f"the third field of start:stop:count is the number of {noun}, an integer >= 2, got "
                         f"{third!r}{_step_hint(parts, start, stop, third, most)}") from None
    if count < 2:
        raise ValueError(f"the count of start:stop:count must be at least 2, got {count} (give a single value alone, "
                         f"e.g. {parts[0].strip()})")
    if count > most:
        raise ValueError(f"at most {most} {noun}, got {count}")
    if start == stop:
        raise ValueError(f"start and stop of start:stop:count must differ, got {spec!r}")
    return start, stop, count


def _step_hint(parts, start: float, stop: float, third: str, most: int) -> str:
    """'; for steps of H write a:b:N' when the third field reads as a step that divides stop - start, else ''."""
    try:
        step = float(third)
    except ValueError:
        return ""
    if not (math.isfinite(step) and step > 0) or start == stop:
        return ""
    n = abs(stop - start) / step + 1
    if abs(n - round(n)) > 1e-6 or not 2 <= round(n) <= most:
        return ""
    return f" (for steps of {third} write {parts[0].strip()}:{parts[1].strip()}:{round(n)})"
