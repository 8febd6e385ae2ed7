"""Independent references for the tests and the validation tables: they share no code with the solver.

* :mod:`.classical`    -- Theodorsen's incompressible flat plate and the tabulated compressible flat plate (Possio,
                          M = 0.5), in the project's conventions.
* :mod:`.panel_method` -- an incompressible frequency-domain panel method for thick symmetric airfoils.
* :mod:`.flat_plate`   -- the compressible flat plate (Possio's integral equation, Glauert-series collocation).
* :mod:`.flat_plate_flutter` -- typical-section V-g flutter (Isogai case A) with those aerodynamics.
* :mod:`.euler`        -- a steady 2-D Euler finite-volume solver (JST) on the same O-grid, for the shock models.
* :mod:`.euler_unsteady` -- that solver's residual on the rigidly moving grid, time-linearised (complex steps, one
                          sparse LU per frequency) and time-marched (dual time stepping), with V-g flutter.
"""
from .classical import (
    COEFFICIENTS,
    interpolate_coefficients,
    possio_m05,
    theodorsen,
    theodorsen_coefficients,
)

__all__ = ["COEFFICIENTS", "theodorsen", "theodorsen_coefficients", "possio_m05", "interpolate_coefficients"]
