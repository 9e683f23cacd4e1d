"""Where the time of a long-horizon RTI call goes: the bench's closed loop (paper-1, 200 samples, RTI, paper cost) at
each horizon, every call split into its parts by wrapping them (thread CPU time).

Per call: the QP solve (active set, interior point, and their iterations / active constraints), the linearisation
(``linearize_stages``), the nodes' restart, step and shift (``shooting``: integration with derivatives), the cost, and
the rest of the call (Python glue). Printed: medians over the calls and the sum per call of each part, and the
medians of the interior point's iterations and time per iteration.

    python benchmarks/horizon_profile.py [--horizons 50 200 400] [--samples 200] [--structure sparse]
"""

import argparse
import collections
import time
from dataclasses import replace

import numpy as np

from brachio import Robot
from brachio.controllers import NMPC, NMPCSettings, shooting
from brachio.scenarios import SCENARIOS
from brachio.simulate import simulate

PARTS = ("active_set", "interior_point", "polish", "linearize", "restart", "step", "shift", "cost")


def instrument(controller: NMPC, log: dict) -> None:
    """Wrap the call's parts so that each adds its thread CPU time to ``log[part]`` (and the solvers their details)."""

    def timed(name, fn, after=None):
        def wrapper(*args, **kwargs):
            start = time.thread_time()
            out = fn(*args, **kwargs)
            log[name] += time.thread_time() - start
            if after is not None:
                after(out)
            return out

        return wrapper

    solver = controller.stage_solver

    def note_active(result):
        log["as_calls"] += 1
        log["as_active"] += int(result.extras.get("active", 0))
        log["as_steps"] += int(result.iterations)
        log["as_found"] += bool(result.found)

    def note_ipm(result):
        log["ipm_calls"] += 1
        log["ipm_iterations"] += result.iterations

    solver.active_set.solve = timed("active_set", solver.active_set.solve, note_active)
    solver.interior_point.solve = timed("interior_point", solver.interior_point.solve, note_ipm)
    solver.polish.solve = timed("polish", solver.polish.solve)
    problem = controller.problem
    problem.linearize_stages = timed("linearize", problem.linearize_stages)
    problem.cost = timed("cost", problem.cost)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--horizons", type=int, nargs="+", default=[50, 200, 400])
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--structure", default="sparse")
    args = parser.parse_args()
    robot = Robot()
    case = replace(SCENARIOS["paper-1"], iterations=args.samples)
    base = replace(NMPCSettings.paper(), mode="rti", qp_structure=args.structure)
    originals = {name: getattr(shooting, name) for name in ("restarted", "stepped", "shifted")}
    for N in args.horizons:
        settings = replace(base, horizon=N)
        controller = NMPC(robot, settings)
        controller.warm_up()
        calls = []
        log = collections.Counter()
        instrument(controller, log)
        for name, key in (("restarted", "restart"), ("stepped", "step"), ("shifted", "shift")):
            fn = originals[name]

            def wrapper(*a, _fn=fn, _key=key, **k):
                start = time.thread_time()
                out = _fn(*a, **k)
                log[_key] += time.thread_time() - start
                return out

            setattr(shooting, name, wrapper)

        def measured(t, x, _c=controller):
            log.clear()
            start = time.thread_time()
            u = _c(t, x)
            total = time.thread_time() - start
            calls.append({"total": total, **log, "fallback": _c.step_info()["fallback"]})
            return u

        simulate(robot, case.initial_state, measured, case.duration, dt=case.dt, control_interval=settings.control_interval, substeps=case.substeps)
        for name, fn in originals.items():
            setattr(shooting, name, fn)
        total = np.array([c["total"] for c in calls]) * 1e3
        line = [f"N = {N:4d}: {len(calls)} calls, total median {np.median(total):7.2f} ms (mean {np.mean(total):7.2f})"]
        parts_sum = np.zeros(len(calls))
        for part in PARTS:
            v = np.array([c.get(part, 0.0) for c in calls]) * 1e3
            parts_sum += v
            line.append(f"  {part:15s} median {np.median(v):7.2f} ms  mean {np.mean(v):7.2f} ms")
        rest = total - parts_sum
        line.append(f"  {'rest':15s} median {np.median(rest):7.2f} ms  mean {np.mean(rest):7.2f} ms")
        ipm = [c for c in calls if c.get("ipm_calls")]
        it = np.array([c["ipm_iterations"] for c in ipm]) if ipm else np.zeros(1)
        per = np.array([c["interior_point"] / c["ipm_iterations"] * 1e3 for c in ipm if c["ipm_iterations"]]) if ipm else np.zeros(1)
        active = np.array([c.get("as_active", 0) for c in calls])
        line.append(
            f"  interior point on {len(ipm)} calls, iterations median {np.median(it):.0f} (max {np.max(it)}), "
            f"{np.median(per):.3f} ms an iteration; active set found on {sum(c.get('as_found', 0) for c in calls)}, "
            f"active constraints median {np.median(active):.0f} (max {np.max(active)}), steps median "
            f"{np.median([c.get('as_steps', 0) for c in calls]):.0f}; fallbacks {sum(c['fallback'] for c in calls)}"
        )
        print("\n".join(line), flush=True)


if __name__ == "__main__":
    main()
