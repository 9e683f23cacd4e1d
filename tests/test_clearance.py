"""Specification of controllers.clearance: link-to-sphere clearance as rows of the horizon."""

from dataclasses import replace

import numpy as np
import pytest
from horizon_reference import reference_qp

import brachio
from brachio import ParamsError
from brachio.collision import Clearance
from brachio.line import Sphere
from brachio.controllers import NMPC, NMPCSettings, build_problem
from brachio.controllers.clearance import SLACK_CURVATURE, ClearanceLimit, ClearanceSlack, clearance_rows
from brachio.controllers.qp import QP
from brachio.controllers.solvers.proxsuite import ProxSuiteSolver

PAPER_2 = np.array([-3 * np.pi / 4, -np.pi / 2, np.pi / 4, 0.0, 0.0, 0.0])
SPHERE = Sphere(-0.7, 0.0, 0.25)  # on the line, between the two hands of paper-2


@pytest.fixture(scope="module")
def robot():
    return brachio.Robot()


@pytest.mark.parametrize("half_step", [0.0, 0.01])
def test_jacobians_meet_finite_differences_of_the_clearances(robot, half_step):
    """The term's own ∂d/∂x_j is the central difference of its clearances in the angles and the speeds (zero
    in the speeds at the knots); the half-step rows are the clearances at θ_j − h·θ̇_j."""
    problem = build_problem(robot, NMPCSettings(horizon=4))
    spheres = [SPHERE, Sphere(0.5, -1.5, 0.3)]
    limit = ClearanceLimit(robot, spheres, margin=0.02, half_step=half_step)
    data = problem.rollout(PAPER_2, np.random.default_rng(1).normal(0.0, 3.0, (4, 2)), derivatives=True)
    value, jx, ju = limit.blocks(data)
    r = Clearance(robot, spheres).size
    assert limit.size == (2 * r if half_step else r)
    assert value.shape == (4, limit.size) and np.all(ju == 0.0) and np.all(jx[:, :r, 3:] == 0.0)
    if half_step:
        back = [Clearance(robot, spheres).distances(x[:3] - half_step * x[3:]) for x in data.xs[1:]]
        np.testing.assert_allclose(value[:, r:], back, atol=1e-12)
    h = 1e-6
    for k in range(6 if half_step else 3):
        moved = []
        for sign in (1.0, -1.0):
            xs = data.xs.copy()
            xs[1:, k] += sign * h
            moved.append(limit.blocks(type(data)(x0=data.x0, us=data.us, xs=xs, X=data.X, Xdot=data.Xdot))[0])
        np.testing.assert_allclose(jx[:, :, k], (moved[0] - moved[1]) / (2 * h), atol=1e-7, err_msg=f"∂d/∂θ{k + 1}")


@pytest.mark.parametrize("half_step", [0.0, 0.01])
def test_rows_meet_finite_differences_of_the_rollout_on_the_path_of_every_term(robot, half_step):
    """Appended to a problem, the clearance is laid out with the built-in terms and its QP rows, from the one
    compiled condensing, are the derivative of its values in the controls (half-step rows included)."""
    problem = build_problem(robot, NMPCSettings(horizon=8))
    limit = ClearanceLimit(robot, [SPHERE, Sphere(0.5, -1.5, 0.3)], margin=0.02, half_step=half_step)
    problem.constraints.append(limit)
    layout = problem.layout()
    assert layout.constraints[-1] is limit and len(layout.constraints) == 3  # after the angle and speed limits
    rng = np.random.default_rng(0)
    us = rng.normal(0.0, 3.0, (8, 2))
    data = problem.rollout(PAPER_2, us, derivatives=True)
    qp = problem.linearize(data)
    rows = slice(qp.n_in - 8 * limit.size, qp.n_in)
    G, lower, upper = qp.C[rows], qp.l[rows], qp.u[rows]
    value = limit.value(data).reshape(-1)
    # Under Euler the angles at knot 1 are constants: free rows (not its half-step rows, which read θ̇₁).
    knot_1 = np.arange(value.size) < limit.clearance.size
    assert np.all(np.isinf(lower[knot_1])) and np.all(data.free_rows[rows][knot_1]) and not data.free_rows[rows][~knot_1].any()
    np.testing.assert_allclose(lower[~knot_1], 0.02 - value[~knot_1])
    assert np.all(np.isinf(upper))
    H, g, C, l, u, free = reference_qp(problem, problem.rollout(PAPER_2, us, derivatives=True))
    np.testing.assert_allclose(qp.C, C, rtol=0, atol=1e-12)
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


def _toy_qp(lower):
    """min ½‖z‖² − z₁ over z ∈ [−5, 5]², rows z₁ ≥ lower[0] and −z₁ ≥ lower[1] (clearance rows), z₂ ≤ 3."""
    C = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    return QP(np.eye(2), np.array([-1.0, 0.0]), C, np.array([*lower, -np.inf]), np.array([np.inf, np.inf, 3.0]),
              np.full(2, -5.0), np.full(2, 5.0))  # fmt: skip


def test_the_slack_form_is_exact_where_the_clearance_rows_can_be_met():
    """A feasible QP has the same solution and multipliers with slacks on its clearance rows, and they are 0."""
    qp = _toy_qp([1.5, -4.0])  # z₁ ≥ 1.5 is active
    slack = ClearanceSlack(np.array([0, 1]), penalty=100.0)
    hard = ProxSuiteSolver(infeasibility_solving=False).solve(qp)
    rows = np.array([0, 1])
    soft = slack.harden(ProxSuiteSolver(infeasibility_solving=False).solve(slack.soften(qp, rows)), qp, rows)
    assert hard.found and soft.found
    np.testing.assert_allclose(soft.z, [1.5, 0.0], atol=1e-8)
    np.testing.assert_allclose(soft.z, hard.z, atol=1e-8)
    np.testing.assert_allclose(soft.w, hard.w, atol=1e-6)
    assert soft.extras["clearance_slack"] < 1e-8


def test_the_slack_form_solves_a_qp_the_clearance_rows_make_infeasible():
    """z₁ ≥ 1 and z₁ ≤ −1 cannot both hold: the hard QP fails; softening the rows the point z = 0 violates
    (both, by 1) gives a step that falls short of the two by the least in ℓ1, and reports the larger slack."""
    qp = _toy_qp([1.0, 1.0])
    slack = ClearanceSlack(np.array([0, 1]), penalty=100.0)
    assert not ProxSuiteSolver(infeasibility_solving=False, max_iter=200).solve(qp).found
    rows = slack.violated(np.array([1.0, 1.0, 0.0]))  # the rows' violations at Δ = 0
    np.testing.assert_array_equal(rows, [0, 1])
    soft = slack.harden(ProxSuiteSolver(infeasibility_solving=False).solve(slack.soften(qp, rows)), qp, rows)
    assert soft.found and soft.z.shape == (2,)
    # Any z₁ in [−1, 1] falls 2 short in all (s₀ = 1 − z₁, s₁ = 1 + z₁); the rest of the objective,
    # ½z₁² − z₁ + ½ε(s₀² + s₁²), is least at z₁ = 1/(1 + 2ε).
    z1 = 1.0 / (1.0 + 2.0 * SLACK_CURVATURE)
    np.testing.assert_allclose(soft.z, [z1, 0.0], atol=1e-6)
    np.testing.assert_allclose(soft.extras["clearance_slack"], 1.0 + z1, atol=1e-6)
    with pytest.raises(ParamsError, match="soft_penalty"):
        ClearanceSlack(np.array([0]), penalty=0.0)


def test_only_the_violated_clearance_rows_get_a_slack():
    """A row that the point meets stays hard: with z₁ ≥ 1 violated and z₁ ≤ 3 (as −z₁ ≥ −3) met, the step
    meets both, and only the first row has a slack."""
    qp = _toy_qp([1.0, -3.0])
    slack = ClearanceSlack(np.array([0, 1]), penalty=100.0)
    rows = slack.violated(np.array([1.0, 0.0, 0.0]))
    np.testing.assert_array_equal(rows, [0])
    soft_qp = slack.soften(qp, rows)
    assert soft_qp.n == 3 and soft_qp.C[0, 2] == 1.0 and soft_qp.C[1, 2] == 0.0
    soft = slack.harden(ProxSuiteSolver(infeasibility_solving=False).solve(soft_qp), qp, rows)
    np.testing.assert_allclose(soft.z, [1.0, 0.0], atol=1e-7)
    assert soft.extras["clearance_slack"] < 1e-7


def test_a_bound_the_point_overshoots_gets_a_slack_toward_it_beside_a_met_clearance_row():
    """Any row the point z = 0 violates is softened, toward its violated bound: the clearance row z₁ ≥ 1.5
    (below) and the bound z₂ ≤ −1 (above), which the box z₂ ≥ −0.5 makes infeasible. The step meets the
    clearance row, takes z₂ to −0.5, the bound's slack 0.5; the clearance rows' largest slack (0) is apart."""
    C = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    qp = QP(np.eye(2), np.array([-1.0, 0.0]), C, np.array([1.5, -4.0, -np.inf]), np.array([np.inf, np.inf, -1.0]),
            np.array([-5.0, -0.5]), np.full(2, 5.0))  # fmt: skip
    slack = ClearanceSlack(np.array([0, 1]), penalty=100.0)
    assert not ProxSuiteSolver(infeasibility_solving=False, max_iter=200).solve(qp).found
    rows = slack.violated(np.array([1.5, 0.0, 1.0]))  # row 0 below its bound by 1.5, row 2 above by 1
    np.testing.assert_array_equal(rows, [0, 2])
    soft_qp = slack.soften(qp, rows)
    assert soft_qp.C[0, 2] == 1.0 and soft_qp.C[2, 3] == -1.0 and soft_qp.C[1, 2:].tolist() == [0.0, 0.0]
    soft = slack.harden(ProxSuiteSolver(infeasibility_solving=False).solve(soft_qp), qp, rows)
    assert soft.found
    np.testing.assert_allclose(soft.z, [1.5, -0.5], atol=1e-6)
    np.testing.assert_allclose(soft.extras["slack"], 0.5, atol=1e-6)
    assert soft.extras["clearance_slack"] < 1e-6
    np.testing.assert_allclose(slack.shortfall(qp, rows, soft.z), 0.5, atol=1e-6)


def test_clearance_rows_are_where_the_layout_puts_the_clearance_limit(robot):
    """clearance_rows gives the QP rows whose values are the linearised clearances' margins less the clearances."""
    settings = replace(NMPCSettings(horizon=6), obstacles=(SPHERE,), clearance_margin=0.02)
    problem = build_problem(robot, settings)
    data = problem.rollout(PAPER_2, np.zeros((6, 2)), derivatives=True)
    qp = problem.linearize(data)
    rows = clearance_rows(problem.layout())
    clearance = Clearance(robot, [SPHERE])
    assert rows.size == 6 * clearance.size and rows[-1] == qp.n_in - 1
    expected = np.concatenate([0.02 - clearance.distances(x[:3]) for x in data.xs[1:]])
    first = clearance.size  # knot 1's angles are the start's under Euler: its rows are left free
    assert np.all(np.isneginf(qp.l[rows[:first]]))
    np.testing.assert_allclose(qp.l[rows[first:]], expected[first:], atol=1e-12)
    assert np.all(np.isinf(qp.u[rows]))


def test_a_start_with_a_link_inside_a_sphere_gives_a_plan_and_records_the_slack(robot):
    """The body hanging through a sphere: no step clears it within the first knots, yet the NMPC returns a
    plan, with the QPs whose clearance rows kept a slack counted and the largest slack [m] recorded."""
    x0 = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])  # both arms and the body straight down
    inside = Sphere(0.0, -2.2, 0.3)  # around the body's middle (shoulder at −1, body to −2.5)
    settings = replace(NMPCSettings.reach(), obstacles=(inside,), soft_limits=False)
    plan = NMPC(robot, settings).solve(x0)
    assert plan.soft_qps >= 1
    assert 0.2 < plan.slack < 0.4  # at least the body's depth in the sphere at knot 1, ~0.3 m + margin
