"""Live ROS 2 tests: real rclpy over Fast DDS on the loopback, each test on its own ROS_DOMAIN_ID.

They need Python 3.12 with the ROS 2 Jazzy wheels (``make test`` builds ``.venv-ros`` for them). Without rclpy they
skip, saying why, except in CI (``CI=true``), where a missing rclpy is a failure.
"""

from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

try:
    import rclpy  # noqa: F401
except ImportError as exc:
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        raise ImportError(
            f"the ROS 2 tests need rclpy in CI; {sys.executable} has none (make test builds .venv-ros)"
        ) from exc
    pytest.skip(
        "rclpy not installed (needs Python 3.12 and the ROS 2 Jazzy wheels: make test builds .venv-ros)",
        allow_module_level=True,
    )

BIN = Path(sys.executable).parent
_domains = itertools.count((os.getpid() * 7) % 60)


@pytest.fixture
def domain() -> int:
    """A ROS_DOMAIN_ID of this test alone (1..100)."""
    return 1 + (next(_domains) % 100)


class Procs:
    """Processes a test started, each in its own session; all are killed at teardown, also on failure."""

    def __init__(self, domain: int, tmp: Path) -> None:
        self.domain, self.tmp, self.procs = domain, tmp, []
        self.env = {
            **os.environ,
            "ROS_DOMAIN_ID": str(domain),
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "PYTHONUNBUFFERED": "1",
            "RCUTILS_COLORIZED_OUTPUT": "0",
        }

    def start(self, name: str, *argv: str) -> subprocess.Popen:
        with open(self.tmp / f"{name}.log", "w") as out:  # the child keeps its own copy of the descriptor
            p = subprocess.Popen(
                [str(BIN / argv[0]), *argv[1:]],
                env=self.env,
                stdout=out,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
            )
        p.log_path = self.tmp / f"{name}.log"  # type: ignore[attr-defined]
        self.procs.append(p)
        return p

    def node(self, params: Path, *extra: str) -> subprocess.Popen:
        return self.start("node", "contourfollow-ros", "--ros-args", "--params-file", str(params), *extra)

    def kill_all(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait(timeout=10)


@pytest.fixture
def procs(domain: int, tmp_path: Path) -> Iterator[Procs]:
    ps = Procs(domain, tmp_path)
    try:
        yield ps
    finally:
        ps.kill_all()


class Listener:
    """An rclpy node in the test process that records ``/cmd_vel`` and the status (wall time, value)."""

    def __init__(self, domain: int, stamped: bool = False) -> None:
        import rclpy
        from geometry_msgs.msg import Twist, TwistStamped
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import String

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("listener", context=self.ctx)
        self.cmds: list[tuple[float, float, float]] = []
        self.status: list[tuple[float, dict[str, Any]]] = []
        self.lock = threading.Lock()

        def on_cmd(m: Any) -> None:
            t = m.twist if stamped else m
            with self.lock:
                self.cmds.append((time.monotonic(), t.linear.x, t.angular.z))

        def on_status(m: Any) -> None:
            with self.lock:
                self.status.append((time.monotonic(), json.loads(m.data)))

        self.node.create_subscription(TwistStamped if stamped else Twist, "/cmd_vel", on_cmd, 100)
        self.node.create_subscription(String, "/contourfollow/status", on_status, 100)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.ctx.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # the context went down under the executor at close
                return

    def wait_for(self, what: Any, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            with self.lock:
                if what(self):
                    return True
            time.sleep(0.02)
        return False

    def close(self) -> None:
        import rclpy

        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)
        self.thread.join(timeout=2.0)


@pytest.fixture
def listener(domain: int) -> Iterator[Listener]:
    lst = Listener(domain)
    try:
        yield lst
    finally:
        lst.close()


def node_params(tmp: Path, scenario: str, **extra: Any) -> Path:
    """The scenario's ``contourfollow-ros`` parameter file (from ``ros-sim --print-node-params``), with ``extra``."""
    import yaml

    text = subprocess.run(
        [str(BIN / "contourfollow"), "ros-sim", scenario, "--print-node-params"],
        check=True,
        capture_output=True,
        text=True,
        timeout=60,
    ).stdout
    doc = yaml.safe_load(text)
    doc["contourfollow"]["ros__parameters"].update(extra)
    path = tmp / f"{scenario}-params.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def wait_exit(p: subprocess.Popen, timeout_s: float) -> int:
    try:
        return p.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{p.args[0]} still running after {timeout_s} s; its log:\n{p.log_path.read_text()[-2000:]}")
