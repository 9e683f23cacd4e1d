"""One process: the CPU time [ms] of a control call at N = 5 SQP, N = 5 RTI and N = 50 RTI, replayed.

Each controller records the states of a 2 s paper-1 closed loop, then answers that same
sequence of states seven times over (reset before each), each call timed in the
thread's CPU time; printed: the smallest of the seven medians. The same work in every
repetition, so that the machine's load shows as the spread, not in the minimum.
Alternate it between two installs, as ``alternate_old_new.py``:

    for i in 1 2 3 4 5; do for v in old line; do echo $v $(/work/venvs/$v/bin/python benchmarks/replay_calls.py); done; done
"""

import numpy as np
from replay_minima import CASES, replay_times  # benchmarks/ is on the path of a script run from it

print(" ".join(f"{np.median(replay_times(name, 7), axis=1).min() * 1e3:.4f}" for name in CASES))
