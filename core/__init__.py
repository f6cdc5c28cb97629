"""Headless numerics of redundancy-lab: globally optimal redundancy resolution.

The method of the paper (``shared/000_630aea0367172439.txt``): minimise r = ∫p dt
along a cyclic end-effector circle; the Euler–Lagrange condition (eqs. 10, 11) is a
second-order ODE in θ; the initial joint velocity θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17) is
searched for the μ that closes the cycle, θ(t₁) = θ(t₀) (eqs. 20–22).

This package never imports viser or plotly.
"""

from ._arm import Arm
from ._errors import RedundancyError
from ._problem import COSTS, Cost, Problem, start_configuration
from ._search import METHODS, SearchResult, SearchStep, search
from ._shoot import Cancelled, Shot, Shots, Sweep, shoot, shoot_many, sweep, trajectory
from ._task import CircleTask

__all__ = [
    "COSTS",
    "METHODS",
    "Arm",
    "Cancelled",
    "CircleTask",
    "Cost",
    "Problem",
    "RedundancyError",
    "SearchResult",
    "SearchStep",
    "Shot",
    "Shots",
    "Sweep",
    "search",
    "shoot",
    "shoot_many",
    "start_configuration",
    "sweep",
    "trajectory",
]
