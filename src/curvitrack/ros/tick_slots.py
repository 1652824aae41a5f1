"""When the ``curvitrack-ros`` node ticks (docs/ros.md, "How it runs"): one rule for the node
and for the offline reference of a replay (tests/test_ros_node.py), in whole nanoseconds of the
ROS clock, so that a replay on ``/clock`` ticks at the same times as the reference.

The ROS time is cut into slots of one period ``P`` (``1 / ~rate``); slot ``n`` is
``(n P, (n + 1) P]``. Every slot gets one tick:

- with ``tick_on_pose`` (the default): at the first time inside the slot at which a marker pose
  is waiting (the pose's arrival, or the slot's opening for a pose that arrived after the
  previous tick), else at the slot's end; a pose's wait for its command is then the tick's own
  time instead of up to one period;
- without: at the slot's end (the fixed grid: the multiples of ``P``).

A tick that comes late (a coarse ``/clock``, a loaded machine) is at the first time the node sees
at or after the slot's end; the next slot is then the one that ends after that time, so the
command rate stays ``1 / P`` and the ticks increase strictly. Ticks are at most ``2 P`` apart
(a pose at a slot's start, none in the next) and, on the wall clock, a few microseconds apart at
least.
"""

from __future__ import annotations


class TickSlots:
    """The tick rule (module docstring) of one flight, times in ROS nanoseconds.

    Args:
        period_ns: the slot length ``P`` [ns], > 0.
        tick_on_pose: tick at a waiting pose (True) or on the fixed grid only (False).
    """

    def __init__(self, period_ns: int, tick_on_pose: bool) -> None:
        if period_ns <= 0:
            raise ValueError(f"period_ns must be > 0, got {period_ns}")
        self.period_ns, self.tick_on_pose = int(period_ns), bool(tick_on_pose)
        self.slot: int | None = None  # the slot waiting for its tick (None: not started)
        self.last_ns: int | None = None  # the latest tick

    @property
    def started(self) -> bool:
        return self.slot is not None

    def start(self, now_ns: int) -> None:
        """A flight starts at ``now_ns``: the first slot is the one holding ``now_ns`` (a time on
        the grid ticks at once)."""
        self.slot, self.last_ns = -(-now_ns // self.period_ns) - 1, None

    def deadline_ns(self) -> int:
        """The end of the waiting slot: the latest time of its tick."""
        assert self.slot is not None, "start() first"
        return (self.slot + 1) * self.period_ns

    def wake_ns(self, pose_waiting: bool) -> int:
        """The earliest time at which :meth:`due` can become true without a new arrival."""
        if self.tick_on_pose and pose_waiting:
            assert self.slot is not None, "start() first"
            opened = max(self.slot * self.period_ns, self.last_ns or 0)
            return min(opened + 1, self.deadline_ns())
        return self.deadline_ns()

    def due(self, now_ns: int, pose_waiting: bool) -> bool:
        """Whether the node ticks at ``now_ns``, given whether a marker pose is waiting."""
        if self.slot is None or (self.last_ns is not None and now_ns <= self.last_ns):
            return False
        return now_ns >= self.deadline_ns() or (
            self.tick_on_pose and pose_waiting and now_ns > self.slot * self.period_ns
        )

    def ticked(self, now_ns: int) -> None:
        """Record the tick at ``now_ns`` (after :meth:`due` said so): the next slot waits."""
        assert self.slot is not None, "start() first"
        self.slot = max(self.slot + 1, now_ns // self.period_ns)
        self.last_ns = now_ns

    def jumped_back(self, now_ns: int) -> bool:
        """Whether the clock went back by more than a period from the latest tick (a looped
        bag, a restarted simulator): a new flight."""
        return self.last_ns is not None and now_ns < self.last_ns - self.period_ns
