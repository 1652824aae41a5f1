"""Reaching ROS 1: rospy present, the master online (one-line errors); a roscore of our own."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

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


class RosCore:
    """A ``roscore`` of our own on a free local port (the ROS tests, ``bench ros``); use as a
    context manager. ``env`` is the environment for its nodes (``ROS_MASTER_URI``, logs in
    ``folder``); this process's own environment gets the same ROS variables.

    Raises:
        InputError: rospy or roscore missing, or the master did not come up.
    """

    def __init__(self, folder: Path, timeout: float = 60.0) -> None:
        import rosgraph

        if shutil.which("roscore") is None:
            raise InputError("roscore is not installed (apt-get install ros-core; docs/ros.md)")
        port = free_port()
        self.folder = Path(folder)
        self.env = os.environ | {
            "ROS_MASTER_URI": f"http://127.0.0.1:{port}/",
            "ROS_HOSTNAME": "127.0.0.1",
            "ROS_HOME": str(self.folder),
            "ROS_LOG_DIR": str(self.folder / "log"),
            "PYTHONUNBUFFERED": "1",
        }
        os.environ.update({k: self.env[k] for k in ROS_VARIABLES})
        self.process = self.start(["roscore", "-p", str(port)], "roscore")
        deadline = time.monotonic() + timeout
        while not rosgraph.is_master_online():
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise InputError(f"roscore did not start: {self.log('roscore')}")
            time.sleep(0.1)

    def start(self, argv: list[str], name: str, env: dict | None = None) -> subprocess.Popen:
        """Start a process in its own session, output to ``folder/NAME.out``."""
        flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC  # a log for us, not a user's output
        out = os.open(self.folder / f"{name}.out", flags, 0o644)
        try:
            return subprocess.Popen(
                argv,
                env=self.env | (env or {}),
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        finally:
            os.close(out)  # the child keeps its own copy

    def log(self, name: str) -> str:
        """The end of a started process's output."""
        path = self.folder / f"{name}.out"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""

    def stop(self) -> None:
        stop_process(self.process)

    def __enter__(self) -> RosCore:
        return self

    def __exit__(self, *_exc) -> None:
        self.stop()


#: the environment variables a RosCore sets
ROS_VARIABLES = ("ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_HOME", "ROS_LOG_DIR")


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def stop_process(process: subprocess.Popen, timeout: float = 10.0) -> None:
    """SIGINT, then SIGKILL, to the session of a process started by :meth:`RosCore.start` (by
    its id: nothing else is touched)."""
    for sig in (signal.SIGINT, signal.SIGKILL):
        if process.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            process.wait(timeout)
