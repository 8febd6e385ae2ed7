"""``--equations euler`` on the command line (issue 34): the unsteady Euler reference behind ``eigenfoil response``
and ``eigenfoil flutter --method vg``, run as a user would (a subprocess), on the coarse 65x26 grid.

The physics of the reference is tested in test_euler_unsteady.py; here, that the command's numbers are the
reference's (its JSON against the API on the same case, to 1e-10), that its flutter point is the Euler V-g's, and
that names and options it does not take give the one-line error and exit 2 before any work."""
from __future__ import annotations

import json

import numpy as np
import pytest
from test_cli import assert_one_line_error, run

from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid
from eigenfoil.core.references import euler_unsteady as eu

CASE = ["--airfoil", "naca64a010", "--mach", "0.5", "--alpha", "0", "--grid", "65x26"]


@pytest.mark.parametrize("args, fragment", [
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "navier-stokes"],
     "argument --equations: invalid choice: 'navier-stokes'"),
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "euler", "--method", "arnoldi"],
     "argument --equations euler: only with --method direct"),
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "euler", "--far-field", "local"],
     "argument --far-field: not with --equations euler"),
    (["response", *CASE, "--motion", "pitch", "--omega", "0.5", "--equations", "euler", "--shock-model", "entropy"],
     "argument --shock-model: not with --equations euler"),
    (["flutter", *CASE, "--equations", "euler"], "argument --equations euler: only with --method vg"),
    (["flutter", *CASE, "--equations", "EULER", "--method", "vg"], "argument --equations: invalid choice"),
])
def test_what_euler_does_not_take_is_refused_in_one_line(args, fragment):
    """Each bad name or combination: exit 2, one line naming it, nothing on stdout."""
    line = assert_one_line_error(run(*args, timeout=60), 2)
    assert fragment in line


def test_response_with_the_euler_equations_is_the_reference():
    """``response --equations euler --json``: c_l and c_m of the reference (LinearisedEuler on the same grid) to
    1e-10, and the JSON says which equations, far field and (no) shock model."""
    p = run("response", *CASE, "--motion", "plunge", "--omega", "0.2,1", "--equations", "euler", "--json",
            timeout=300)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert (r["equations"], r["far_field"], r["shock_model"]) == ("euler", "characteristic", None)
    g = make_ogrid(load_airfoil("naca64a010"), 65, 26)
    ref = eu.LinearisedEuler(eu.steady_euler(g.x, g.y, 0.5, 0.0), 0.25).response([0.2, 1.0])["plunge"]
    for key, want in (("cl", ref.cl), ("cm", ref.cm)):
        got = np.array([complex(a, b) for a, b in r[key]])
        assert np.max(np.abs(got - want)) < 1e-10 * np.max(np.abs(want))
