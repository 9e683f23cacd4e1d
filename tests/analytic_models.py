"""The analytic models of the oracle's tests (seeded random ones included), their fixtures, and finite differences."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from brachio.analytic import BranchedThreeLink, TwoLink, rotation
from brachio.params import RobotParams
from reference_models import (
    random_robot_params,
    double_pendulum_urdf_path,
    two_link_from_double_pendulum_urdf,
)

PI = np.pi
N_STATES = 5  # random states per model and test

# Models ---------------------------------------------------------------------------


def random_two_link(rng: np.random.Generator) -> TwoLink:
    """Random two-link brachiator, COMs off the link lines, gravity in any direction."""
    gravity_angle = rng.uniform(-PI, PI)
    return TwoLink(
        mass=tuple(rng.uniform(0.2, 5.0, 2)),
        com=(tuple(rng.uniform(-1.0, 1.0, 2)), tuple(rng.uniform(-1.0, 1.0, 2))),
        inertia=tuple(rng.uniform(0.01, 1.0, 2)),
        joint_offset=tuple(rng.uniform(-1.0, 1.0, 2)),
        tip=tuple(rng.uniform(-1.0, 1.0, 2)),
        damping=tuple(rng.uniform(0.0, 1.0, 2)),
        gravity_vector=tuple(rng.uniform(1.0, 20.0) * rotation(gravity_angle) @ [1.0, 0.0]),
        base=tuple(rng.uniform(-1.0, 1.0, 2)),
    )


MODELS: dict[str, Callable[[], BranchedThreeLink | TwoLink]] = {
    "three_link_paper": lambda: BranchedThreeLink(RobotParams.paper()),
    **{
        f"three_link_random_{seed}": (
            lambda seed=seed: BranchedThreeLink(random_robot_params(np.random.default_rng(seed)))
        )
        for seed in range(3)
    },
    **{
        f"two_link_random_{seed}": (
            lambda seed=seed: random_two_link(np.random.default_rng(100 + seed))
        )
        for seed in range(3)
    },
    "double_pendulum_urdf": lambda: two_link_from_double_pendulum_urdf(
        double_pendulum_urdf_path()
    ),
}


@pytest.fixture(params=list(MODELS))
def model(request: pytest.FixtureRequest) -> BranchedThreeLink | TwoLink:
    """Every model under test: Table 1, random 3-link, random 2-link, double pendulum."""
    return MODELS[request.param]()


@pytest.fixture
def rng(request: pytest.FixtureRequest) -> np.random.Generator:
    """A generator seeded from the test's name, so that every test is reproducible."""
    return np.random.default_rng(sum(map(ord, request.node.name)))


def random_states(model, rng: np.random.Generator, n: int = N_STATES):
    """Yield ``n`` random (q, v, u) with |q| ≤ π, |v| ≤ 3 rad/s, |u| ≤ 5 N·m."""
    for _ in range(n):
        yield (
            rng.uniform(-PI, PI, model.nq),
            rng.uniform(-3.0, 3.0, model.nv),
            rng.uniform(-5.0, 5.0, model.nu),
        )


def undamped(model):
    """The same model with every joint damping set to zero."""
    if isinstance(model, TwoLink):
        return dataclasses.replace(model, damping=(0.0, 0.0))
    links = tuple(dataclasses.replace(link, damping=0.0) for link in model.params.links)
    return BranchedThreeLink(dataclasses.replace(model.params, links=links))


def cross(a: np.ndarray, b: np.ndarray) -> float:
    """Planar cross product a_x b_y − a_y b_x."""
    return float(a[0] * b[1] - a[1] * b[0])


# Finite differences ---------------------------------------------------------------


def gradient(f: Callable[[np.ndarray], float], x: np.ndarray, h: float) -> np.ndarray:
    """Central-difference gradient of a scalar function."""
    steps = h * np.eye(len(x))
    return np.array([(f(x + e) - f(x - e)) / (2.0 * h) for e in steps])


def jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, h: float) -> np.ndarray:
    """Central-difference Jacobian of a vector function, shape (len(f), len(x))."""
    steps = h * np.eye(len(x))
    return np.array([(f(x + e) - f(x - e)) / (2.0 * h) for e in steps]).T


def directional(f: Callable[[np.ndarray], np.ndarray], x, direction, h: float):
    """Central-difference derivative of f along ``direction``: d/dt f(x + t·direction)."""
    return (f(x + h * direction) - f(x - h * direction)) / (2.0 * h)


def lagrangian(model, q: np.ndarray, v: np.ndarray) -> float:
    """L = T − U from the model's own energy functions [J]."""
    return model.kinetic_energy(q, v) - model.potential_energy(q)


def imported_modules(module: str) -> set[str]:
    """The modules that brachio's ``module`` (a file name) imports, relative ones with their dots."""
    source = Path(__file__).parents[1] / "brachio" / module
    imported = set()
    for node in ast.walk(ast.parse(source.read_text())):
        if isinstance(node, ast.Import):
            imported |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add("." * node.level + (node.module or ""))
    return imported
