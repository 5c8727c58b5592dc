"""Real nodes as separate processes over DDS: used by the integration tests and `make demo`.

Every test run gets its own ``ROS_DOMAIN_ID`` (derived from the pytest process id) and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, so that parallel runs and other ROS
graphs on the machine never see each other. Nodes are started with ``rig-run`` (the
``ros2 run`` equivalent: ament index, then ``<prefix>/lib/<pkg>/<exe>``) and stopped
with SIGINT, then SIGKILL if they do not exit.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable, List, Optional, Sequence

ROOT = Path(__file__).resolve().parents[1]


_DOMAIN_LOCK = None      # (domain id, open lock file) of this process
_EXTRA_LOCKS = []        # further domains held by this process (tests of isolation)


def _lock_free_domain(start: int, skip=()):
    import fcntl
    import tempfile
    for k in range(100):
        domain = 1 + (start + k) % 100
        if domain in skip:
            continue
        f = open(os.path.join(tempfile.gettempdir(), f'bearing_rig_domain_{domain}.lock'), 'w')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        return domain, f
    raise RuntimeError('all ROS domain ids 1..100 are held by other runs on this machine')


def isolated_domain_id() -> int:
    """A ROS_DOMAIN_ID for this run that no other run on this machine holds (1..100).

    Each run takes an exclusive lock on ``/tmp/bearing_rig_domain_<id>.lock`` for the
    lifetime of the process (released by the OS when it exits, even on a crash), starting
    from a pid-derived id, so concurrent test runs and demos never share a DDS domain.
    """
    global _DOMAIN_LOCK
    if _DOMAIN_LOCK is None:
        _DOMAIN_LOCK = _lock_free_domain(os.getpid() % 100)
    return _DOMAIN_LOCK[0]


def another_isolated_domain_id() -> int:
    """One more domain id, held like :func:`isolated_domain_id` (for isolation tests: a
    second graph that no other run shares)."""
    held = {isolated_domain_id()} | {d for d, _ in _EXTRA_LOCKS}
    _EXTRA_LOCKS.append(_lock_free_domain(isolated_domain_id(), held))
    return _EXTRA_LOCKS[-1][0]


def ros_env(extra: Optional[dict] = None) -> dict:
    """The environment for a node process of this test run."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = env.get('BEARING_TEST_DOMAIN_ID', str(isolated_domain_id()))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env.pop('ROS_STATIC_PEERS', None)
    if extra:
        env.update({k: str(v) for k, v in extra.items()})
    return env


class NodeProcess:
    """A node started as a separate process; its output is kept for assertions."""

    def __init__(self, pkg: str, exe: str, args: List[str], env: dict, log_dir: Path,
                 prefix: Sequence[str] = ()):
        """``prefix``: a command that runs the node inside something, e.g. ``nsenter -t PID -n
        -m``."""
        self.name = f'{pkg}/{exe}'
        self.log_path = log_dir / f'{pkg}.{exe}.{int(time.time() * 1000)}.log'
        self._log = open(self.log_path, 'w+b')
        self.proc = subprocess.Popen(
            [*prefix, sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'), pkg, exe, *args],
            env=env, stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True)

    def output(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors='replace')

    def wait_for_output(self, text: str, timeout: float = 20.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.output():
                return True
            if self.proc.poll() is not None:
                return text in self.output()
            time.sleep(0.1)
        return False

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, sig: int = signal.SIGINT, timeout: float = 10.0) -> int:
        """Send ``sig`` and wait; SIGKILL after ``timeout``. Returns the exit code."""
        if self.proc.poll() is None:
            try:
                self.proc.send_signal(sig)
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.kill_with_stacks()
        self._log.flush()
        return self.proc.returncode

    def kill_with_stacks(self) -> int:
        """SIGKILL a process that did not stop, after SIGUSR1 had it write every thread's
        Python stack into its log (``bearing_common.node.run_node`` registers that), so the
        log says where it hung. Returns the exit code."""
        if self.proc.poll() is None:
            try:
                self.proc.send_signal(signal.SIGUSR1)
                self.proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                pass
            try:        # the whole group: a process that SIGUSR1 ended may have children
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait(timeout=5)
        self._log.flush()
        return self.proc.returncode


def spin_until(node, predicate: Callable[[], bool], timeout: float) -> bool:
    """Spin an rclpy node until ``predicate()`` is true or ``timeout`` [s] passes."""
    import rclpy
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
        if predicate():
            return True
    return predicate()


def wait_matched(node, subs, timeout: float = 60.0) -> bool:
    """Spin until this side of every subscription in ``subs`` has matched a publisher
    (``Subscription.get_publisher_count()``): a volatile subscription drops what it is sent
    before that, though the publisher may already count it (docs/rig.md)."""
    return spin_until(node, lambda: all(s.get_publisher_count() >= 1 for s in subs), timeout)


def spin_until_quiet(node, got, quiet_s: float = 2.0, timeout: float = 30.0) -> None:
    """Spin an rclpy node until ``got`` (a sized collector) has not grown for ``quiet_s`` [s],
    at most ``timeout`` [s]: the end of a burst of results."""
    end = time.monotonic() + timeout
    last, t_last = -1, time.monotonic()
    while time.monotonic() < end:
        spin_until(node, lambda: False, 0.1)
        if len(got) != last:
            last, t_last = len(got), time.monotonic()
        elif time.monotonic() - t_last > quiet_s:
            return


class Collector:
    """Thread-safe list of received messages with their receive times."""

    def __init__(self):
        self.items = []
        self._lock = threading.Lock()

    def __call__(self, msg):
        with self._lock:
            self.items.append((time.monotonic(), msg))

    def msgs(self):
        with self._lock:
            return [m for _, m in self.items]

    def __len__(self):
        with self._lock:
            return len(self.items)
