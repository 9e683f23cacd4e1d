"""How fast torque noise alone leaves the hand at the end of a reach: a bound on the torque-noise axis.

The last control call of a 5 s reach (t = 4.98 s) holds its torque over the last 20 ms;
noise n ~ N(0, σ²I) [N·m] on it reaches the final hand speed through the plant, whatever
the controller does (the torque was sent before the noise was drawn). From the state at
that call of the task's own nominal run, for each start, the hand's velocity after the
last 20 ms under u_last + n is, to first order, ẋ_end + C n (C [m/s per N·m] by finite
differences through the plant's own integrator: 2 samples of 4 RK4 substeps).

A seed succeeds only if every start ends below the task's 0.05 m/s, and both starts of
a trial draw the same noise (``Case.rng`` has no start in it): the fraction p(σ) of
draws for which both do is an upper bound on a seed's success rate (noise before the
last call only adds to the error). A level passes when more than half its 10 seeds
succeed, with probability at most P(σ) = Σ_{k≥6} C(10,k) p^k (1−p)^(10−k). Prints, per
level of the axis (21 levels, σ = 0…1.1·τmax/6), p and P; the number of levels with
p > 0.5; and the mean of P over the levels: the expected score of a controller that
cancels every earlier draw exactly. A check at the last level with p > 0.5 compares the
first-order fraction with 2 000 draws through the nonlinear plant.

    python benchmarks/torque_noise_bound.py
"""

from math import comb

import numpy as np

from brachio import Robot, simulate
from brachio.experiments import REACH_SPEED
from brachio.robustness import get_task
from brachio.robustness.axes import robustness_axes

SUBSTEPS = 4  # simulate's default: the plant's RK4 steps per 10 ms sample
robot = Robot()
task = get_task("reach")


def end(x, u):
    """The plant's state 20 ms (2 samples) after ``x`` under the held torque ``u``."""
    for _ in range(2 * SUBSTEPS):
        x = robot.rk4_step(x, u, task.dt / SUBSTEPS)
    return x


def hand_speed(x):
    return robot.end_effector_velocity(x[: robot.nq], x[robot.nq :])


starts = {}
for name, x0 in task.starts().items():
    trajectory = simulate(robot.copy(), x0, task.controller(robot, task.preset), task.duration,
                          dt=task.dt, control_interval=task.control_interval)  # fmt: skip
    x_last, u_last = trajectory.x[-3], trajectory.u[-1]  # the state at t = 4.98 s, the torque held to 5 s
    base = end(x_last, u_last)
    columns = np.column_stack([(hand_speed(end(x_last, u_last + 1e-3 * e)) - hand_speed(base)) / 1e-3 for e in np.eye(robot.nu)])
    starts[name] = (x_last, u_last, hand_speed(base), columns)
    print(f"{name}: nominal final hand speed {np.linalg.norm(hand_speed(base)):.4f} m/s; per N·m of noise over the last "
          f"20 ms: joint 2 {np.linalg.norm(columns[:, 0]):.4f}, joint 3 {np.linalg.norm(columns[:, 1]):.4f} m/s")

rng = np.random.default_rng(0)
draws = rng.standard_normal((100_000, robot.nu))
sigmas = robustness_axes(robot, task.duration)["torque_noise"].grids[0][1]
seeds = 10
passing, expected, last = 0, 0.0, None
for sigma in sigmas:
    ok = np.ones(len(draws), dtype=bool)
    for _, _, speed, columns in starts.values():
        ok &= np.linalg.norm(speed + sigma * draws @ columns.T, axis=1) < REACH_SPEED
    p = float(np.mean(ok))
    level = sum(comb(seeds, k) * p**k * (1 - p) ** (seeds - k) for k in range(seeds // 2 + 1, seeds + 1))
    passing += p > 0.5
    expected += level / len(sigmas)
    last = sigma if p > 0.5 else last
    print(f"sigma {sigma:5.3f} N·m: a seed succeeds in at most {p:6.1%} of draws (both starts); the level passes with P <= {level:6.1%}")
print(f"levels with p > 0.5: at most {passing} of {len(sigmas)} (score <= {passing / len(sigmas):.3f}); "
      f"expected score <= {expected:.3f}")

check = draws[:2000]
both = np.ones(len(check), dtype=bool)
for x_last, u_last, _, _ in starts.values():
    both &= np.array([np.linalg.norm(hand_speed(end(x_last, u_last + last * n))) < REACH_SPEED for n in check])
linear = np.ones(len(check), dtype=bool)
for _, _, speed, columns in starts.values():
    linear &= np.linalg.norm(speed + last * check @ columns.T, axis=1) < REACH_SPEED
print(f"check at sigma {last:.3f} N·m, 2000 draws: nonlinear plant {np.mean(both):.1%}, first order {np.mean(linear):.1%}")
