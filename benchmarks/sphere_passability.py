"""Which grasp spacings around a warning sphere a robot can hold: the catch pose's clearance.

For each sphere diameter, sweeps the spacing of the two grasp points placed symmetrically
either side of the sphere and prints the largest clearance of the arms' capsules at the
catch pose (both hands on the line, the shoulder below) and the range of spacings that
keep 1 cm and 2 cm, from ``Line.check_passable``'s geometry.

    python benchmarks/sphere_passability.py [ROBOT.toml]
"""

import sys

import numpy as np

from brachio import ParamsError, RobotParams
from brachio.line import Line, Sphere


def passable(params: RobotParams, radius: float, spacing: float, margin: float) -> bool:
    half = spacing / 2.0
    line = Line([-half - 1.0, -half, half, half + 1.0], obstacles=(Sphere(0.0, 0.0, radius),))
    try:
        line.check_passable(params, margin=margin)
    except ParamsError:
        return False
    return True


def main() -> None:
    params = RobotParams.from_toml(sys.argv[1]) if len(sys.argv) > 1 else RobotParams.paper()
    l1, l2 = params.links[0].length, params.links[1].length
    print(f"arms {l1} m and {l2} m, capsule radii {params.links[0].radius} and {params.links[1].radius} m")
    print("| sphere diameter [m] | margin [m] | spacings that can be held [m] |")
    print("|---|---|---|")
    for diameter in (0.51, 0.91):
        radius = diameter / 2.0
        for margin in (0.01, 0.02):
            lowest = 2 * (radius + 0.05)  # the grasps' own gap (brachio.line.GRASP_GAP)
            spacings = np.arange(max(lowest, abs(l1 - l2) + 1e-3), l1 + l2, 0.005)
            ok = [s for s in spacings if passable(params, radius, s, margin)]
            span = f"{min(ok):.3f}–{max(ok):.3f}" if ok else "none"
            print(f"| {diameter} | {margin} | {span} |")


if __name__ == "__main__":
    main()
