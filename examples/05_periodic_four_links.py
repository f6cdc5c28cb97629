"""A periodic solution of a four-link arm with θ(t₀) free on its two-dimensional fiber.

With four links μ has two components and the start fiber f⁻¹(x(t₀)) is a surface. The catalog
lists the solutions that close θ from the given start; the direct periodic solve moves the start
on the fiber until θ̇ closes too, which makes r stationary over the fiber.
"""

import numpy as np

from redundancy_lab.core import Arm, CircleTask, Problem, catalog, solve_periodic_nd, start_configuration

arm = Arm.create([3.0, 2.5, 2.0, 1.0])
task = CircleTask.create(radius=1.0, center=6.0)
problem = Problem.create(arm, task, start_configuration(arm, task, np.array([0.5, -0.5])))

cheapest = catalog(problem).solutions[0].solution  # closes θ from the given start, not θ̇
result = solve_periodic_nd(problem, cheapest.mu)
periodic = result.solution
print(f"from the given start: r = {cheapest.r:.6f}, ‖θ̇(t₁) − θ̇(t₀)‖ = {cheapest.velocity_mismatch:.3f}")
print(f"periodic (θ₀ moved on the fiber): r = {periodic.r:.6f}, ‖θ̇(t₁) − θ̇(t₀)‖ = {periodic.velocity_mismatch:.1e}")
print(f"  θ₀* = {periodic.theta0.round(5)}, μ* = {periodic.mu.round(5)}; {result.message}")
