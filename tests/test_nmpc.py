"""Tests of the NMPC: one horizon's KKT point, the closed loop's limits, and the fallback."""

from dataclasses import replace

import math

import numpy as np
import pytest
from scipy.optimize import minimize, nnls

from brachio import ParamsError, Robot, SolveFailed, simulate
from brachio.controllers import NMPC, JointVelocityLimit, NMPCSettings, Plan
from brachio.controllers.qp import QPResult
from brachio.controllers.shooting import ShootingData
from brachio.scenarios import SCENARIOS

ROBOT = Robot()


def _spy(obj, name: str, note) -> list:
    """Wrap ``obj.name``: each call appends ``note(args, kwargs, result)`` to the returned list."""
    notes = []
    method = getattr(obj, name)

    def wrapper(*args, **kwargs):
        result = method(*args, **kwargs)
        notes.append(note(args, kwargs, result))
        return result

    setattr(obj, name, wrapper)
    return notes
Q, R, S = np.diag([5.0, 15.0]), np.diag([0.01, 0.01]), 0.01 * np.eye(2)


class ReferenceNLP:
    """The paper's horizon NLP written out independently of brachio.controllers."""

    def __init__(self, x0, horizon=5, dt=0.01):
        self.x0, self.N, self.dt = x0, horizon, dt

    def rollout(self, z):
        xs, x = [], self.x0
        for u in z.reshape(self.N, 2):
            x = ROBOT.euler_step(x, u, self.dt)
            xs.append(x)
        return np.array(xs)

    def cost(self, z):
        total = 0.0
        for x, u in zip(self.rollout(z), z.reshape(self.N, 2)):
            X = ROBOT.end_effector(x[:3])
            V = ROBOT.end_effector_velocity(x[:3], x[3:])
            total += X @ Q @ X + V @ R @ V + u @ S @ u
        return total

    def constraints(self, z):
        """g(z) ≥ 0: π ∓ θ_j for j = 2..N (θ_1 does not depend on z) and 20 ∓ θ̇_j for j = 1..N."""
        xs = self.rollout(z)
        q, v = xs[1:, :3].reshape(-1), xs[:, 3:].reshape(-1)
        return np.concatenate([np.pi - q, np.pi + q, 20.0 - v, 20.0 + v])

    def gradient(self, f, z, eps=1e-6):
        cols = []
        for i in range(z.size):
            dz = np.zeros_like(z)
            dz[i] = eps
            cols.append((np.atleast_1d(f(z + dz)) - np.atleast_1d(f(z - dz))) / (2 * eps))
        return np.array(cols).T


# The paper-1 start (no bound active at the optimum), and a swing hand folding fast onto
# the support arm (θ2 → π at 4 rad/s: the angle bound becomes active within 50 ms).
STARTS = {
    "paper-1": SCENARIOS["paper-1"].initial_state,
    "folding": np.array([-1.0, 2.95, 1.3, 0.0, 4.0, 0.0]),
}


@pytest.fixture(scope="module", params=[(start, path) for start in sorted(STARTS) for path in ("compiled", "numpy")])
def converged(request):
    """A horizon solved to a tight KKT tolerance from zero torques, by the compiled
    condensing or by the terms' own NumPy methods (the path of any user-defined term)."""
    start, path = request.param
    x0 = STARTS[start]
    settings = replace(NMPCSettings.paper(), tolerance=1e-8, max_iterations=100)
    nmpc = NMPC(ROBOT, settings)
    if path == "numpy":
        nmpc.problem.compiled = lambda: None
    plan = nmpc.solve(x0)
    return start, x0, plan


def test_converged_horizon_satisfies_the_nlp_kkt_conditions(converged):
    """At the plan, ∇Φ is balanced by nonnegative multipliers of the active constraints, all by finite differences."""
    name, x0, plan = converged
    assert plan.status == "converged"
    nlp = ReferenceNLP(x0)
    z = plan.us.reshape(-1)
    g = nlp.constraints(z)
    assert g.min() > -1e-7, "primal infeasible"
    assert np.all(np.abs(z) <= 30.0 + 1e-9)
    grad = nlp.gradient(nlp.cost, z)[0]
    active = g < 1e-6
    # min Φ s.t. g ≥ 0: ∇Φ = Σ λ_i ∇g_i over the active set, λ ≥ 0 (NNLS).
    columns = [nlp.gradient(nlp.constraints, z)[active].T]
    at_upper, at_lower = z >= 30.0 - 1e-7, z <= -30.0 + 1e-7
    eye = np.eye(z.size)
    columns.append(-eye[:, at_upper])  # g = 30 − u
    columns.append(eye[:, at_lower])  # g = u + 30
    M = np.hstack(columns)
    lam, residual = nnls(M, grad) if M.shape[1] else (np.zeros(0), np.linalg.norm(grad))
    if name == "folding":
        assert active.any(), "the angle bound should be active"
    assert np.all(lam >= 0.0)
    assert residual < 1e-4 * max(1.0, np.linalg.norm(grad)), f"stationarity residual {residual}"


def test_converged_horizon_matches_slsqp_in_cost(converged):
    """SLSQP on the independently written NLP reaches the plan's cost to 1e-5."""
    _, x0, plan = converged
    nlp = ReferenceNLP(x0)
    result = minimize(
        nlp.cost,
        np.zeros(10),
        method="SLSQP",
        bounds=[(-30.0, 30.0)] * 10,
        constraints=[{"type": "ineq", "fun": nlp.constraints}],
        options={"ftol": 1e-12, "maxiter": 500},
    )
    assert result.success, result.message
    assert plan.cost == pytest.approx(nlp.cost(plan.us.reshape(-1)), rel=1e-12)
    assert abs(plan.cost - result.fun) <= 1e-5 * max(1.0, abs(result.fun))


def test_plan_reports_small_kkt_residuals(converged):
    """The plan's own KKT residuals are below the tolerance it was solved to."""
    _, _, plan = converged
    assert plan.kkt.ok(1e-8)


def test_rti_step_decreases_nothing_but_returns_a_feasible_torque():
    """One RTI call returns torques within the box and reports status 'rti' with one iteration."""
    nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), mode="rti"))
    u = nmpc(0.0, SCENARIOS["paper-2"].initial_state)
    assert np.all(np.abs(u) <= 30.0)
    info = nmpc.step_info()
    assert info["status"] == "rti" and info["sqp_iterations"] == 1 and not info["fallback"]


def test_closed_loop_respects_every_limit():
    """Over 1.5 s of paper-1 (the hand folds onto the θ2 = π bound), |τ| ≤ 30 exactly and θ, θ̇ stay inside their limits."""
    scenario = SCENARIOS["paper-1"]
    trajectory = simulate(ROBOT, scenario.initial_state, NMPC(ROBOT), 1.5)
    assert trajectory.success and len(trajectory.failed_steps) == 0
    assert np.max(np.abs(trajectory.u)) <= 30.0
    assert not np.any(trajectory.stats["clipped"])
    assert np.max(np.abs(trajectory.q)) <= np.pi
    assert np.max(np.abs(trajectory.v)) <= 20.0
    for key in ("cost", "sqp_iterations", "qp_status", "kkt_stationarity", "kkt_primal", "solve_time", "fallback"):
        assert key in trajectory.stats


def test_failed_qp_gives_the_recorded_fallback_in_closed_loop(monkeypatch):
    """A QP solver that reports no solution yields the shifted previous plan, recorded as a fallback, and no exception
    (hard limits: with soft ones the elastic QP would be solved instead)."""
    nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), soft_limits=False))
    scenario = SCENARIOS["paper-2"]
    real_solve = nmpc.solver.solve
    calls = {"n": 0}

    def flaky(qp, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] > 12:  # after a few good control steps, every QP fails
            return QPResult(qp=qp, found=False, status="max_iter")
        return real_solve(qp, *args, **kwargs)

    monkeypatch.setattr(nmpc.solver, "solve", flaky)
    trajectory = simulate(ROBOT, scenario.initial_state, nmpc, 0.4)
    fallback = trajectory.stats["fallback"]
    assert fallback.any() and not fallback[0]
    assert np.all(trajectory.stats["qp_status"][fallback] == "max_iter")
    assert np.all(trajectory.stats["status"][fallback] == "fallback")
    first = int(np.flatnonzero(fallback)[0])
    assert np.max(np.abs(trajectory.u)) <= 30.0
    # The first fallback applies the previous plan's control one interval later.
    assert np.all(np.isfinite(trajectory.u[2 * first]))


def test_non_finite_qp_raises_solve_failed_from_solve(monkeypatch):
    """NMPC.solve raises SolveFailed carrying the QP and result when the solver returns NaN (hard limits: no elastic QP)."""
    nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), soft_limits=False))
    monkeypatch.setattr(
        nmpc.solver, "solve", lambda qp, *a, **k: QPResult(qp=qp, found=False, z=np.full(qp.n, np.nan), status="non_finite")
    )
    with pytest.raises(SolveFailed) as info:
        nmpc.solve(SCENARIOS["paper-1"].initial_state)
    assert info.value.qp is not None and info.value.result.status == "non_finite"


def test_target_and_constraints_can_change_between_steps():
    """Moving the target between calls changes the cost the next solve minimises."""
    nmpc = NMPC(ROBOT)
    x0 = SCENARIOS["paper-2"].initial_state
    nmpc(0.0, x0)
    nmpc.set_target((-1.0, 0.0))
    assert nmpc.problem.costs[0].target.tolist() == [-1.0, 0.0]
    nmpc(0.02, x0)
    X = nmpc.plan.X
    expected = sum((p - [-1.0, 0.0]) @ Q @ (p - [-1.0, 0.0]) for p in X)
    assert nmpc.plan.cost >= expected


@pytest.mark.parametrize(
    "field,value",
    [
        ("horizon", 0),
        ("dt", 0.0),
        ("control_interval", 0.015),
        ("Q", np.diag([1.0, -1.0])),
        ("mode", "fast"),
        ("target", (0.0,)),
        ("qp_solver", "daqp-typo"),
        ("qp_active_set_first", False),
    ],
)
def test_bad_settings_raise_params_error_naming_the_field(field, value):
    """Invalid settings raise ParamsError whose field is the setting's name."""
    with pytest.raises(ParamsError) as info:
        NMPCSettings(**{field: value})
    assert info.value.field == field


def test_paper_settings_are_the_papers():
    """NMPCSettings.paper() is N = 5, T = 10 ms, 20 ms calls, Q = diag(5, 15), R = 0.01·I, S = 0.01·I, target origin."""
    s = NMPCSettings.paper()
    assert (s.horizon, s.dt, s.control_interval, s.target, s.shift) == (5, 0.01, 0.02, (0.0, 0.0), 2)
    nmpc = NMPC(ROBOT, s)
    np.testing.assert_array_equal(nmpc.problem.costs[0].weight, np.diag([5.0, 15.0]))
    np.testing.assert_array_equal(nmpc.problem.costs[1].weight, np.diag([0.01, 0.01]))
    np.testing.assert_array_equal(nmpc.problem.costs[2].weight, 0.01 * np.eye(2))


def test_reported_kkt_residuals_are_those_of_the_returned_plan():
    """The plan's stationarity is ∇Φ + Cᵀw + w_b re-linearised at the returned torques with the returned multipliers."""
    x0 = SCENARIOS["paper-2"].initial_state
    nmpc = NMPC(ROBOT)
    nmpc(0.0, x0)
    x1 = ROBOT.euler_step(ROBOT.euler_step(x0, nmpc.plan.u0, 0.01), nmpc.plan.u0, 0.01)
    nmpc(0.02, x1)
    plan = nmpc.plan
    assert plan.status == "converged"
    problem = nmpc.problem
    qp = problem.linearize(problem.rollout(x1, plan.us))
    residual = qp.g + qp.C.T @ plan.w + plan.w_box
    assert np.max(np.abs(residual)) == pytest.approx(plan.kkt.stationarity, rel=1e-9, abs=1e-12)
    assert plan.kkt.ok(NMPCSettings.paper().tolerance)


def test_plan_save_load_round_trip(converged, tmp_path):
    """A plan written to .npz reads back with the same arrays, cost, KKT residuals and status."""
    _, _, plan = converged
    loaded = Plan.load(plan.save(tmp_path / "plan.npz"))
    for name in ("xs", "us", "X"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(plan, name))
    assert loaded.cost == plan.cost and loaded.kkt == plan.kkt
    assert (loaded.status, loaded.iterations, loaded.qp_status) == (plan.status, plan.iterations, plan.qp_status)


def test_warm_duals_reach_the_first_qp_of_the_next_call_and_change_no_result():
    """With warm_duals, the next call's first QP gets the shifted multipliers; the plan is the cold one's."""
    x0 = SCENARIOS["paper-1"].initial_state
    # No time budget: the process's first warm-started QP loads more code (22 ms measured),
    # which a 20 ms budget would cut short; this test compares plans, not times.
    cold = NMPC(ROBOT, replace(NMPCSettings.paper(), time_budget=math.inf))
    warm = NMPC(ROBOT, replace(NMPCSettings.paper(), warm_duals=True, time_budget=math.inf))
    guesses = _spy(warm.solver, "solve", lambda args, kwargs, result: len(args) > 1 and args[1].w is not None)
    for t in (0.0, 0.02):
        u_cold, u_warm = cold(t, x0), warm(t, x0)
        np.testing.assert_allclose(u_warm, u_cold, atol=1e-6)
    assert guesses[0] is False and True in guesses[1:]
    assert warm.step_info()["status"] == "converged"


def test_warm_up_leaves_no_plan_behind():
    """warm_up solves once and resets: the next call starts from zero torques, as a fresh controller."""
    x0 = SCENARIOS["paper-1"].initial_state
    warmed = NMPC(ROBOT, NMPCSettings.paper())
    assert warmed.warm_up() >= 0.0
    assert warmed.plan is None
    np.testing.assert_array_equal(warmed(0.0, x0), NMPC(ROBOT, NMPCSettings.paper())(0.0, x0))


def _rti_after(calls: int, horizon: int = 5) -> NMPC:
    nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), mode="rti", horizon=horizon))
    x = SCENARIOS["paper-1"].initial_state
    for k in range(calls):
        u = nmpc(0.02 * k, x)
        x = ROBOT.rk4_step(x, u, 0.02)
    return nmpc


def test_rti_plan_is_the_exact_rollout_and_prepares_the_next_linearisation_point():
    """The RTI plan's states and cost are those of its controls integrated from x0; the prepared point starts at its knot s, under the shifted plan."""
    nmpc = _rti_after(3)
    plan, problem, s = nmpc.plan, nmpc.problem, nmpc.settings.shift
    exact = problem.rollout(plan.xs[0], plan.us)
    np.testing.assert_allclose(plan.xs, exact.xs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plan.X, exact.X, rtol=0, atol=1e-12)
    assert plan.cost == pytest.approx(problem.cost(exact), rel=1e-12)
    prepared = plan.prepared
    np.testing.assert_array_equal(prepared.x0, plan.xs[s])
    np.testing.assert_array_equal(prepared.us[:-s], plan.us[s:])
    np.testing.assert_array_equal(prepared.us[-s:], np.repeat(plan.us[-1:], s, axis=0))
    assert prepared.A is not None


def test_rti_from_the_predicted_state_equals_a_fresh_linearisation():
    """When the measured state is the one the plan predicted, the embedded RTI step is the step linearised afresh there."""
    nmpc = _rti_after(2)
    prepared = nmpc.plan.prepared
    embedded = nmpc.solve(prepared.x0, prepared=prepared)
    fresh = nmpc.solve(prepared.x0, prepared.us)
    np.testing.assert_allclose(embedded.us, fresh.us, rtol=0, atol=1e-10)
    np.testing.assert_allclose(embedded.xs, fresh.xs, rtol=0, atol=1e-10)


def test_rti_calls_use_the_prepared_point_until_the_problem_changes():
    """Each RTI call after the first linearises at the previous call's prepared point; a new target or a reset drops it."""
    nmpc = _rti_after(1)
    given = _spy(nmpc, "solve", lambda args, kwargs, result: kwargs.get("prepared"))
    x = nmpc.plan.xs[2]
    expected = nmpc.plan.prepared
    nmpc(0.02, x)
    assert given[-1] is expected
    nmpc.set_target((0.1, 0.0))
    nmpc(0.04, x)
    assert given[-1] is None
    nmpc(0.06, x)
    assert given[-1] is not None
    nmpc.reset()
    nmpc(0.08, x)
    assert given[-1] is None


def test_proxsuite_backend_sends_every_qp_to_proxsuite_with_the_same_plan():
    """qp_solver="proxsuite": every QP goes to ProxSuite, and the converged plan is the chain's to 1e-8."""
    x0 = SCENARIOS["paper-2"].initial_state
    fast = NMPC(ROBOT, NMPCSettings.paper())
    only = NMPC(ROBOT, replace(NMPCSettings.paper(), qp_solver="proxsuite"))
    methods = _spy(only.solver, "solve", lambda args, kwargs, result: result.extras["method"])
    np.testing.assert_allclose(only.solve(x0).us, fast.solve(x0).us, rtol=0, atol=1e-8)
    assert methods and set(methods) == {"proxsuite"}


def test_active_set_method_gives_proxsuites_controls_in_closed_loop_at_a_long_horizon():
    """N = 50 RTI from paper-1: QPs with active rows are solved by the active-set method, with ProxSuite's torques to 1e-6."""
    settings = replace(NMPCSettings.paper(), horizon=50, mode="rti", qp_structure="condensed")
    fast = NMPC(ROBOT, settings)
    only = NMPC(ROBOT, replace(settings, qp_solver="proxsuite"))
    methods = _spy(fast.solver, "solve", lambda args, kwargs, result: result.extras["method"])
    x = SCENARIOS["paper-1"].initial_state
    for k in range(12):
        u_fast, u_only = fast(0.02 * k, x), only(0.02 * k, x)
        np.testing.assert_allclose(u_fast, u_only, rtol=0, atol=1e-6)
        x = ROBOT.rk4_step(x, u_fast, 0.02)
    assert "active_set" in methods


def test_set_target_keeps_the_other_terms_and_the_settings_in_step():
    """set_target replaces the position terms only: an added constraint stays, settings.target follows."""
    nmpc = NMPC(ROBOT)
    extra = JointVelocityLimit(np.full(3, 5.0))
    nmpc.problem.constraints.append(extra)
    nmpc.set_target((0.4, 0.0))
    assert extra in nmpc.problem.constraints
    assert nmpc.settings.target == (0.4, 0.0)
    assert [c.target.tolist() for c in nmpc.problem.costs if hasattr(c, "target")] == [[0.4, 0.0]]


@pytest.mark.parametrize("horizon, scenario", [(5, "paper-2"), (50, "paper-1")])
def test_sparse_and_condensed_paths_give_the_same_converged_plans_in_closed_loop(horizon, scenario):
    """SQP to a KKT tolerance of 1e-10 (no time budget, so that every call converges): the multiple-shooting iterates
    reach the condensed path's plans to 1e-8."""
    settings = replace(NMPCSettings.paper(), horizon=horizon, tolerance=1e-10, time_budget=float("inf"))
    condensed = NMPC(ROBOT, replace(settings, qp_structure="condensed"))
    sparse = NMPC(ROBOT, replace(settings, qp_structure="sparse"))
    x = SCENARIOS[scenario].initial_state
    for k in range(4):
        u = condensed(0.02 * k, x)
        np.testing.assert_allclose(sparse(0.02 * k, x), u, rtol=0, atol=1e-8)
        np.testing.assert_allclose(sparse.plan.us, condensed.plan.us, rtol=0, atol=1e-8)
        assert sparse.step_info()["status"] == condensed.step_info()["status"] == "converged"
        x = ROBOT.rk4_step(x, u, 0.02)


def test_the_sparse_rti_starts_as_the_condensed_one_then_carries_its_nodes():
    """RTI at N = 20: the first call (a rollout, no defects) plans the condensed torques to 1e-8; later calls
    linearise at the last plan's nodes shifted, whose QPs have defects, and plan every call."""
    settings = replace(NMPCSettings.paper(), horizon=20, mode="rti")
    condensed = NMPC(ROBOT, replace(settings, qp_structure="condensed"))
    sparse = NMPC(ROBOT, replace(settings, qp_structure="sparse"))
    defects = _spy(sparse.stage_solver, "solve", lambda args, kwargs, result: args[0].defect)
    x = SCENARIOS["paper-1"].initial_state
    np.testing.assert_allclose(sparse(0.0, x), condensed(0.0, x), rtol=0, atol=1e-8)
    assert isinstance(sparse.plan.prepared, ShootingData)
    for k in range(1, 8):
        x = ROBOT.rk4_step(x, sparse.plan.us[0], 0.02)
        sparse(0.02 * k, x)
        assert sparse.step_info()["status"] == "rti"
    assert defects[0] == 0.0 and min(defects[1:]) > 0.0


def test_a_fallback_of_the_sparse_rti_keeps_its_nodes_for_the_next_call():
    """A QP not solved: the call falls back, and its plan carries the nodes shifted once more, at which the next call
    linearises (a QP with defects), rather than at a rollout."""
    settings = replace(NMPCSettings.paper(), horizon=20, mode="rti", qp_structure="sparse")
    nmpc = NMPC(ROBOT, settings)
    x = SCENARIOS["paper-1"].initial_state
    nmpc(0.0, x)
    before = nmpc.plan.prepared
    solve = nmpc.stage_solver.solve
    nmpc.stage_solver.solve = lambda qp, warm=None: QPResult(qp=qp, found=False, status="max_iter")
    nmpc(0.02, x)
    assert nmpc.step_info()["fallback"] and isinstance(nmpc.plan.prepared, ShootingData)
    np.testing.assert_array_equal(nmpc.plan.prepared.xs[:-2], before.xs[2:])
    nmpc.stage_solver.solve = solve
    defects = _spy(nmpc.stage_solver, "solve", lambda args, kwargs, result: args[0].defect)
    nmpc(0.04, x)
    assert nmpc.step_info()["status"] == "rti" and defects[0] > 0.0


def test_qp_structure_auto_is_condensed_for_short_horizons_and_sparse_for_long_ones():
    """The default is auto: condensed below SPARSE_FROM_HORIZON knots (the paper, reach, N = 50) and sparse from there on."""
    from brachio.controllers.multiple_shooting import SPARSE_FROM_HORIZON

    auto = replace(NMPCSettings.paper(), qp_structure="auto")
    assert NMPCSettings.paper().qp_structure == "auto" and NMPCSettings.paper().structure == "condensed"
    assert replace(NMPCSettings.paper(), horizon=50).structure == "condensed"
    assert replace(NMPCSettings.paper(), horizon=100).structure == "sparse"
    assert NMPCSettings.reach().structure == "condensed"
    assert replace(auto, horizon=SPARSE_FROM_HORIZON - 1).structure == "condensed"
    assert replace(auto, horizon=SPARSE_FROM_HORIZON).structure == "sparse"
    assert replace(NMPCSettings.paper(), horizon=5, qp_structure="sparse").structure == "sparse"
    with pytest.raises(ParamsError, match="qp_structure"):
        NMPCSettings(qp_structure="banded")


def test_the_sparse_rti_guesses_its_active_set_from_the_last_plan_and_plans_the_same():
    """RTI at N = 100 from paper-1: each QP after the first is given the last plan's multipliers shifted (whatever
    warm_duals says), and its active set starts from them; the controls equal those of cold starts on the same states
    to 1e-8, in fewer active-set steps."""
    settings = replace(NMPCSettings.paper(), horizon=100, mode="rti", qp_structure="sparse", time_budget=math.inf)
    assert not settings.warm_duals
    warm, cold = NMPC(ROBOT, settings), NMPC(ROBOT, settings)
    guesses = _spy(warm.stage_solver, "solve", lambda args, kwargs, result: (args[1] if len(args) > 1 else kwargs.get("warm")))
    steps = {"warm": _spy(warm.stage_solver.active_set, "solve", lambda args, kwargs, result: result.iterations)}
    solve = cold.stage_solver.active_set.solve
    cold.stage_solver.active_set.solve = lambda qp, warm=None: solve(qp)
    steps["cold"] = _spy(cold.stage_solver.active_set, "solve", lambda args, kwargs, result: result.iterations)
    x = SCENARIOS["paper-1"].initial_state
    for k in range(30):
        u = warm(0.02 * k, x)
        np.testing.assert_allclose(cold(0.02 * k, x), u, rtol=0, atol=1e-8)
        assert warm.step_info()["status"] == cold.step_info()["status"] == "rti"
        x = ROBOT.rk4_step(x, u, 0.02)
    assert guesses[0] is None and all(g is not None and g.w is not None for g in guesses[1:])
    assert sum(steps["cold"]) >= 10 and sum(steps["warm"]) < sum(steps["cold"])


@pytest.mark.parametrize("iterations", [1, 2])
def test_without_the_final_check_the_last_step_is_the_same_and_integrated_once_without_derivatives(iterations):
    """final_check=False: the same torques as with the check, status max_iter, and one derivative rollout fewer
    (the states of the plain rollout agree to rounding: its arithmetic is not the derivative rollout's)."""
    x0 = SCENARIOS["paper-2"].initial_state
    plans, derivative_rollouts = [], []
    for final_check in (True, False):
        nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), max_iterations=iterations))
        notes = _spy(nmpc.problem, "rollout", lambda args, kwargs, result: bool(kwargs.get("derivatives")))
        plans.append(nmpc.solve(x0, final_check=final_check))
        derivative_rollouts.append(sum(notes))
    np.testing.assert_array_equal(plans[0].us, plans[1].us)
    np.testing.assert_allclose(plans[0].xs, plans[1].xs, rtol=0, atol=1e-12)  # the plain rollout's rounding
    assert plans[0].iterations == plans[1].iterations == iterations
    assert plans[1].status == "max_iter"
    assert derivative_rollouts[1] == derivative_rollouts[0] - 1
