"""Headless numerics of redundancy-lab: globally optimal redundancy resolution.

The method of the paper "A study on the optimal redundancy resolution of a kinematically
redundant manipulator": minimise r = ∫p dt along a cyclic end-effector circle; the
Euler–Lagrange condition (eqs. 10, 11) is a second-order ODE in θ; the initial joint velocity θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17) is
searched for the μ that closes the cycle, θ(t₁) = θ(t₀) (eqs. 20–22).

This package never imports viser or plotly.
"""

from ._arm import Arm
from ._catalog import Catalog, Trap, catalog
from ._catalog import Solution as CatalogSolution
from ._catalog_nd import CatalogND, SeedOutcomes, SolutionND, catalog_nd
from ._common import COST_UNITS, cost_unit, wrap_angle
from ._continuation import Continuation, ContinuationPoint, Lift, continue_class, lift
from ._errors import RedundancyError
from ._fiber import FiberCurve, fiber_coordinate, fiber_curve, fiber_points, start_on_fiber
from ._homotopy import HomotopyClass, homotopy_class
from ._local import LocalRun, LocalVersusGlobal, compare, local_scheme
from ._optimum import PeriodicOptimum, optimize_start
from ._paper import PAPER, PaperExample
from ._problem import COSTS, Cost, Problem, start_configuration
from ._search import METHODS, STALL_KINDS, SearchResult, SearchStep, search
from ._shoot import Cancelled, Shot, Shots, Sweep, cost_along, shoot, shoot_many, sweep, trajectory
from ._task import CircleTask

__all__ = [
    "COSTS",
    "COST_UNITS",
    "METHODS",
    "PAPER",
    "STALL_KINDS",
    "Arm",
    "Cancelled",
    "Catalog",
    "CatalogND",
    "CatalogSolution",
    "CircleTask",
    "Continuation",
    "ContinuationPoint",
    "Cost",
    "FiberCurve",
    "HomotopyClass",
    "Lift",
    "LocalRun",
    "LocalVersusGlobal",
    "PaperExample",
    "PeriodicOptimum",
    "Problem",
    "RedundancyError",
    "SearchResult",
    "SearchStep",
    "SeedOutcomes",
    "Shot",
    "Shots",
    "SolutionND",
    "Sweep",
    "Trap",
    "catalog",
    "catalog_nd",
    "compare",
    "continue_class",
    "cost_along",
    "cost_unit",
    "fiber_coordinate",
    "fiber_curve",
    "fiber_points",
    "homotopy_class",
    "lift",
    "local_scheme",
    "optimize_start",
    "search",
    "shoot",
    "shoot_many",
    "start_configuration",
    "start_on_fiber",
    "sweep",
    "trajectory",
    "wrap_angle",
]
