"""Does a line run repeat from one process to the next? Run it here and save its states.

    python benchmarks/line_repeat.py line-spheres 0 26 /tmp/a.npy   # in one process
    python benchmarks/line_repeat.py line-spheres 0 26 /tmp/b.npy   # in another
    python -c "import numpy as np; a, b = np.load('/tmp/a.npy'), np.load('/tmp/b.npy'); \
print((np.abs(a - b).max(axis=1) > 0).argmax())"                    # first sample that differs

Prints the file, a hash of the states, the catches and the smallest clearance
(``docs/obstacles.md``, fifth session).
"""

import hashlib
import sys

import numpy as np

from brachio.line_runs import line_run, run_line

if __name__ == "__main__":
    name, seed, duration, out = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
    trajectory, summary = run_line(line_run(name, seed=seed, duration=duration))
    states = np.asarray(trajectory.x)
    np.save(out, states)
    print(out, hashlib.sha1(states.tobytes()).hexdigest()[:12], summary.get("catches"), summary.get("min_clearance"))
