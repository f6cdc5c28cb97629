"""Speed and accuracy of the batched shooter ``core._kernel.shoot_batch``.

Times the paper's Task 1 sweep (2001 μ from −M_m to M_m, start A/B: l = (3, 2.5, 2),
m = 1, R = 1, C = 6, θ₁ = π/4, θ₃ < 0) on one core for every cost of eq. (6) — the
velocity and kinetic costs, a weighted metric W = I + 𝟙𝟙ᵀ, and the potential terms
(manipulability, two obstacle discs) — each as a ratio to the velocity cost in the same
run (and to the same metric without the potential), and compares θ(t₁) on a subset of μ with the solve_ivp reference
(``core._reference``, DOP853 at rtol = atol = 1e-12; g_θ there by complex step). Exits
non-zero if θ(t₁) is off by more than --max-error anywhere, if a potential cost runs at
less than --min-potential-ratio of the velocity cost's shots/s, or (with --min-rate)
if the velocity sweep is slower.

Tasks: the circle (K = 1, the baseline) against the same circle with seven more harmonics
(K = 8, ``harmonic_task``), both costs, same run: the 8-harmonic task must keep
--min-task-ratio (0.7) of the circle's shots/s, and its θ(t₁) must match the reference,
which evaluates ẍ from the task object in numpy.

    PYTHONPATH=. python benchmarks/bench_kernel.py [--ref-samples 41] [--repeats 5]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from redundancy_lab.core import CircleTask, CostSpec, Task, _kernel, _reference
from redundancy_lab.core._errors import STATUS_OK

DISCS = [[2.5, 3.0, 0.6], [5.0, 2.0, 0.4]]
"""Two obstacle discs near Task 1's arm motions."""
COSTS = {
    "velocity": dict(kind="velocity"),
    "kinetic": dict(kind="kinetic"),
    "weighted": dict(kind="weighted", weight_matrix=(np.eye(3) + 1.0).ravel()),
    "velocity+manip": dict(kind="velocity", rho=-0.2, potential="manipulability"),
    "velocity+obst": dict(kind="velocity", rho=0.5, potential="obstacles", obstacles=DISCS),
    "weighted+manip": dict(kind="weighted", weight_matrix=(np.eye(3) + 1.0).ravel(), rho=-0.2, potential="manipulability"),
    "kinetic+manip": dict(kind="kinetic", rho=0.3, potential="manipulability"),
    "kinetic+obst": dict(kind="kinetic", rho=0.5, potential="obstacles", obstacles=DISCS),
}
"""The timed costs (name: CostSpec.create arguments)."""


def spec_of(name: str) -> CostSpec:
    """The CostSpec of a named cost for Task 1's arm (reach 7.5)."""
    return CostSpec.create(n=3, reach=7.5, **COSTS[name])


def task1():
    """θ(t₀), J⁺ẋ(t₀), Z = J₂×J₁/‖J₂×J₁‖ and M_m of Task 1, start A/B (README, Conventions)."""
    lengths = np.array([3.0, 2.5, 2.0])
    radius, center = 1.0, 6.0
    theta1 = math.pi / 4
    ex, ey = lengths[0] * math.cos(theta1), lengths[0] * math.sin(theta1)
    dx, dy = center - radius - ex, -ey  # the remaining two links reach (C − R, 0)
    c3 = (dx * dx + dy * dy - lengths[1] ** 2 - lengths[2] ** 2) / (2 * lengths[1] * lengths[2])
    theta3 = -math.acos(c3)
    phi2 = math.atan2(dy, dx) - math.atan2(lengths[2] * math.sin(theta3), lengths[1] + lengths[2] * math.cos(theta3))
    theta0 = np.array([theta1, phi2 - theta1, theta3])
    J, _ = _reference.tip_jacobian_and_bias(theta0, np.zeros(3), lengths)
    z = np.cross(J[1], J[0])
    return {
        "theta0": theta0,
        "theta_dot_particular": np.linalg.pinv(J) @ np.array([0.0, -2 * math.pi * radius]),
        "Z": (z / np.linalg.norm(z))[:, None],
        "Mm": float(np.prod(np.linalg.svd(J)[1])),
        "lengths": lengths,
        "masses": np.ones(3),
        "radius": radius,
        "center": center,
        "tp": CircleTask.create(radius, center).kernel_parameters(),
        "task": CircleTask.create(radius, center),
    }


def harmonic_task(p, K=8):
    """Task 1's circle plus sine harmonics k = 2..K of size 0.02/k (x(0) unchanged), with its own J⁺ẋ(t₀)."""
    base = list(p["task"].coefficients)
    for k in range(2, K + 1):
        base += [0.0, 0.0, 0.02 / k, 0.015 / k]
    task = Task(family="csv", parameters=(), offset=p["task"].offset, coefficients=tuple(base))
    J, _ = _reference.tip_jacobian_and_bias(p["theta0"], np.zeros(3), p["lengths"])
    return {**p, "task": task, "tp": task.kernel_parameters(), "theta_dot_particular": np.linalg.pinv(J) @ task.velocity(0.0)}


def shoot(p, mus, spec, tol):
    N = len(mus)
    out = (np.empty((N, 7)), np.empty(N, np.int64), np.empty(N, np.int64), np.empty(N), np.empty(N))
    _kernel.shoot_batch(
        p["theta0"],
        p["theta_dot_particular"],
        p["Z"],
        np.ascontiguousarray(mus[:, None]),
        p["lengths"],
        p["masses"],
        p["tp"],
        spec.kernel_parameters(),
        tol,
        tol,
        20_000,
        1e-5 * p["lengths"].sum(),
        *out,
    )
    return out


def rate(p, mus, spec, tol, repeats, chunk):
    """Best shots/s (process time, so other load on the machine counts less) of the sweep."""
    best = math.inf
    for _ in range(repeats):
        start = time.process_time()
        for i in range(0, len(mus), chunk):
            shoot(p, mus[i : i + chunk], spec, tol)
        best = min(best, time.process_time() - start)
    return len(mus) / best


def task_harmonics(p, mus, args) -> bool:
    """Circle (K = 1) against the 8-harmonic task, velocity and kinetic costs, interleaved in one run."""
    ok = True
    q = harmonic_task(p)
    for name in ("velocity", "kinetic"):
        spec = spec_of(name)
        shoot(q, mus[:4], spec, args.tol)
        best = {"circle": 0.0, "K=8": 0.0}
        for _ in range(max(1, args.repeats)):
            best["circle"] = max(best["circle"], rate(p, mus, spec, args.tol, 1, len(mus)))
            best["K=8"] = max(best["K=8"], rate(q, mus, spec, args.tol, 1, len(mus)))
        _, status, steps, _, drift = shoot(q, mus, spec, args.tol)
        ratio = best["K=8"] / best["circle"]
        good = ratio >= args.min_task_ratio and int(np.sum(status != STATUS_OK)) == 0
        print(
            f"task {name:9s}: circle {best['circle']:8.0f} shots/s, 8 harmonics {best['K=8']:8.0f} shots/s = "
            f"{ratio:.2f} × circle (steps/shot {steps.mean():.1f}, failed {int(np.sum(status != STATUS_OK))}, "
            f"max drift {np.nanmax(drift):.1e})  {'ok' if good else 'TOO SLOW'}"
        )
        ok &= good
        k_ref = min(args.ref_samples, args.extra_ref_samples)
        if k_ref:
            sub = np.linspace(-q["Mm"], q["Mm"], k_ref)
            got = shoot(q, sub, spec, args.tol)[0]
            ref = np.array(
                [
                    _reference.reference_shoot(
                        q["theta0"],
                        q["theta_dot_particular"] - q["Z"][:, 0] * mu,
                        q["lengths"],
                        q["masses"],
                        q["task"],
                        spec.kind == "kinetic",
                    )
                    for mu in sub
                ]
            )
            d_theta = float(np.abs(got[:, :3] - ref[:, :3]).max())
            good = d_theta <= args.max_error
            print(f"{'':17s}8 harmonics vs reference on {k_ref} μ: max |Δθ(t₁)| = {d_theta:.2e}  {'ok' if good else 'FAIL'}")
            ok &= good
    return ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=2001, help="μ values in the timed sweep")
    ap.add_argument("--ref-samples", type=int, default=41, help="μ values checked against the reference (0: none)")
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats (the best counts)")
    ap.add_argument("--tol", type=float, default=_kernel.DEFAULT_TOL, help="rtol = atol")
    ap.add_argument("--max-error", type=float, default=1e-8, help="largest allowed |θ(t₁) − θ_ref(t₁)|")
    ap.add_argument("--min-rate", type=float, default=0.0, help="fail if the velocity sweep is slower (shots/s)")
    ap.add_argument(
        "--min-potential-ratio", type=float, default=0.5, help="fail if a cost with a potential is slower than this × velocity"
    )
    ap.add_argument("--extra-ref-samples", type=int, default=9, help="μ values checked for the costs beyond velocity/kinetic")
    ap.add_argument("--costs", default=",".join(COSTS), help="comma list of the costs to time")
    ap.add_argument("--min-task-ratio", type=float, default=0.7, help="fail if the 8-harmonic task is slower than this × circle")
    args = ap.parse_args(argv)

    p = task1()
    mus = np.linspace(-p["Mm"], p["Mm"], args.samples)
    print(
        f"Task 1: θ0 = {np.array2string(p['theta0'], precision=6)}, Z = {np.array2string(p['Z'][:, 0], precision=4)}, "
        f"M_m = {p['Mm']:.4f}; {args.samples} μ in [−M_m, M_m]; tol = {args.tol:g}; LANES = {_kernel.LANES}"
    )
    ok = True
    velocity_rate = 0.0
    rates: dict[str, float] = {}
    names = ["velocity", *[c for c in args.costs.split(",") if c != "velocity"]]
    # the whole sweep of every cost in turn, repeated, best time per cost: machine load that
    # comes and goes then hits every cost alike
    specs = {name: spec_of(name) for name in names}
    for name in names:
        shoot(p, mus[:4], specs[name], specs[name].tolerance(args.tol))  # compile or load from the cache
    best = dict.fromkeys(names, math.inf)
    for _ in range(args.repeats):
        for name in names:
            spec = specs[name]
            start = time.process_time()
            shoot(p, mus, spec, spec.tolerance(args.tol))
            best[name] = min(best[name], time.process_time() - start)
    for name in names:
        spec = spec_of(name)
        kinetic = spec.kind == "kinetic"
        tol = spec.tolerance(args.tol)  # tighter with obstacle discs (core._cost.POTENTIAL_TOLERANCE)
        t0 = time.perf_counter()
        shoot(p, mus[:4], spec, tol)  # compile or load from the cache
        warm = time.perf_counter() - t0
        _, status, steps, _, drift = shoot(p, mus, spec, tol)
        r_all = len(mus) / best[name]
        r_256 = rate(p, mus, spec, tol, max(1, args.repeats // 2), 256)
        if name == "velocity":
            velocity_rate = r_all
        rates[name] = r_all
        ratio = r_all / velocity_rate
        base = name.split("+")[0]  # the same metric without the potential
        vs_base = f" = {r_all / rates[base]:.2f} × {base}" if "+" in name and base != "velocity" and base in rates else ""
        failed = int(np.sum(status != STATUS_OK))
        slow = spec.has_potential and ratio < args.min_potential_ratio
        print(
            f"{name:15s}: {r_all:8.0f} shots/s = {ratio:.2f} × velocity{vs_base} ({r_256:.0f} in chunks of 256), "
            f"steps/shot {steps.mean():.1f} (max {steps.max()}), failed {failed}, max drift {np.nanmax(drift):.1e}, "
            f"tol {tol:g}, first call {warm:.2f} s{'  TOO SLOW' if slow else ''}"
        )
        ok &= failed == 0 and not slow
        k_ref = args.ref_samples if name in ("velocity", "kinetic") else min(args.ref_samples, args.extra_ref_samples)
        if k_ref:
            sub = np.linspace(-p["Mm"], p["Mm"], k_ref)
            got = shoot(p, sub, spec, tol)[0]
            t0 = time.perf_counter()
            ref = np.array(
                [
                    _reference.reference_shoot(
                        p["theta0"],
                        p["theta_dot_particular"] - p["Z"][:, 0] * mu,
                        p["lengths"],
                        p["masses"],
                        p["task"],
                        kinetic,
                        spec=spec,
                    )
                    for mu in sub
                ]
            )
            d_theta = np.abs(got[:, :3] - ref[:, :3]).max(axis=1)
            d_theta_dot = (np.abs(got[:, 3:6] - ref[:, 3:6]) / (1 + np.abs(ref[:, 3:6]))).max()
            d_r = (np.abs(got[:, 6] - ref[:, 6]) / np.abs(ref[:, 6])).max()
            worst = int(np.argmax(d_theta))
            good = bool(d_theta.max() <= args.max_error)
            print(
                f"                 vs reference on {k_ref} μ ({time.perf_counter() - t0:.0f} s): "
                f"max |Δθ(t₁)| = {d_theta.max():.2e} at μ = {sub[worst]:+.4f}, "
                f"|Δθ̇|/(1+|θ̇|) ≤ {d_theta_dot:.1e}, |Δr|/r ≤ {d_r:.1e}  {'ok' if good else 'FAIL'}"
            )
            ok &= good
    ok &= task_harmonics(p, mus, args)
    if args.min_rate and velocity_rate < args.min_rate:
        print(f"velocity sweep {velocity_rate:.0f} shots/s < required {args.min_rate:.0f}  FAIL")
        ok = False
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
