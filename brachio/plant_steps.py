r"""Every integration step of a travel run's plant, replayed from its record.

:func:`brachio.travel.travel` records the state at each sample (every ``dt``), but the
plant integrates ``substeps`` RK4 steps of :math:`h = dt/\text{substeps}` between
samples, with the catches located inside them: a link can come nearer a sphere between
two samples than at either. :func:`plant_steps` recovers the states at every substep's
end by running the plant again from the run's first state under the torques it
recorded, with the travel's own step (``travel._substep``: the same RK4, the same event
location, the same impact and re-rooting), so the states are those the plant had, not
an approximation. RK4 is deterministic, so the replay meets every recorded sample
exactly; it checks that it does (to :data:`REPLAY_TOLERANCE`) and refuses a record it
cannot reproduce (other parameters, another line, an edited state) with an error.

States are in the holding root's coordinates with the grip's world position [m] and the
holding hand alongside, as in the trajectory (``docs/design.md`` angles).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .exceptions import BrachioError
from .line import Gripper, Line
from .params import RobotParams
from .trajectory import Trajectory
from .travel import _Plant, _substep

REPLAY_TOLERANCE = 1e-9
"""Largest difference [rad, rad/s] allowed between a replayed and a recorded sample."""


class ReplayError(BrachioError, ValueError):
    """A travel record that the plant, run again, does not reproduce."""


@dataclass(frozen=True)
class PlantSteps:
    """The plant's state after every RK4 substep of a travel run, and at its start.

    M = K · substeps + 1 for a run of K samples; entry ``i * substeps`` is sample i.

    Attributes:
        t: Times [s], shape (M,).
        q: Joint angles [rad] in the holding root's coordinates, shape (M, nq).
        v: Joint speeds [rad/s], shape (M, nv).
        grip: World planar position (x, y) [m] of the holding grip, shape (M, 2).
        hand: Which hand holds (0: the parameters' support hand), shape (M,).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    grip: np.ndarray
    hand: np.ndarray


def plant_steps(trajectory: Trajectory, params: RobotParams, line: Line) -> PlantSteps:
    """Replay ``trajectory`` (a run of :func:`brachio.travel.travel`) substep by substep.

    Args:
        trajectory: The run; its ``meta`` gives ``dt``, ``substeps`` and the gripper.
        params: The robot it ran.
        line: The line it ran on.

    Raises:
        ReplayError: The trajectory is not a travel record, or a replayed sample differs
            from the recorded one by more than :data:`REPLAY_TOLERANCE` (or holds
            another grasp).
    """
    if trajectory.grip is None or trajectory.hand is None or trajectory.grasp is None:
        raise ReplayError("plant_steps replays a travel run: the trajectory has no grip, hand or grasp record")
    meta = trajectory.meta
    substeps, dt = int(meta["substeps"]), float(meta["dt"])
    gripper = Gripper(**meta["gripper"])
    plant = _Plant(params, line, gripper, int(trajectory.grasp[0]))
    x = np.concatenate([trajectory.q[0], trajectory.v[0]])
    h = dt / substeps
    samples = trajectory.u.shape[0]
    M = samples * substeps + 1
    nq = trajectory.q.shape[1]
    xs, grips, hands = np.empty((M, x.size)), np.empty((M, 2)), np.empty(M, dtype=int)
    xs[0], grips[0], hands[0] = x, plant.position, plant.hand
    for k in range(samples):
        u = np.asarray(trajectory.u[k], dtype=float)
        t0 = float(trajectory.t[k])
        for j in range(substeps):
            x, u, _, _ = _substep(plant, x, u, h, t0 + j * h)  # no external torque: runs with a disturbance are not replayed
            i = k * substeps + j + 1
            xs[i], grips[i], hands[i] = x, plant.position, plant.hand
        recorded = np.concatenate([trajectory.q[k + 1], trajectory.v[k + 1]])
        gap = float(np.max(np.abs(x - recorded)))
        if not gap <= REPLAY_TOLERANCE or plant.grasp != int(trajectory.grasp[k + 1]):
            raise ReplayError(
                f"sample {k + 1} (t = {trajectory.t[k + 1]:.3f} s) replays {gap:.3g} off the record, holding grasp "
                f"{plant.grasp} where the record holds {int(trajectory.grasp[k + 1])}: not a run of these parameters on this line"
            )
    t = float(trajectory.t[0]) + h * np.arange(M)
    return PlantSteps(t=t, q=xs[:, :nq], v=xs[:, nq:], grip=grips, hand=hands)


__all__ = ["PlantSteps", "REPLAY_TOLERANCE", "ReplayError", "plant_steps"]
