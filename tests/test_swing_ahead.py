"""Specification of controllers.swing_ahead's limit_qps: the swing QPs' iteration limits."""

from dataclasses import replace

import brachio
from brachio.controllers import NMPC, NMPCSettings
from brachio.controllers.soft import QP_ITERATION_LIMITS
from brachio.controllers.solvers import proxsuite_stage
from brachio.controllers.swing_ahead import limit_qps
from brachio.line import Sphere


def test_limit_qps_bounds_proxsuite_and_with_spheres_its_inner_iterations():
    """Iteration limit set, no closest-feasible search; with spheres the inner iterations are bounded too,
    and a horizon without them gets ProxSuite's own inner limit back."""
    robot = brachio.Robot()
    settings = replace(NMPCSettings.reach(), soft_limits=False)
    nmpc = NMPC(robot, replace(settings, obstacles=(Sphere(-0.7, 0.0, 0.25),)))
    limit_qps(nmpc, 123)
    stage = proxsuite_stage(nmpc.solver)
    assert nmpc.solver.max_iter == 123 and not stage.infeasibility_solving
    assert stage.max_iter_in == QP_ITERATION_LIMITS[1]
    nmpc.settings = settings
    limit_qps(nmpc, 123)
    assert proxsuite_stage(nmpc.solver).max_iter_in == 1500
