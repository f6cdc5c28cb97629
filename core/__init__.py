"""Headless numerics of redundancy-lab: globally optimal redundancy resolution.

The method of the paper "A study on the optimal redundancy resolution of a kinematically
redundant manipulator": minimise r = ∫p dt along a cyclic end-effector circle; the
Euler–Lagrange condition (eqs. 10, 11) is a second-order ODE in θ; the initial joint velocity θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17) is
searched for the μ that closes the cycle, θ(t₁) = θ(t₀) (eqs. 20–22).

This package never imports viser or plotly.
"""

from ._arm import Arm
from ._atlas import STATUSES as ATLAS_STATUSES
from ._atlas import (
    AtlasFold,
    AtlasOptimum,
    AtlasPoint,
    AtlasStart,
    FoldSearch,
    atlas_point,
    folds_between,
    warm_kernels,
    workspace_status,
)
from ._blend import BLEND as TRACK_BLEND
from ._blend import blend_tasks, series_task
from ._cache import cache_notes
from ._catalog import DEFAULT_SAMPLES as CATALOG_SAMPLES
from ._catalog import ROOT_TOLERANCE, Catalog, Trap, catalog
from ._catalog import Solution as CatalogSolution
from ._catalog_nd import CatalogND, SeedOutcomes, SolutionND, catalog_grid, catalog_nd
from ._clearance import link_clearance, link_ends, link_inside, obstacle_hits, segment_inside
from ._common import COST_UNITS, cost_unit, wrap_angle
from ._continuation import CORRECTOR_TOLERANCE, Continuation, ContinuationPoint, Lift, LiftEnd, continue_class, lift
from ._cost import COST_KINDS, POTENTIALS, CostSpec, weight_from
from ._errors import RedundancyError
from ._fiber import FiberCurve, critical_distances, fiber_coordinate, fiber_curve, fiber_points, start_on_fiber
from ._homotopy import HomotopyClass, homotopy_class
from ._local import GRADIENTS, LocalRun, LocalVersusGlobal, compare, local_scheme
from ._local_cycle import LimitCycle, local_limit_cycle
from ._optimum import SCAN_STEPS, FiberPoint, PeriodicOptimum, optimize_scanned
from ._optimum_classes import ClassOptima, optimize_classes, optimize_start, scan_classes
from ._paper import PAPER, PaperExample
from ._periodic import PeriodicSolve, solve_periodic
from ._periodic_nd import PeriodicSetND, PeriodicSolveND, periodic_solutions_nd, solve_periodic_nd
from ._preview import PreviewSweep, preview_sweep, previewable
from ._problem import COSTS, Cost, Problem, start_configuration
from ._reference import reference_shoot
from ._search import METHODS, STALL_KINDS, SearchResult, SearchStep, search
from ._shoot import (
    Cancelled,
    Shot,
    Shots,
    Sweep,
    cost_along,
    cost_parts,
    cost_rate,
    potential_along,
    shoot,
    shoot_many,
    sweep,
    trajectory,
)
from ._solution import PeriodicSolution
from ._task import FAMILIES, TIME_LAWS, CircleTask, Task, as_circle
from ._tolerance import ErrorEstimate, ToleranceModel, error_estimate
from ._track import AT_FOLD as TRACK_AT_FOLD
from ._track import CORRECTOR_TOLERANCE as TRACK_TOLERANCE
from ._track import PARAMS as TRACK_PARAMS
from ._track import Track, TrackEvent, TrackPoint, track
from ._warm import STAGES as COMPILE_STAGES

__all__ = [
    "ATLAS_STATUSES",
    "CATALOG_SAMPLES",
    "COMPILE_STAGES",
    "CORRECTOR_TOLERANCE",
    "COSTS",
    "COST_KINDS",
    "COST_UNITS",
    "FAMILIES",
    "GRADIENTS",
    "METHODS",
    "PAPER",
    "POTENTIALS",
    "ROOT_TOLERANCE",
    "SCAN_STEPS",
    "STALL_KINDS",
    "TIME_LAWS",
    "TRACK_AT_FOLD",
    "TRACK_BLEND",
    "TRACK_PARAMS",
    "TRACK_TOLERANCE",
    "Arm",
    "AtlasFold",
    "AtlasOptimum",
    "AtlasPoint",
    "AtlasStart",
    "Cancelled",
    "Catalog",
    "CatalogND",
    "CatalogSolution",
    "CircleTask",
    "ClassOptima",
    "Continuation",
    "ContinuationPoint",
    "Cost",
    "CostSpec",
    "ErrorEstimate",
    "FiberCurve",
    "FiberPoint",
    "FoldSearch",
    "HomotopyClass",
    "Lift",
    "LiftEnd",
    "LimitCycle",
    "LocalRun",
    "LocalVersusGlobal",
    "PaperExample",
    "PeriodicOptimum",
    "PeriodicSetND",
    "PeriodicSolution",
    "PeriodicSolve",
    "PeriodicSolveND",
    "PreviewSweep",
    "Problem",
    "RedundancyError",
    "SearchResult",
    "SearchStep",
    "SeedOutcomes",
    "Shot",
    "Shots",
    "SolutionND",
    "Sweep",
    "Task",
    "ToleranceModel",
    "Track",
    "TrackEvent",
    "TrackPoint",
    "Trap",
    "as_circle",
    "atlas_point",
    "blend_tasks",
    "cache_notes",
    "catalog",
    "catalog_grid",
    "catalog_nd",
    "compare",
    "continue_class",
    "cost_along",
    "cost_parts",
    "cost_rate",
    "cost_unit",
    "critical_distances",
    "error_estimate",
    "fiber_coordinate",
    "fiber_curve",
    "fiber_points",
    "folds_between",
    "homotopy_class",
    "lift",
    "link_clearance",
    "link_ends",
    "link_inside",
    "local_limit_cycle",
    "local_scheme",
    "obstacle_hits",
    "optimize_classes",
    "optimize_scanned",
    "optimize_start",
    "periodic_solutions_nd",
    "potential_along",
    "preview_sweep",
    "previewable",
    "reference_shoot",
    "scan_classes",
    "search",
    "segment_inside",
    "series_task",
    "shoot",
    "shoot_many",
    "solve_periodic",
    "solve_periodic_nd",
    "start_configuration",
    "start_on_fiber",
    "sweep",
    "track",
    "trajectory",
    "warm_kernels",
    "weight_from",
    "workspace_status",
    "wrap_angle",
]
