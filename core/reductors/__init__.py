"""Reduced-order models of the linearised unsteady flow (pyMOR style: one model class, one module per reductor).

* :mod:`.model`     -- :class:`FrequencyModel`, the small immutable frequency-domain system every reductor returns,
                       evaluated at many frequencies at once; its matrices for coupling to a structure.
* :mod:`.eigenmode` -- :func:`eigenmode_rom`, eigenmodes plus Nc static corrections with a complex shift,
                       equations (10)-(13), (28)-(30).
* :mod:`.arnoldi`   -- :func:`arnoldi_rom`, block Arnoldi-Ritz with a complex shift, equations (14)-(23).

Both reductors take the quadratic pencil of core/eigenmodes.py (A0, A1, A2 of equation (7)) and the right-hand
sides (b0, b1, b2) per motion; nothing here depends on how those were assembled.
"""
from .arnoldi import arnoldi_prefix, arnoldi_rom, block_krylov_basis
from .eigenmode import eigenmode_rom, error_factor, neglected_mode_bound
from .model import (
           AeroRows,
           Descriptor,
           FrequencyModel,
           as_feedthrough,
           as_rhs,
           load_model,
           model_bytes,
           output_map,
)

__all__ = ["FrequencyModel", "Descriptor", "AeroRows", "as_rhs", "as_feedthrough", "output_map", "arnoldi_rom", "arnoldi_prefix",
           "block_krylov_basis", "eigenmode_rom", "error_factor", "neglected_mode_bound", "model_bytes", "load_model"]
