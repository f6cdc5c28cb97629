"""The truly periodic optimum of one homotopy class: θ(t₀) free along its fiber.

The paper fixes θ(t₀) and only asks θ(t₁) = θ(t₀). Moving θ(t₀) along the start fiber
until r is least also makes θ̇ periodic, so the solution repeats cycle after cycle.
"""

from redundancy_lab.core import PAPER, Problem, optimize_start, start_configuration

arm, task = PAPER.arm(), PAPER.task()
problem = Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab), cost="velocity")

opt = optimize_start(problem, 0)
best, given = opt.optimum.point.solution, opt.given.solution
print(f"class {opt.homotopy_class.value}: θ₀* = {best.theta0.round(5)}, r* = {best.r:.6f}")
print(f"  from the given start r = {given.r:.6f}; ‖θ̇(t₁) − θ̇(t₀)‖ at the optimum = {best.velocity_mismatch:.1e}")
print(f"  closure after 5 periods: {opt.closure_error_5:.1e} rad")
