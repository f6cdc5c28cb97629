"""Solve the paper's Task 1 from solution A's start with the paper's search (eqs. 21–22).

Prints μ_f, the closure E and the cost r of solutions A (μ₀ = 0) and B (μ₀ = 5), and
how far θ̇ is from periodic (the paper's section 3 says it would be; it is not).
"""

from redundancy_lab.core import PAPER, Problem, search, start_configuration

arm, task = PAPER.arm(), PAPER.task()
theta0 = start_configuration(arm, task, PAPER.theta1_ab, elbow=PAPER.elbow)
problem = Problem.create(arm, task, theta0, cost="velocity")
print(f"θ(t₀) = {theta0.round(5)}, M_m = {problem.manipulability:.4g}, Z = {problem.Z[:, 0].round(4)}")

for name, mu0 in (("A", 0.0), ("B", 5.0)):
    result = search(problem, mu0, sigma=0.5)
    shot = result.shot
    print(
        f"solution {name}: {result.status}, μ_f = {float(result.mu_f[0]):.6g}, E = {shot.solution.E:.2e}, "
        f"r = {shot.solution.r:.6g}, ‖θ̇(t₁) − θ̇(t₀)‖ = {shot.solution.velocity_mismatch:.3g}"
    )
