"""Headless numerics of redundancy-lab: globally optimal redundancy resolution.

The method of the paper (``shared/000_630aea0367172439.txt``): minimise r = ∫p dt
along a cyclic end-effector circle; the Euler–Lagrange condition (eqs. 10, 11) is a
second-order ODE in θ; the initial joint velocity θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17) is
searched for the μ that closes the cycle, θ(t₁) = θ(t₀) (eqs. 20–22).

This package never imports viser or plotly.
"""

from ._arm import Arm
from ._catalog import Catalog, Trap, catalog
from ._catalog import Solution as CatalogSolution
from ._continuation import Continuation, ContinuationPoint, Lift, continue_class, lift
from ._errors import RedundancyError
from ._fiber import FiberCurve, fiber_coordinate, fiber_curve, fiber_points, start_on_fiber
from ._homotopy import HomotopyClass, homotopy_class
from ._local import LocalRun, LocalVersusGlobal, compare, local_scheme
from ._local_cycle import LimitCycle, local_limit_cycle
from ._optimum import PeriodicOptimum, optimize_start
from ._problem import COSTS, Cost, Problem, start_configuration
from ._search import METHODS, SearchResult, SearchStep, search
from ._shoot import Cancelled, Shot, Shots, Sweep, cost_along, shoot, shoot_many, sweep, trajectory
from ._task import CircleTask

__all__ = [
    "COSTS",
    "METHODS",
    "Arm",
    "Cancelled",
    "Catalog",
    "CatalogSolution",
    "CircleTask",
    "Continuation",
    "ContinuationPoint",
    "Cost",
    "FiberCurve",
    "HomotopyClass",
    "Lift",
    "LimitCycle",
    "LocalRun",
    "LocalVersusGlobal",
    "PeriodicOptimum",
    "Problem",
    "RedundancyError",
    "SearchResult",
    "SearchStep",
    "Shot",
    "Shots",
    "Sweep",
    "Trap",
    "catalog",
    "compare",
    "continue_class",
    "cost_along",
    "fiber_coordinate",
    "fiber_curve",
    "fiber_points",
    "homotopy_class",
    "lift",
    "local_limit_cycle",
    "local_scheme",
    "optimize_start",
    "search",
    "shoot",
    "shoot_many",
    "start_configuration",
    "start_on_fiber",
    "sweep",
    "trajectory",
]
