"""How often does the `reach` preset bring the hand to the grip? A seeded sweep.

Draws random initial states (body hanging within ±0.5 rad of vertical, swing arm
anywhere within ±0.9π of the support arm, small joint speeds) and random robots
(Table 1 with each mass scaled by 0.7–1.3 and the body's length by 0.8–1.2; the two
arms keep equal lengths, without which the hand cannot reach the grip at all), runs
the NMPC with `NMPCSettings.reach()` for 5 s, and counts the runs that end within 1 cm
of the grip and below 0.05 m/s with every limit kept.

    python benchmarks/reach_sweep.py [RUNS] [SEED]
"""

import sys

import numpy as np

from brachio import Robot, RobotParams
from brachio.controllers import NMPCSettings
from brachio.experiments import REACH_DISTANCE, REACH_SPEED, run_scenario, summarize
from brachio.scenarios import Scenario

runs = int(sys.argv[1]) if len(sys.argv) > 1 else 20
rng = np.random.default_rng(int(sys.argv[2]) if len(sys.argv) > 2 else 0)
settings = NMPCSettings.reach()
reached, failures = 0, []
for i in range(runs):
    params = RobotParams.paper()
    for k in range(3):
        params = params.replace_link(k, mass=params.links[k].mass * rng.uniform(0.7, 1.3))
    params = params.replace_link(2, length=params.links[2].length * rng.uniform(0.8, 1.2))
    robot = Robot(params)
    theta1 = rng.uniform(-0.95 * np.pi, -0.3 * np.pi)
    theta2 = rng.uniform(-0.9 * np.pi, 0.9 * np.pi)
    theta3 = -np.pi / 2 - theta1 + rng.uniform(-0.5, 0.5)
    x0 = (theta1, theta2, theta3, *rng.uniform(-0.5, 0.5, 3))
    trajectory = run_scenario(Scenario(f"sweep-{i}", "random", x0), settings, robot)
    s = summarize(trajectory, settings.target)
    limits_kept = (
        s["max_abs_u"] <= robot.tau_max.max()
        and np.all(trajectory.q <= robot.q_upper) and np.all(trajectory.q >= robot.q_lower)
        and s["max_abs_v"] <= robot.v_max.max()
    )
    ok = s["reached"] and limits_kept and s["fallbacks"] == 0
    reached += ok
    if not ok:
        failures.append((i, np.round(x0, 3).tolist(), round(s["final_ee_error"], 4), round(s["final_ee_speed"], 4), s["fallbacks"], bool(limits_kept)))
    print(f"run {i:3d}: error {s['final_ee_error']:.4f} m, speed {s['final_ee_speed']:.4f} m/s, "
          f"reach time {s['reach_time']}, fallbacks {s['fallbacks']}, {'ok' if ok else 'MISSED'}", flush=True)
print(f"reached {reached}/{runs} (within {REACH_DISTANCE} m, below {REACH_SPEED} m/s, limits kept, no fallback)")
for failure in failures:
    print("missed:", failure)
