
import pytest


from eigenfoil.core.geometry import load_airfoil
from eigenfoil.core.grid import make_ogrid
from eigenfoil.core import steady


@pytest.fixture(scope="session")
def naca0012():
    return load_airfoil("naca0012")


@pytest.fixture(scope="session")
def grid_default(naca0012):
    return make_ogrid(naca0012)


@pytest.fixture(scope="session")
def disc_default(grid_default):
    return steady.discretise(grid_default)


@pytest.fixture(scope="session")
def incompressible(grid_default, disc_default):
    return steady.solve_steady(grid_default, 0.05, 2.0, disc=disc_default)


@pytest.fixture(scope="session")
def subsonic(grid_default, disc_default):
    return steady.solve_steady(grid_default, 0.5, 2.0, disc=disc_default)


@pytest.fixture(scope="session")
def transonic_sym(grid_default, disc_default):
    return steady.solve_steady(grid_default, 0.8, 0.0, disc=disc_default)
