"""The time loop's cost measure (mpsfdm.shared.timeloop.drive's blocks, studies.common.loop_cost):
the same work timed in equal blocks of steps, priced by their median."""
import time

import numpy as np

from mpsfdm.shared.timeloop import COST_BLOCKS, drive
from studies.common import loop_cost


class Spinner:
    """A stepper whose step burns `per_step` s of thread CPU, `slow` times that in the steps [a, b),
    and keeps the thread CPU each step really took (`burned`: on a loaded virtual machine one clock
    read can take tens of microseconds, so a step overshoots its burn by that much)."""

    def __init__(self, per_step, slow=1.0, a=0, b=0):
        self.n, self.dt, self.per_step, self.slow, self.a, self.b = 0, 1.0, per_step, slow, a, b
        self.burned = []

    def advance(self, k):
        for _ in range(k):
            start = time.thread_time()
            end = start + self.per_step * (self.slow if self.a <= self.n < self.b else 1.0)
            now = start
            while now < end:
                now = time.thread_time()
            self.burned.append(now - start)
            self.n += 1


def test_blocks_partition_the_loop_and_their_median_prices_it():
    """400 steps of 0.5 ms of thread CPU each, those of the third block (160-240) four times slower,
    as a burst of contention would make them: the blocks' CPU sums to the loop's thread CPU (to
    0.5 %), the third block reads what its steps really burned over the others' (within 15 %; the
    median slow step burns 4x, their mean more when a burn is held up), and the median prices the
    loop at 400 times an ordinary step's burn within 10 % where the loop's total is 1.5x that and
    more; the spread says the same ratio less one (within 0.5).
    Reference: the spinner's own burn times (`Spinner.burned`), not the code under test."""
    n = 400
    run = Spinner(5e-4, slow=4.0, a=160, b=240)
    stops = {37, 101, 333}  # outputs that end stretches off the block ends
    wall, cpu, per_step = drive("test", run, n, stops, lambda k: None, lambda: [np.zeros(1)], 1.0, False)
    assert len(per_step) == COST_BLOCKS == 5
    steps = n // COST_BLOCKS
    assert abs(sum(r * steps for r in per_step) - cpu) < 5e-3 * cpu
    burned = np.array(run.burned)
    ordinary = float(np.median(np.r_[burned[:160], burned[240:]]))
    # The slow steps' median is the designed 4x; their mean, the block's reference, may read more:
    # under load one 2 ms burn was seen to take 11.8 ordinary steps (mean 4.17x over 80 steps).
    assert abs(np.median(burned[160:240]) / ordinary / 4.0 - 1) < 0.01
    slow = float(np.mean(burned[160:240])) / ordinary
    typical = np.median(per_step)
    assert abs(per_step[2] / typical / slow - 1) < 0.15, (per_step, slow)
    cost, low, high = loop_cost({"cpu_per_step_blocks_s": per_step, "n_steps": n, "cpu_time_s": cpu})
    assert abs(cost / (n * ordinary) - 1) < 0.1 and cpu > 1.5 * cost
    assert abs(high / low - 1 - (slow - 1)) < 0.5


def test_a_loop_shorter_than_the_blocks_times_each_step():
    """Three steps: three blocks of one step each (no empty block, no division by zero)."""
    _, cpu, per_step = drive("test", Spinner(1e-3), 3, set(), lambda k: None, lambda: [np.zeros(1)], 1.0, False)
    assert len(per_step) == 3 and all(r > 0.9e-3 for r in per_step)
