"""The same numbers as another install: first controls on every recorded state, and the closed loops' hand paths.

Record the closed loops of one install (e.g. the old commit's venv), then check another
against the record:

    /work/venvs/old/bin/python benchmarks/compare_old_new.py record /tmp/old_loops.npz
    python benchmarks/compare_old_new.py check /tmp/old_loops.npz

``record`` runs paper-1 and paper-2 (paper settings), N = 50 RTI from paper-1 and the
``reach`` preset from paper-1 and paper-2, 5 s each, without a time budget (so that
the machine's load cuts no call short), and keeps every control call's
state and control and the hand's path. ``check`` replays each recorded sequence of
states through a new controller (so that its warm starts are those of the recorded
run) and compares the controls, then runs its own closed loops and compares the hand
paths; it prints the largest differences and exits 1 when a control differs by more
than 1e-8 or a path by more than 1 mm.
"""

import math
import sys
from dataclasses import replace

import numpy as np

import brachio
from brachio.controllers import NMPC, NMPCSettings
from brachio.scenarios import SCENARIOS


def _cases():
    # No time budget: a call cut short by the machine's load would make the runs differ by chance.
    paper = replace(NMPCSettings.paper(), time_budget=math.inf)
    reach = replace(NMPCSettings.reach(), time_budget=math.inf)
    return {
        "paper-1": ("paper-1", paper),
        "paper-2": ("paper-2", paper),
        "N50-rti": ("paper-1", replace(paper, horizon=50, mode="rti")),
        "reach-1": ("paper-1", reach),
        "reach-2": ("paper-2", reach),
    }


class _Recorder:
    """A controller that records each call's time, state and control."""

    def __init__(self, inner):
        self.inner, self.calls = inner, []

    def reset(self, x0=None):
        self.inner.reset(x0) if x0 is not None else self.inner.reset()

    def step_info(self):
        return self.inner.step_info()

    def __call__(self, t, x):
        u = self.inner(t, x)
        self.calls.append((t, np.array(x, dtype=float), np.array(u, dtype=float)))
        return u


def _loop(robot, scenario, settings, controller):
    return brachio.simulate(
        robot, scenario.initial_state, controller, duration=5.0, dt=scenario.dt,
        control_interval=settings.control_interval, substeps=scenario.substeps,
    )  # fmt: skip


def record(path: str) -> None:
    robot = brachio.Robot()
    arrays = {}
    for name, (scenario, settings) in _cases().items():
        recorder = _Recorder(NMPC(robot, settings))
        trajectory = _loop(robot, SCENARIOS[scenario], settings, recorder)
        arrays[f"{name}/t"] = np.array([c[0] for c in recorder.calls])
        arrays[f"{name}/x"] = np.array([c[1] for c in recorder.calls])
        arrays[f"{name}/u"] = np.array([c[2] for c in recorder.calls])
        arrays[f"{name}/ee"] = np.asarray(trajectory.ee)
    np.savez(path, **arrays)


def check(path: str) -> int:
    recorded = np.load(path)
    robot = brachio.Robot()
    failed = False
    for name, (scenario, settings) in _cases().items():
        controller = NMPC(robot, settings)
        ts, xs, us = recorded[f"{name}/t"], recorded[f"{name}/x"], recorded[f"{name}/u"]
        du = max(float(np.max(np.abs(controller(t, x) - u))) for t, x, u in zip(ts, xs, us))
        trajectory = _loop(robot, SCENARIOS[scenario], settings, NMPC(robot, settings))
        dee = float(np.max(np.linalg.norm(np.asarray(trajectory.ee) - recorded[f"{name}/ee"], axis=-1)))
        ok = du <= 1e-8 and dee <= 1e-3
        failed |= not ok
        print(f"{name:8s} calls {len(ts):4d}  max |u_new - u_old| {du:.2e} N·m  max hand path distance {dee:.2e} m  {'ok' if ok else 'FAIL'}")
    return 1 if failed else 0


if __name__ == "__main__":
    command, file = sys.argv[1], sys.argv[2]
    sys.exit(record(file) if command == "record" else check(file))
