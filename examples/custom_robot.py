"""A heavier, longer-armed robot from a TOML file, brought to the grip by the `reach` preset."""

import numpy as np

import brachio
from brachio.controllers import NMPC, NMPCSettings

params = brachio.RobotParams.paper().replace_link(1, mass=2.0).replace_link(2, mass=3.0)
params.to_toml("heavy.toml")  # the docs/design.md format; edit it by hand as you like
robot = brachio.Robot.from_toml("heavy.toml")

x0 = np.array([-2.5, -1.2, 0.9, 0.0, 0.0, 0.0])  # hands apart, body hanging down
controller = NMPC(robot, NMPCSettings.reach())  # long horizon, terminal cost, RTI
trajectory = brachio.simulate(robot, x0, controller, duration=5.0, substeps=4)

error = np.linalg.norm(trajectory.ee[-1])
speed = np.linalg.norm(trajectory.ee_vel[-1])
print(f"hand {error * 100:.2f} cm from the grip, moving at {speed:.3f} m/s")
print(f"fallbacks: {len(trajectory.failed_steps)}, max |τ| = {np.abs(trajectory.u).max():.2f} N·m")
