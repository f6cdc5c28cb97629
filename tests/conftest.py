"""Shared fixtures: the paper's arm, Task 1 and its two start configurations.

The exact starts are θ₁ = π/4 (solutions A, B) and θ₁ = −0.15π (C, D) on the elbow-up
branch (θ₃ < 0), as the README's Conventions state; the printed ones are rounded to 4–5 digits.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from redundancy_lab.core import PAPER, Arm, CircleTask, Problem, start_configuration

_SKIPPED_IN_CI: list[str] = []
"""Tests skipped while CI=true: CI installs every test dependency and Chromium, so a skip there is a failure."""


def _note_skip(report: pytest.CollectReport | pytest.TestReport) -> None:
    if report.skipped and os.environ.get("CI") == "true":
        reason = report.longrepr[-1] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        _SKIPPED_IN_CI.append(f"{report.nodeid}: {reason}")


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    _note_skip(report)


def pytest_collectreport(report: pytest.CollectReport) -> None:
    _note_skip(report)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if _SKIPPED_IN_CI and exitstatus == 0:
        print("\nCI=true, and tests were skipped (a missing dependency hides them):\n  " + "\n  ".join(_SKIPPED_IN_CI))
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


PAPER_LINKS = PAPER.lengths
PAPER_MASSES = PAPER.masses
THETA1_AB = PAPER.theta1_ab
THETA1_CD = PAPER.theta1_cd
PRINTED_THETA0_AB = (0.7854, -0.8488, -1.3143)
PRINTED_THETA0_CD = (-0.47124, 1.7875, -1.8734)


@pytest.fixture(scope="session")
def arm() -> Arm:
    """The paper's 3-link arm, l = (3, 2.5, 2), unit point masses."""
    return Arm.create(PAPER_LINKS, PAPER_MASSES)


@pytest.fixture(scope="session")
def task1() -> CircleTask:
    """Task 1: R = 1, C = 6."""
    return CircleTask.create(1.0, 6.0)


@pytest.fixture(scope="session")
def theta0_ab(arm: Arm, task1: CircleTask) -> np.ndarray:
    """Exact start configuration of solutions A and B."""
    return start_configuration(arm, task1, THETA1_AB, elbow="up")


@pytest.fixture(scope="session")
def theta0_cd(arm: Arm, task1: CircleTask) -> np.ndarray:
    """Exact start configuration of solutions C and D."""
    return start_configuration(arm, task1, THETA1_CD, elbow="up")


@pytest.fixture(scope="session")
def problem_ab(arm: Arm, task1: CircleTask, theta0_ab: np.ndarray) -> Problem:
    """Task 1 from the A/B start, velocity cost."""
    return Problem.create(arm, task1, theta0_ab)


@pytest.fixture(scope="session")
def problem_cd(arm: Arm, task1: CircleTask, theta0_cd: np.ndarray) -> Problem:
    """Task 1 from the C/D start, velocity cost."""
    return Problem.create(arm, task1, theta0_cd)


@pytest.fixture(scope="session")
def problem_ab_kinetic(arm: Arm, task1: CircleTask, theta0_ab: np.ndarray) -> Problem:
    """Task 1 from the A/B start, kinetic-energy cost."""
    return Problem.create(arm, task1, theta0_ab, cost="kinetic")
