"""List every periodic solution from one start: the homotopy classes of Task 1.

The catalog lifts E(μ) over μ ∈ [−M_m, M_m] (the paper's Fig. 2) so that no root is missed
between samples, refines each root, and names its homotopy class: the winding number of
the (θ₃, θ₂) loop around the stretched configuration.
"""

from redundancy_lab.core import PAPER, Problem, catalog, start_configuration

arm, task = PAPER.arm(), PAPER.task()
problem = Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab), cost="velocity")

cat = catalog(problem)
print(f"{len(cat.solutions)} periodic solutions, {len(cat.traps)} traps of the paper's search")
for found in sorted(cat.solutions, key=lambda s: s.solution.r):
    sol = found.solution
    print(f"  class {sol.homotopy_class.value:+d}: μ_f = {sol.mu[0]:9.5f}, r = {sol.r:8.4f}, E = {sol.E:.1e}")
