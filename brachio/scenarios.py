"""Named initial states and run settings: the paper's two simulations (section 4).

Plain records, no logic. ``paper-1`` starts with both arms stretched horizontally along
the line, ``paper-2`` with the arms partially stretched; in both the body hangs
straight down and both hands are on the line (``docs/design.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Scenario:
    """Initial state and timing of a closed-loop run.

    Attributes:
        name: Identifier used on the command line.
        description: One line for humans.
        x0: Initial state (θ1, θ2, θ3, θ̇1, θ̇2, θ̇3) in [rad] and [rad/s].
        iterations: Number of sampling intervals simulated.
        dt: Sampling time [s].
        control_interval: Zero-order-hold period of the controller [s].
        substeps: RK4 steps of the plant per sample.
    """

    name: str
    description: str
    x0: tuple[float, ...]
    iterations: int = 500
    dt: float = 0.01
    control_interval: float = 0.02
    substeps: int = 4

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return self.iterations * self.dt

    @property
    def initial_state(self) -> np.ndarray:
        """``x0`` as a float array."""
        return np.array(self.x0, dtype=float)


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "paper-1",
            "arms stretched along the line: hands at x = 0 and x = -2 m",
            (-math.pi, 0.0, math.pi / 2, 0.0, 0.0, 0.0),
        ),
        Scenario(
            "paper-2",
            "arms partially stretched: hands at x = 0 and x = -sqrt(2) m",
            (-3 * math.pi / 4, -math.pi / 2, math.pi / 4, 0.0, 0.0, 0.0),
        ),
    )
}
"""The scenarios by name."""
