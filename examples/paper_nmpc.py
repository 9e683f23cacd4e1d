"""The paper's NMPC from its second initial state, and the paper's figures for that run."""

import numpy as np

import brachio
from brachio.controllers import NMPC, NMPCSettings
from brachio.viz import plots

robot = brachio.Robot(brachio.RobotParams.paper())  # Table 1
settings = NMPCSettings.paper()  # N = 5, T = 10 ms, Q = diag(5, 15), R, S = 0.01
x0 = np.array([-3 * np.pi / 4, -np.pi / 2, np.pi / 4, 0.0, 0.0, 0.0])  # arms partially stretched

trajectory = brachio.simulate(
    robot, x0, NMPC(robot, settings), duration=5.0, dt=0.01, control_interval=0.02, substeps=4
)

error = np.linalg.norm(trajectory.ee - np.array(settings.target), axis=1)
print(f"closest approach to the grip: {error.min():.3f} m; final: {error[-1]:.3f} m")
print(f"SQP iterations per call: {trajectory.stats['sqp_iterations'].mean():.2f}")
print(f"largest torque: {np.abs(trajectory.u).max():.2f} N·m (limit {robot.tau_max[0]:.0f})")
for path in plots.save_paper_figures({"paper-2": trajectory}, ".", robot.tau_max[0], settings.target):
    print("wrote", path)
