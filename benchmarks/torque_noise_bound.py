"""How fast torque noise alone leaves the hand at the end of a reach: a bound on the torque-noise axis.

The last control call of a 5 s reach holds its torque over the last 20 ms; noise
n ~ N(0, σ²I) [N·m] on it reaches the final hand speed through the model, whatever the
controller does (it sent the torque before the noise was drawn). From the final state
of the nominal reach run (paper-2), the hand's velocity change after 20 ms under the
torque u_last + n is linear in n to first order: Δẋ = J Φ n. The fraction of draws with
|ẋ_final + Δẋ| below the task's 0.05 m/s is then an upper bound on a level's success
rate (earlier noise only adds to the error). Prints, per level of the axis (21 levels,
σ = 0…1.1·τmax/6), that fraction and whether a level can pass (more than half its seeds).

    python benchmarks/torque_noise_bound.py
"""

import numpy as np

from brachio import Robot, simulate
from brachio.experiments import REACH_SPEED
from brachio.robustness import get_task

robot = Robot()
task = get_task("reach-nmpc")
trajectory = simulate(robot.copy(), task.starts()["paper-2"], task.controller(robot, "reach"), task.duration)
x_last = trajectory.x[-3]  # the state at the last control call (t = 4.98 s)
u_last = trajectory.u[-1]
q_end = trajectory.q[-1]
J = robot.end_effector_jacobian(q_end)


def end(u):
    x = x_last
    for _ in range(2):
        x = robot.rk4_step(x, u, 0.01)
    return x


base = end(u_last)
columns = np.column_stack([J @ (end(u_last + e)[3:] - base[3:]) for e in np.eye(2)])  # [m/s per N·m]
speed = robot.end_effector_velocity(base[:3], base[3:])
print(f"hand speed per N·m of noise over the last 20 ms: joint 2 {np.linalg.norm(columns[:, 0]):.4f}, "
      f"joint 3 {np.linalg.norm(columns[:, 1]):.4f} m/s; nominal final speed {np.linalg.norm(speed):.4f} m/s")
rng = np.random.default_rng(0)
draws = rng.standard_normal((100_000, 2))
scale = float(np.max(robot.tau_max)) / 6.0
passing = 0
for sigma in np.linspace(0.0, 1.1 * scale, 21):
    final = np.linalg.norm(speed + sigma * draws @ columns.T, axis=1)
    fraction = float(np.mean(final < REACH_SPEED))
    passing += fraction > 0.5
    print(f"sigma {sigma:5.3f} N·m: at most {fraction:6.1%} of runs under {REACH_SPEED} m/s")
print(f"levels that can pass: at most {passing} of 21 (score <= {passing / 21:.2f})")
