r"""Recovery of a swing that has left its limits: when a plan can be tried, and what to do until then.

A swing NMPC keeps the joint angles within :math:`|\theta_i| \le \theta_{max} - m` at its
knots, but the plant can still leave them: between knots, after a near miss (the plan
ends at the arrival, and a body still turning at 9 rad/s turns on past it), or after a
catch that left the body spinning. Its hard-bound QP is then infeasible from the
measured state, call after call, and each failed attempt costs a full QP
(``docs/line.md``, third session). So the gait layer tries a plan only from a state
that one can keep within the limits, :func:`plannable`: every angle within its bound
less a margin, every speed within its bound, and every actuated joint able to stop
before its bound at a deceleration :math:`a` [rad/s²]:

.. math::

    \theta_{min} + m \le \theta_i + \frac{\dot\theta_i|\dot\theta_i|}{2a} \le \theta_{max} - m .

Until then :func:`brake_and_return` brakes the actuated joints and pushes back any that
is past its bound, a PD law clipped to the torque limits:

.. math::

    \tau = -k_p\,(\theta_a - \operatorname{clip}(\theta_a, \theta_{min} + m, \theta_{max} - m)) - k_d\,\dot\theta_a .

The passive joint (the grip) has no torque: it is left to gravity and its friction.
The actuated joints' angles are those of the plant, not wrapped: a body one turn round
is out of its limits, not back inside them. The grip's angle is wrapped
(:func:`wrap_passive`): no torque can turn it back, and a support arm that went over the
line is in the same pose as one turn less; chasing its bound would hold the gait in
recovery for ever (robot-0 sat there for 12 s, third session).
"""

from __future__ import annotations

import numpy as np

from brachio.reroot import wrap
from brachio.robot import Robot
from brachio.travel import hanging_pose


def wrap_passive(robot: Robot, x: np.ndarray) -> np.ndarray:
    """``x`` with the passive joints' angles wrapped to (−π, π] [rad]; the rest as it is."""
    x = np.array(x, dtype=float)
    passive = np.setdiff1d(np.arange(robot.nq), robot.actuated)
    x[passive] = wrap(x[passive])
    return x


def stopping_angles(robot: Robot, x: np.ndarray, deceleration: float) -> np.ndarray:
    r"""Where each actuated joint would stop at ``deceleration`` [rad/s²]: :math:`\theta + \dot\theta|\dot\theta|/(2a)` [rad]."""
    q, v = x[: robot.nq], x[robot.nq :]
    a = robot.actuated
    return q[a] + v[a] * np.abs(v[a]) / (2.0 * deceleration)


def plannable(robot: Robot, x: np.ndarray, q_margin: float, v_margin: float, deceleration: float) -> bool:
    """True when a hard-bound plan can be tried from ``x`` (module docstring).

    Args:
        robot: The prediction model (its limits).
        x: The measured state (θ [rad], θ̇ [rad/s]), not wrapped.
        q_margin: m [rad], within the angle bounds.
        v_margin: Within the speed bounds [rad/s].
        deceleration: a [rad/s²] of an actuated joint braking.
    """
    q, v = x[: robot.nq], x[robot.nq :]
    lower, upper = robot.q_lower + q_margin, robot.q_upper - q_margin
    if np.any(q < lower) or np.any(q > upper) or np.any(np.abs(v) > robot.v_max - v_margin):
        return False
    a = robot.actuated
    stop = stopping_angles(robot, x, deceleration)
    return bool(np.all(stop >= lower[a]) and np.all(stop <= upper[a]))


def brake_and_return(robot: Robot, x: np.ndarray, q_margin: float, stiffness: float, gain: float) -> np.ndarray:
    """Torques [N·m] of the PD law of the module docstring, clipped to the torque limits.

    Args:
        robot: The plant's model (its limits and actuated joints).
        x: The measured state, not wrapped.
        q_margin: m [rad]: an angle is pushed back to its bound less m.
        stiffness: k_p [N·m/rad].
        gain: k_d [N·m·s/rad].
    """
    q, v = x[: robot.nq], x[robot.nq :]
    a = robot.actuated
    inside = np.clip(q[a], robot.q_lower[a] + q_margin, robot.q_upper[a] - q_margin)
    u = -stiffness * (q[a] - inside) - gain * v[a]
    return np.clip(u, -robot.tau_max, robot.tau_max)


def brake_guess(robot: Robot, x: np.ndarray, knots: int, dt: float, q_margin: float, stiffness: float, gain: float) -> np.ndarray:
    r"""Torques (knots, nu) [N·m] of :func:`brake_and_return` along its own closed-loop rollout
    (:func:`closed_loop_guess`) from ``x``: the guess of a swing planned cold from a moving state.

    From zero torques the rollout of a robot that is still swinging (after a miss, or after a
    catch that left the body turning) runs through the angle bounds, and the first QP, with those
    bounds linearised there, was primal infeasible (robot-0, docs/line.md fourth session). The
    brake's rollout stays within them when the robot can be stopped: a first linearisation
    near a feasible point. At rest, inside the bounds, it is zero torques.
    """
    return closed_loop_guess(robot, x, knots, dt, lambda k, state: brake_and_return(robot, state, q_margin, stiffness, gain))


def posture_guess(robot: Robot, x: np.ndarray, q_final: np.ndarray, knots: int, dt: float, stiffness: float, gain: float) -> np.ndarray:
    r"""Torques (knots, nu) [N·m] that take the actuated joints from ``x`` to ``q_final``'s along a
    minimum-jerk ramp over the ``knots`` steps of ``dt`` [s], by a PD law clipped to the torque limits,
    along its own closed-loop rollout (:func:`closed_loop_guess`):

    .. math::

        \theta_r(s) = \theta_0 + (\theta_f - \theta_0)(10s^3 - 15s^4 + 6s^5),\quad
        \tau = k_p(\theta_r - \theta_a) + k_d(\dot\theta_r - \dot\theta_a),\quad s = k / N .

    The actuated angles go from the start's to the end's within their bounds, not across
    ±π: a swing arm behind the grip at the start and ahead of it at the end turns the long
    way, under the shoulder. The guess of a swing plan that starts from a catch
    (``docs/line.md``, seventh session): from zero torques the plans of the short spacings
    folded the swing arm back onto the support arm.
    """
    a = robot.actuated
    start = np.asarray(x[: robot.nq], dtype=float)[a]
    change = np.asarray(q_final, dtype=float)[a] - start
    span = knots * dt

    def law(k: int, state: np.ndarray) -> np.ndarray:
        s = min(k / knots, 1.0)
        ref = start + change * (10 * s**3 - 15 * s**4 + 6 * s**5)
        rate = change * (30 * s**2 - 60 * s**3 + 30 * s**4) / span
        u = stiffness * (ref - state[: robot.nq][a]) + gain * (rate - state[robot.nq :][a])
        return np.clip(u, -robot.tau_max, robot.tau_max)

    return closed_loop_guess(robot, x, knots, dt, law)


def swing_guess(robot: Robot, x: np.ndarray, target, knots: int, dt: float, stiffness: float, gain: float) -> np.ndarray:
    """:func:`posture_guess` to the arms' V with the swing hand at ``target`` (the grip's frame) [m]
    (:func:`brachio.travel.hanging_pose`): the first guess of a swing's plan from a catch."""
    return posture_guess(robot, x, hanging_pose(robot.params, target), knots, dt, stiffness, gain)


def closed_loop_guess(robot: Robot, x: np.ndarray, knots: int, dt: float, law) -> np.ndarray:
    """Torques (knots, nu) [N·m] of the feedback ``law(k, state)`` along its own RK4 rollout from ``x`` at
    steps of ``dt`` [s]; zero from the first non-finite state on."""
    us = np.zeros((knots, robot.nu))
    state = np.array(x, dtype=float)
    for k in range(knots):
        us[k] = law(k, state)
        state = robot.rk4_step(state, us[k], dt)
        if not np.all(np.isfinite(state)):
            us[k + 1 :] = 0.0
            break
    return us


__all__ = ["brake_and_return", "brake_guess", "closed_loop_guess", "plannable", "posture_guess", "stopping_angles", "swing_guess", "wrap_passive"]
