"""Controllers for brachiation robots: the interface and the NMPC of the paper.

The NMPC is built from small parts, each its own module: the term interface
(``terms``: a residual and its Jacobians per knot, written once) and the knot data
(``knots``), cost terms (``costs``), constraints (``constraints``), the condensed
horizon problem (``horizon``) and its one compiled condensing (``condensing``), the QP
data (``qp``) and its KKT residuals (``kkt``), the QP backends behind one interface
(``solvers``), the settings (``settings``), plans (``plan``), the SQP/RTI iteration
(``sqp``) and the controller (``nmpc``).
"""

from .brachiate import Brachiate, BrachiateSettings
from .constraints import Constraint, JointPositionLimit, JointVelocityLimit, TorqueLimit
from .controller import Controller, ZeroTorque
from .costs import CostTerm, HandPositionCost, HandVelocityCost, TorqueCost
from .horizon import HorizonData, HorizonProblem
from .nmpc import KKT, NMPC, NMPCSettings, Plan, build_problem
from .qp import QP, QPResult
from .solvers import QPSolver, WarmStart, make_solver

__all__ = [
    "Brachiate",
    "BrachiateSettings",
    "Constraint",
    "Controller",
    "CostTerm",
    "HandPositionCost",
    "HandVelocityCost",
    "HorizonData",
    "HorizonProblem",
    "JointPositionLimit",
    "JointVelocityLimit",
    "KKT",
    "NMPC",
    "NMPCSettings",
    "Plan",
    "QP",
    "QPResult",
    "QPSolver",
    "TorqueCost",
    "TorqueLimit",
    "WarmStart",
    "ZeroTorque",
    "build_problem",
    "make_solver",
]
