"""``--equations euler`` on the command line (issue 34): the unsteady Euler reference behind ``eigenfoil response``
and ``eigenfoil flutter --method vg``, run as a user would (a subprocess).

The machinery of the reference is tested in test_euler_unsteady.py; here, that names and options it does not take
give the one-line error and exit 2 before any work, and that the command's flutter point at M 0.5 (no shock: the
Euler equations and the full potential describe the same flow) is the full potential's V-g on the same case."""
from __future__ import annotations

import json

import numpy as np
import pytest
from test_cli import assert_one_line_error, run

from eigenfoil.core.aeroelastic import vg_from_direct
from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid
from eigenfoil.core.references import euler_unsteady as eu
from eigenfoil.core.steady import solve_steady
from eigenfoil.core.typical_section import PRESETS
from eigenfoil.core.unsteady import linearise

CASE = ["--airfoil", "naca64a010", "--mach", "0.5", "--alpha", "0"]


@pytest.mark.parametrize("args, fragment", [
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "navier-stokes"],
     "argument --equations: invalid choice: 'navier-stokes'"),
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "euler", "--method", "arnoldi"],
     "argument --equations euler: only with --method direct"),
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "euler", "--far-field", "local"],
     "argument --far-field: not with --equations euler"),
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "euler", "--shock-model", "entropy"],
     "argument --shock-model: not with --equations euler"),
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "euler", "--grid", "65x26"],
     "argument --grid: --equations euler needs at least 129 nodes around"),
    (["flutter", *CASE, "--equations", "euler"], "argument --equations euler: only with --method vg"),
    (["flutter", *CASE, "--equations", "EULER", "--method", "vg"], "argument --equations: invalid choice"),
])
def test_what_euler_does_not_take_is_refused_in_one_line(args, fragment):
    """Each bad name or combination: exit 2, one line naming it, nothing on stdout."""
    line = assert_one_line_error(run(*args, timeout=60), 2)
    assert fragment in line


@pytest.mark.slow
def test_euler_flutter_at_m05_is_the_full_potentials():
    """``flutter --method vg --equations euler --json`` on NACA 64A010, M 0.5, alpha 0, 129x51, Isogai case A: the
    reference solves on its own grid (129 around, the same wall spacing, to REFERENCE_RADIUS chords) and its speed
    index is the full potential's V-g (layer, 129x51) within 2 % (measured +0.5 %), its frequency ratio within 3 %;
    the JSON names the equations, the far field and the reference's grid."""
    p = run("flutter", *CASE, "--method", "vg", "--equations", "euler", "--omega", "0.1:0.6:8", "--json", timeout=900)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    nj, _ = eu.reference_shape(51)
    assert (r["equations"], r["far_field"], r["shock_model"]) == ("euler", "characteristic", None)
    assert r["grid"] == [129, nj] and r["radius"] == eu.REFERENCE_RADIUS
    section = PRESETS["isogai-a"]
    flow = solve_steady(make_ogrid(load_airfoil("naca64a010"), 129, 51), 0.5, 0.0)
    fp = vg_from_direct(linearise(flow, section.elastic_axis), section, np.geomspace(0.02, 2.0, 48))
    assert abs(r["speed_index"] / fp.speed_index - 1) < 0.02
    assert abs(r["frequency_ratio"] / fp.frequency_ratio - 1) < 0.03
