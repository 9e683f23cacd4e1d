"""The passive brachiator falls from the paper's first initial state, no torque applied."""

import numpy as np

import brachio
from brachio.controllers import ZeroTorque

params = brachio.RobotParams.paper()  # Table 1: masses [kg], lengths [m], friction
robot = brachio.Robot(params)  # Pinocchio model, built through the URDF

x0 = np.array([-np.pi, 0.0, np.pi / 2, 0.0, 0.0, 0.0])  # θ [rad], θ̇ [rad/s]
trajectory = brachio.simulate(robot, x0, ZeroTorque(robot.nu), duration=2.0)

energy = [robot.energy(q, v) for q, v in zip(trajectory.q, trajectory.v)]
print(f"swing hand from {trajectory.ee[0].round(3)} to {trajectory.ee[-1].round(3)} [m]")
print(f"energy lost to friction: {energy[0] - energy[-1]:.3f} J")
