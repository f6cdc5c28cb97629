"""Every size a user can ask for, bounded, in one table: the CLI's and the dashboard's.

Each bound keeps one request within about a minute of one core and well under 100 MB,
or is a hard fact (a TCP port); its docstring says which. A request outside a bound
is refused before any work, with the bound in the message::

    redundancy-lab sweep: error: --samples must be between 2 and 20001, got 10000000

Times quoted are for Task 1 on one core of the development machine (first-import
compilation excluded); they are the reason for the bound, not a promise.

This module imports nothing heavy, so it can be read before numpy loads.
"""

from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class Limit:
    """A closed interval [low, high] a user-given number must lie in."""

    low: float
    """Smallest allowed value."""
    high: float
    """Largest allowed value."""
    integer: bool = True
    """Whether the value is a count (an ``int``); otherwise any finite float in range."""

    def problem(self, value: float) -> str | None:
        """What is wrong with ``value`` ("must be between 2 and 20001, got 10000000"), or ``None``."""
        if not (isinstance(value, int) or math.isfinite(value)):
            return f"must be a finite number between {self._bound(self.low)} and {self._bound(self.high)}, got {value}"
        if self.low <= value <= self.high:
            return None
        return f"must be between {self._bound(self.low)} and {self._bound(self.high)}, got {self._shown(value)}"

    def _bound(self, v: float) -> str:
        return str(int(v)) if self.integer else f"{v:g}"

    @staticmethod
    def _shown(value: float) -> str:
        text = str(value) if isinstance(value, int) else f"{value:g}"
        return text if len(text) <= 40 else f"{text[:12]}…({len(text)} digits)"


SWEEP_SAMPLES = Limit(2, 20001)
"""μ samples of ``sweep`` (and of ``bench``'s timed sweep). 20001 samples over [−M_m, M_m] take ~0.2 s
and a few MB; the dashboard's session loader has the same bound. (10⁷ took 717 MB; 10¹² ran out of
memory.) A range far beyond M_m costs up to one step budget (~0.35 s) a shot: the sweep then shows
progress and stops on Ctrl-C."""
CATALOG_SAMPLES = Limit(3, 20001)
"""Initial μ grid of ``catalog`` (bisected where needed): 20001 take ~0.5 s on Task 1."""
NAIVE_SAMPLES = Limit(1, 60)
"""μ values of ``bench``'s naive baseline: one ``solve_ivp`` shot costs 0.15–0.8 s, so ≤ ~50 s."""
ITERATIONS = Limit(1, 10000)
"""``--max-iter`` of ``solve``/``lift``: one iteration is one or two shots (~1 ms), so ≤ ~20 s."""
CYCLES = Limit(1, 1000)
"""``local --cycles``: one cycle of eq. (18) plus the global solution's re-search costs ~30 ms at α = 1."""
GAIN = Limit(0.0, 100.0, integer=False)
"""``local --gain`` α of eq. (18). The null-space term relaxes at a rate ∝ α and DOP853 is explicit,
so its steps per cycle grow ∝ α once α dominates: α = 1000 costs ~9 s a cycle, α = 10⁶ hours.
At α = 100 a cycle costs ≤ ~1 s and the self-motion already settles within a small part of a cycle."""
CONTINUATION_STEPS = Limit(1, 10000)
"""``continue --steps`` per turn round the fiber: one step (predictor + corrector) costs ~5 ms."""
CONTINUATION_TURNS = Limit(-10.0, 10.0, integer=False)
"""``continue --turns``: a class's μ_f(s) repeats after one turn (or a few, if it changes class), so
ten turns either way show everything; the steps of all turns are bounded by :data:`CONTINUATION_POINTS`."""
CONTINUATION_POINTS = Limit(1, 20000)
"""``--steps`` × ``|--turns|`` of ``continue``: the points computed and stored, ≤ ~100 s."""
TRACK_STEPS = Limit(1, 10000)
"""``track --steps``: nominal continuation steps (each some 15–25 ms; halving adapts below it)."""
LIFT_STEPS = Limit(0, 10000)
"""``lift --steps`` of the continuation from source to target (0 skips it): ~5 ms a step."""
OPTIMUM_STEPS = Limit(8, 4096)
"""``optimize-start --steps`` round the fiber: ≥ 8 to see r(s) at all; ~8 ms a step, so ≤ ~35 s."""
PERIODIC_SEEDS = Limit(1, 1000)
"""``optimize-start --seeds`` (4 or more links): each seed's periodic solve takes 0.1–6 s."""
ATLAS_AXIS = Limit(1, 1000)
"""Values per axis of an ``atlas`` grid (``--radius A:B:N``): a 1000 × 1000 atlas is ~500 core-hours, far past
any laptop; the dataset's point index stays small in memory."""
ATLAS_WORKERS = Limit(1, 256)
"""``atlas --workers``: LocalCluster worker processes on this machine."""
ATLAS_CHUNK = Limit(1, 10000)
"""``atlas --chunk``: grid points per dask task (one point ~2 CPU s)."""
ATLAS_MAX_CHUNKS = Limit(1, 1_000_000)
"""``atlas --max-chunks``: stop after this many chunks (a later run resumes)."""
LINKS = Limit(3, 100)
"""Number of links: n ≥ 3 for redundancy on a planar task. A shot of a 100-link arm takes ~20 ms
and a Gauss–Newton iteration ~2n shots (~4 s), so beyond ~100 links a search of a few iterations
takes minutes and its n×(n−2) null-space basis fills the output."""
HOMOTOPY_CLASS = Limit(-1000, 1000)
"""``--class K``: a winding number round the stretched configuration. Task 1's periodic solutions
have classes −2..2 (μ up to ±3 M_m); no cycle of a bounded-speed solution winds a thousand times,
and the bound keeps a 300-digit K out of the messages."""
LENGTH = Limit(1e-3, 1e3, integer=False)
"""Link lengths and the circle radius R, in the paper's length unit (its arm is 3, 2.5, 2; R = 1).
Six decades cover any arm in sensible units; far outside them J Jᵀ overflowed (lengths 1e150) and
the tolerances tied to l₁ + … + lₙ meet the resolution of a float."""
COORDINATE = Limit(-1e4, 1e4, integer=False)
"""The circle centre C, same unit: |C| beyond the longest reach (20 links × 1000) is never in the
workspace; the bound only keeps the arithmetic of the workspace check finite."""
MASS = Limit(1e-3, 1e3, integer=False)
"""Point masses m₁..mₙ (the paper's are 1): mass ratios up to 10⁶ keep the mass matrix M of the
kinetic cost (eq. 10) well conditioned."""
WEIGHT = Limit(1e-6, 1e6, integer=False)
"""``--weights`` (the diagonal of W) and every |entry| of ``--weight-matrix``: twelve decades;
the core also refuses a W whose condition number exceeds 1e8 (J_W⁺ then loses the digits the
1e-10 closure needs)."""
RHO = Limit(-1e4, 1e4, integer=False)
"""``--rho`` ρ of the potential term ρ g (eq. 6). Both potentials are O(1)–O(100) on sensible arms
(w = M_m is 15 on Task 1; an obstacle's φ is 1 on its rim), against a velocity part of a few
units: |ρ| = 10⁴ already makes the potential dominate by four decades, and the ODE stiffens
(steps grow ∝ √|ρ|) so a shot then takes up to the step budget."""
OBSTACLES = Limit(1, 32)
"""Number of ``--obstacle`` discs: each adds n segment-to-disc distances to every right-hand
side (~3 % of a velocity shot per disc for 3 links), so 32 discs cost ~2x a shot."""
OBSTACLE_RADIUS = Limit(1e-3, 1e3, integer=False)
"""An obstacle's radius, in the arm's length unit (as :data:`LENGTH`); it must be positive."""
MU = Limit(-1e6, 1e6, integer=False)
"""rad/s, any μ typed (``--mu0``, ``--mu-min``, ``--mu-max``); Task 1's M_m is 15. A shot's work grows
with |μ| (1 ms at 15, 0.3 s at 1000) up to the integrator's step budget (~0.35 s: beyond ~2000 every
shot ends "too many integration steps"), so this bound does not bound the work, the step budget and
the sample counts do; it keeps μ's arithmetic finite (±1e308 overflowed the sweep's grid)."""
ANGLE = Limit(-1000.0, 1000.0, integer=False)
"""rad, any typed joint angle (``--theta0``, ``--theta1``, ``--home``, …). Angles count modulo 2π;
at 1000 rad a float still resolves 1e-13 rad, well below the 1e-10 the solutions close to, while
at 1e17 its spacing exceeds 2π and the angle means nothing (1e308 overflowed the inverse kinematics)."""
TASK_FREQUENCY = Limit(1, 64)
"""``--task lissajous`` P and Q: the task then has max(P, Q) harmonics, each ~4 % of a 3R shot
(``core._task.HARMONICS_MAX``), and the motion's speed grows ∝ max(P, Q), so do its integration steps."""
CSV_BYTES = Limit(1, 2_000_000)
"""Size of a ``--task csv:PATH`` file (bytes): 2 MB hold ~100 000 rows of three numbers."""
CSV_ROWS = Limit(8, 100_000)
"""Rows of a ``--task csv:PATH`` file (the last repeats the first): the Fourier fit of 100 000 rows
by up to 64 harmonics takes ~0.2 s; fewer than 8 rows do not describe a path."""
PORT = Limit(0, 65535)
"""``--port`` of the dashboard: a TCP port (0 lets the system pick a free one)."""
START_ROUNDING = 0.01
"""rad. A typed θ(t₀) whose tip misses the start point is projected onto the start fiber when the
miss is at most what an error of this size in every angle could cause, 0.01·Σⱼ j·lⱼ (0.14 for
Task 1's arm): twice the worst case of angles rounded to two decimals (error ≤ 0.005 rad each,
moving the tip by ≤ 0.005 × the distance from that joint to the tip). A start farther off is a
different start, and is refused."""


DASHBOARD: dict[str, Limit] = {
    "radius": Limit(0.05, 4.0, integer=False),
    "center": Limit(-8.0, 8.0, integer=False),
    "lengths": Limit(0.05, 10.0, integer=False),
    "masses": Limit(0.01, 100.0, integer=False),
    "samples": Limit(101, 4001),
    "max_iter": Limit(1, 5000),
    "mu0": Limit(-1e6, 1e6, integer=False),
    "links": Limit(3, 4),
    "rho": Limit(-100.0, 100.0, integer=False),
    "obstacles": Limit(0, OBSTACLES.high),
    "obstacle_xy": Limit(-12.0, 12.0, integer=False),
    "obstacle_radius": Limit(0.05, 4.0, integer=False),
}
"""The dashboard's inputs, the same for its controls, its engine and its session loader. Tighter than
the CLI's: a slider must answer within a blink (a 4001-sample sweep takes ~0.1 s), and the sliders'
ranges cover the paper's arm and tasks around it. ``links``: 3 (the paper's arm) or 4, whose μ-plane heat map
(a 31² grid, then the 51² catalog) still answers a slider within a second; 5 links would need a 3-D μ box.
ρ to ±100: the potential then dominates the
velocity part by two decades; measured on Task 1 (251 samples), every shot succeeds at ρ = ±100 with
either potential and a disc off the arm (0.03–0.5 s), while a disc over the start arm at ρ = 100 took
1.7 s and 3 % of the shots ended at the step budget (shown as gaps). The discs as the CLI's (at most
32), their centres within the grid of the 3D view, radii as R's."""
