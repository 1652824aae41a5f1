"""The node's tick rule (curvitrack.ros.tick_slots), without ROS: one tick per period, at a
pose's arrival or the period's end."""

import numpy as np
import pytest

from curvitrack.ros.tick_slots import TickSlots

P = 20_000_000  # 50 Hz


def _run(slots: TickSlots, arrivals: list[int], end_ns: int, step_ns: int):
    """Drive the rule as the node does: the clock in steps of ``step_ns`` (the spin loop's
    wake-ups), every pose at its arrival; return (tick times, each pose's wait [ns])."""
    slots.start(0)
    ticks, waits, waiting = [], [], []

    def tick(now):
        slots.ticked(now)
        ticks.append(now)
        waits.extend(now - a for a in waiting)
        waiting.clear()

    events = sorted({*range(0, end_ns + 1, step_ns), *arrivals})
    poses = sorted(arrivals)
    for now in events:
        if slots.due(now, bool(waiting)):
            tick(now)
        while poses and poses[0] == now:
            waiting.append(poses.pop(0))
            if slots.due(now, True):
                tick(now)
    return np.array(ticks), np.array(waits)


def test_poses_at_30_hz_tick_on_arrival_and_keep_the_rate():
    rng = np.random.default_rng(0)
    arrivals = [round(k * 1e9 / 30 + rng.uniform(0, 8e6)) for k in range(300)]  # 10 s, jitter
    ticks, waits = _run(TickSlots(P, True), arrivals, 10 * 10**9, 1_000_000)
    assert np.all(np.diff(ticks) > 0) and np.diff(ticks).max() <= 2 * P
    assert abs(len(ticks) - 10 * 10**9 / P) <= 1  # 50 Hz exactly
    slots = -(-ticks // P) - 1
    assert len(set(slots)) == len(slots)  # one tick per period
    assert np.median(waits) == 0 and np.mean(waits == 0) > 0.8  # most poses tick on arrival
    assert waits.max() < P + 1_000_000  # a second pose of a period waits for the next one


def test_the_fixed_grid_ticks_on_the_multiples_of_the_period():
    arrivals = [7_000_000, 33_000_000, 55_000_000]
    ticks, waits = _run(TickSlots(P, False), arrivals, 10 * P, 1_000_000)
    assert list(ticks) == [k * P for k in range(11)]
    assert list(waits) == [13_000_000, 7_000_000, 5_000_000]


def test_a_coarse_clock_ticks_late_but_once_per_period():
    """sim-ros' 25 ms clock at 50 Hz: every clock step passes a period's end."""
    ticks, _ = _run(TickSlots(P, True), [], 20 * 25_000_000, 25_000_000)
    assert list(ticks) == list(range(0, 20 * 25_000_000 + 1, 25_000_000))


def test_no_tick_twice_at_one_time_and_a_jump_back_is_seen():
    slots = TickSlots(P, True)
    slots.start(5 * P + 1)
    assert slots.due(5 * P + 1, True)
    slots.ticked(5 * P + 1)
    assert not slots.due(5 * P + 1, True)  # a pose arriving at the tick's time waits
    assert slots.wake_ns(True) == 6 * P + 1 and slots.wake_ns(False) == 7 * P
    assert not slots.jumped_back(4 * P + 2) and slots.jumped_back(4 * P)
    with pytest.raises(ValueError, match="period_ns"):
        TickSlots(0, True)
