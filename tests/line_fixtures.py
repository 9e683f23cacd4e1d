"""Shared fixtures of the line tests: robots with equal and unequal arms, and body poses."""

import numpy as np
import pinocchio as pin

from brachio import RobotParams

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def unequal_params() -> RobotParams:
    """Arms of 0.8 m and 0.9 m, unequal masses, an off-centre centre of mass and inertia."""
    params = RobotParams.paper().replace_link(0, length=0.8, mass=1.2, com=0.3, inertia=0.05)
    return params.replace_link(1, length=0.9, mass=1.7, damping=0.2)


def body_points(model: pin.Model, data: pin.Data, joints) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(centre of mass [m], its velocity [m/s], angular velocity [rad/s]) in the world for each joint's body.

    Forward kinematics with velocities must have run on ``data``.
    """
    out = []
    for j in joints:
        placement = data.oMi[j]
        com = placement.act(model.inertias[j].lever)
        velocity = pin.getVelocity(model, data, j, _LWA)
        com_velocity = velocity.linear + np.cross(velocity.angular, com - placement.translation)
        out.append((com, com_velocity, velocity.angular.copy()))
    return out
