"""Reaching ROS 1 from a command: rospy present, the master online (one-line errors)."""

from __future__ import annotations

from curvitrack.errors import InputError


def require_master() -> None:
    """Raise :class:`InputError` when rospy is missing or no ROS master answers."""
    try:
        import rosgraph
        import rospy  # noqa: F401
    except ImportError:
        raise InputError(
            "rospy (ROS 1) is not importable: install it and use a venv made with "
            "'/usr/bin/python3 -m venv --system-site-packages' (docs/ros.md)"
        ) from None
    if not rosgraph.is_master_online():
        raise InputError(f"no ROS master at {rosgraph.get_master_uri()}: start roscore first")
