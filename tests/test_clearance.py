"""Specification of controllers.clearance: link-to-sphere clearance as rows of the horizon."""

from dataclasses import replace

import numpy as np
import pytest

import brachio
from brachio import ParamsError
from brachio.collision import Clearance
from brachio.line import Sphere
from brachio.controllers import NMPC, NMPCSettings, build_problem
from brachio.controllers.clearance import ClearanceLimit

PAPER_2 = np.array([-3 * np.pi / 4, -np.pi / 2, np.pi / 4, 0.0, 0.0, 0.0])
SPHERE = Sphere(-0.7, 0.0, 0.25)  # on the line, between the two hands of paper-2


@pytest.fixture(scope="module")
def robot():
    return brachio.Robot()


def test_rows_meet_finite_differences_of_the_rollout(robot):
    """The condensed QP rows of the clearance are the derivative of its values in the controls."""
    problem = build_problem(robot, NMPCSettings(horizon=8))
    limit = ClearanceLimit(robot, [SPHERE, Sphere(0.5, -1.5, 0.3)], margin=0.02)
    rng = np.random.default_rng(0)
    us = rng.normal(0.0, 3.0, (8, 2))
    data = problem.rollout(PAPER_2, us, derivatives=True)
    problem.linearize(data)
    G, lower, upper = limit.qp_inequalities(data)
    value = limit.value(data).reshape(-1)
    np.testing.assert_allclose(lower, 0.02 - value)
    assert np.all(np.isinf(upper))
    h = 1e-6
    numeric = np.empty_like(G)
    for i in range(us.size):
        step = np.zeros(us.size)
        step[i] = h
        plus = limit.value(problem.rollout(PAPER_2, us + step.reshape(us.shape)))
        minus = limit.value(problem.rollout(PAPER_2, us - step.reshape(us.shape)))
        numeric[:, i] = (plus - minus).reshape(-1) / (2 * h)
    np.testing.assert_allclose(G, numeric, atol=1e-6)


def test_the_nmpc_keeps_every_link_off_the_sphere_in_closed_loop(robot):
    """With the rows, no link comes within 1 cm of the sphere at any sample; without them the arm
    passes through it."""
    clearance = Clearance(robot, [SPHERE])
    closest = {}
    for use in (False, True):
        settings = replace(NMPCSettings.reach(), obstacles=(SPHERE,) if use else ())
        controller = NMPC(robot, settings)
        run = brachio.simulate(robot, PAPER_2, controller, duration=3.0, dt=0.01, control_interval=0.02, substeps=4)
        closest[use] = min(clearance.distances(q).min() for q in run.q)
    assert closest[False] < 0.0
    assert closest[True] >= 0.01


def test_settings_obstacles_build_the_rows_and_survive_a_new_target(robot):
    """NMPCSettings.obstacles puts a ClearanceLimit in the problem; set_target keeps it; a non-sphere is refused."""
    nmpc = NMPC(robot, replace(NMPCSettings.reach(), obstacles=(SPHERE,), clearance_margin=0.03))
    (limit,) = [c for c in nmpc.problem.constraints if isinstance(c, ClearanceLimit)]
    assert limit.margin == 0.03 and limit.clearance.spheres == (SPHERE,)
    nmpc.set_target((0.5, 0.0))
    assert limit in nmpc.problem.constraints
    with pytest.raises(ParamsError, match=r"obstacles\[0\]"):
        NMPCSettings(obstacles=((0.0, 0.0, 0.2),))


def test_a_bad_margin_is_refused(robot):
    """A negative or non-finite margin is a ParamsError naming clearance.margin."""
    for margin in (-0.01, float("inf")):
        with pytest.raises(ParamsError, match=r"clearance\.margin"):
            ClearanceLimit(robot, [SPHERE], margin=margin)
