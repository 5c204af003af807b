"""Shared fixtures: the built-in robot and small grids that keep the suite at seconds."""

import pytest

import cablespace

#: The paper's reduced single candidates (120 960 arrangements with the default robot).
REDUCED = ["R1", "R6", "R11"]


@pytest.fixture(scope="session")
def robot() -> cablespace.Robot:
    return cablespace.Robot.preset("ls2n-psw")


@pytest.fixture(scope="session")
def reduced_result(robot: cablespace.Robot) -> cablespace.SearchResult:
    """The paper's reduced search on a 2×2 slice (4 points): about a second."""
    return robot.search(divisions="1,1,0", single_candidates=REDUCED)
