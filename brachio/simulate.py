r"""Closed-loop simulation: a controller in zero-order hold on an RK4-integrated plant.

The control law of eq. (17), :math:`u(t) = u^*(k|k)`, is held constant over each
control interval and the plant integrates eq. (18),
:math:`\dot x = f(x) + g(x)u`, with classical Runge–Kutta steps on the Pinocchio
model. The state is sampled every ``dt``; the plant takes ``substeps`` RK4 steps per
sample, so it can be integrated finer than a controller's Euler prediction and the
controller meets a model error as a real one would.

A failed control call never ends the run: an exception, or a non-finite torque, is
recorded in the step's stats and the previous torque is held (zero at the start).
Only a plant that diverges (a non-finite state) stops the run early, and the
trajectory so far is returned with that status.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Mapping, Protocol

import numpy as np

from .exceptions import ParamsError
from .robot import Robot
from .trajectory import Trajectory
from .robot_record import robot_record
from .verdict import limits_record


class ControllerLike(Protocol):
    """Anything called as ``controller(t, x) -> u``; ``reset(x0)`` and ``step_info()``
    are optional."""

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray: ...


def _steps(name: str, interval: float, dt: float) -> int:
    """Number of ``dt`` in ``interval``, which must be a positive whole multiple."""
    if isinstance(interval, bool) or not isinstance(interval, (int, float)) or not math.isfinite(interval):
        raise ParamsError(name, interval, "must be a finite number of seconds")
    ratio = interval / dt
    steps = int(round(ratio))
    if steps < 1 or not math.isclose(ratio, steps, rel_tol=0.0, abs_tol=1e-9):
        raise ParamsError(name, interval, f"must be a whole multiple of dt = {dt} [s]")
    return steps


def simulate(
    robot: Robot,
    x0: np.ndarray,
    controller: ControllerLike | Callable[[float, np.ndarray], np.ndarray],
    duration: float,
    dt: float = 0.01,
    control_interval: float = 0.02,
    substeps: int = 4,
    saturate: bool = True,
    disturbance: Callable[[float, np.ndarray], np.ndarray] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Trajectory:
    r"""Simulate ``controller`` on ``robot`` from ``x0`` for ``duration`` seconds.

    Args:
        robot: The plant.
        x0: Initial state :math:`(\theta, \dot\theta)` in [rad] and [rad/s].
        controller: Called as ``controller(t, x)`` every ``control_interval``; returns
            the actuated torques ``u`` [N·m]. Its ``reset(x0)`` is called first, and
            its ``step_info()`` (a mapping of scalars), if any, after every call.
        duration: Simulated time [s]; rounded to a whole number of samples.
        dt: Sampling time [s] (the paper's 10 ms).
        control_interval: Zero-order-hold period [s], a multiple of ``dt`` (20 ms).
        substeps: RK4 steps of the plant per sample, ≥ 1.
        saturate: Clip the torque to ``robot.tau_max`` as an actuator would; each
            clipped call is flagged in ``stats["clipped"]``.
        disturbance: Optional ``disturbance(t, x) -> τ_ext``, joint torques [N·m] of
            shape (nv,) added to the plant (held over each sample), for pushes.
        progress: Optional ``progress(done, total)`` callback, once per sample.

    Returns:
        The :class:`Trajectory`, with one stats entry per control call.

    Raises:
        ParamsError: ``x0`` has the wrong shape or is not finite, or a time is not
            positive or not a multiple of ``dt``.
    """
    x = np.array(x0, dtype=float).reshape(-1)
    nx = robot.nq + robot.nv
    if x.shape != (nx,):
        raise ParamsError("x0", np.asarray(x0).tolist(), f"must have {nx} entries (θ, θ̇)")
    if not np.all(np.isfinite(x)):
        raise ParamsError("x0", x.tolist(), "must be finite")
    for name, value in (("dt", dt), ("duration", duration)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ParamsError(name, value, "must be a positive number of seconds")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise ParamsError("substeps", substeps, "must be an integer >= 1")
    hold = _steps("control_interval", control_interval, dt)
    samples = int(round(duration / dt))
    if samples < 1:
        raise ParamsError("duration", duration, f"must be at least dt = {dt} [s]")

    nq, nu = robot.nq, robot.nu
    t = dt * np.arange(samples + 1)
    xs = np.empty((samples + 1, nx))
    us = np.empty((samples, nu))
    xs[0] = x
    control_t: list[float] = []
    stats: dict[str, list[Any]] = {}
    h = dt / substeps
    u = np.zeros(nu)
    tau_max = robot.tau_max
    status = "ok"

    reset = getattr(controller, "reset", None)
    if callable(reset):
        reset(x.copy())
    step_info = getattr(controller, "step_info", None)
    calls = 0

    for k in range(samples):
        if k % hold == 0:
            u, info = _control(controller, t[k], x, u, step_info)
            if saturate:
                clipped = np.clip(u, -tau_max, tau_max)
                info["clipped"] = bool(np.any(clipped != u))
                u = clipped
            _record(stats, info, calls)
            control_t.append(t[k])
            calls += 1
        us[k] = u
        tau_ext = None if disturbance is None else np.asarray(disturbance(t[k], x), float)
        for _ in range(substeps):
            x = robot.rk4_step(x, u, h, tau_ext)
        if not np.all(np.isfinite(x)):
            status = f"diverged: non-finite state at t = {t[k + 1]:.3f} s"
            samples = k
            break
        xs[k + 1] = x
        if progress is not None:
            progress(k + 1, len(t) - 1)

    xs, us, t = xs[: samples + 1], us[:samples], t[: samples + 1]
    ee = np.empty((samples + 1, 2))
    ee_vel = np.empty((samples + 1, 2))
    for k in range(samples + 1):
        q, v = xs[k, :nq], xs[k, nq:]
        ee[k] = robot.end_effector(q)
        ee_vel[k] = robot.end_effector_velocity(q, v)
    return Trajectory(
        t=t,
        q=xs[:, :nq].copy(),
        v=xs[:, nq:].copy(),
        u=us,
        ee=ee,
        ee_vel=ee_vel,
        control_t=np.asarray(control_t),
        stats={name: _as_array(values) for name, values in stats.items()},
        status=status,
        meta={
            "dt": dt,
            "control_interval": control_interval,
            "substeps": substeps,
            "duration": float(t[-1]),
            "saturate": saturate,
            "limits": limits_record(robot),
            "robot": robot_record(robot),
        },
    )


def _control(
    controller: Callable[[float, np.ndarray], np.ndarray],
    t: float,
    x: np.ndarray,
    u_previous: np.ndarray,
    step_info: Callable[[], Mapping[str, Any]] | None,
) -> tuple[np.ndarray, dict[str, Any]]:
    """Call the controller; on an exception or a bad torque, hold the previous one."""
    start = time.perf_counter()
    info: dict[str, Any] = {}
    try:
        u = np.asarray(controller(t, x.copy()), dtype=float).reshape(u_previous.shape)
        if not np.all(np.isfinite(u)):
            raise FloatingPointError(f"non-finite torque {u.tolist()}")
        fallback = False
    except Exception as error:  # a run never dies of its controller: record it
        u = u_previous
        fallback = True
        info["error"] = f"{type(error).__name__}: {error}"
    elapsed = time.perf_counter() - start
    if step_info is not None and "error" not in info:
        info.update(step_info())
    info.setdefault("solve_time", elapsed)
    info["fallback"] = bool(info.get("fallback", False) or fallback)
    return u.copy(), info


def _record(stats: dict[str, list[Any]], info: Mapping[str, Any], index: int) -> None:
    """Append one control call's info; keys first seen late are back-filled."""
    for name, value in info.items():
        column = stats.get(name)
        if column is None:
            column = stats[name] = [_missing(value)] * index
        column.append(value)
    for name, column in stats.items():
        if len(column) < index + 1:
            column.append(_missing(column[0]))


def _missing(example: Any) -> Any:
    """Placeholder for a stat that a call did not report."""
    if isinstance(example, str):
        return ""
    if isinstance(example, (bool, np.bool_)):
        return False
    return math.nan


def _as_array(values: list[Any]) -> np.ndarray:
    """Stats as an array: strings stay strings, the rest become numbers."""
    if values and isinstance(values[0], str):
        return np.array(values, dtype=str)
    return np.asarray(values)
