"""QP backends behind one interface, and the registry that names them.

Each backend is one module with one :class:`~controllers.solvers.base.QPSolver`
subclass, ``solve(qp, warm) -> QPResult`` (:mod:`controllers.solvers.base`), registered
below under its name. ``NMPCSettings.qp_solver`` chooses one by that name, through
:func:`make_solver`. A new backend is one file and one :func:`register` line.

==============  ===============================================================
``"chain"``     the dual active-set method first, ProxSuite when it gives up (default)
``"proxsuite"`` dense ProxQP, one object reused across calls
``"active_set"`` the dual active-set method (Goldfarb–Idnani) alone
``"daqp"``      DAQP, a dual active-set solver in C (when ``daqp`` is installed)
==============  ===============================================================

The comparison that chose the default is in ``docs/qp-solvers.md``.
"""

from __future__ import annotations

import importlib.util
from typing import Any, Callable

from brachio.exceptions import ParamsError

from .active_set import ActiveSetSolver
from .base import QPSolver, WarmStart
from .chain import ChainSolver
from .proxsuite import ProxSuiteSolver

_BACKENDS: dict[str, Callable[..., QPSolver]] = {}
_OPTIONAL = {"daqp": "daqp"}  # backend -> the package it needs, when that is not installed


def register(name: str, factory: Callable[..., QPSolver]) -> None:
    """Make ``factory(eps_abs=..., max_iter=..., time_limit=..., **options)`` the backend ``name``."""
    if not (isinstance(name, str) and name):
        raise ParamsError("name", name, "must be a non-empty string")
    _BACKENDS[name] = factory


def available() -> tuple[str, ...]:
    """The registered backends' names, sorted."""
    return tuple(sorted(_BACKENDS))


def check_name(name: Any, field: str = "qp_solver") -> None:
    """Raise :class:`~brachio.exceptions.ParamsError` naming ``field`` unless ``name`` is a registered backend."""
    if not (isinstance(name, str) and name in _BACKENDS):
        hint = f" (for {name!r}: pip install {_OPTIONAL[name]})" if name in _OPTIONAL else ""
        raise ParamsError(field, name, f"must be one of the QP solvers {list(available())}{hint}")


def proxsuite_stage(solver: QPSolver) -> ProxSuiteSolver | None:
    """The ProxSuite backend inside ``solver`` (itself, or a chain's second stage), or None."""
    if isinstance(solver, ProxSuiteSolver):
        return solver
    return getattr(solver, "proxsuite", None)


def make_solver(name: str, **options: Any) -> QPSolver:
    """A new solver of the backend ``name``, with ``options`` (``eps_abs``, ``max_iter``, ``time_limit``, ...).

    Raises:
        ParamsError: ``name`` is not registered (the message lists those that are).
    """
    check_name(name, "qp_solver")
    return _BACKENDS[name](**options)


register("chain", ChainSolver)
register("proxsuite", ProxSuiteSolver)
register("active_set", ActiveSetSolver)


def _daqp(**options: Any) -> QPSolver:
    from .daqp import DAQPSolver  # imported on use: daqp is an optional dependency

    return DAQPSolver(**options)


if importlib.util.find_spec("daqp") is not None:
    register("daqp", _daqp)

__all__ = [
    "proxsuite_stage",
    "ActiveSetSolver",
    "ChainSolver",
    "ProxSuiteSolver",
    "QPSolver",
    "WarmStart",
    "available",
    "check_name",
    "make_solver",
    "register",
]
