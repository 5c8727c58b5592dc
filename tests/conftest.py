"""Fixtures of the topic-level integration tests (see rigtest.py)."""

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from rigtest import NodeProcess, isolated_domain_id, ros_env  # noqa: E402


def pytest_configure(config):
    # The test process itself joins the same isolated graph as the nodes it starts. Under
    # pytest-xdist (make test runs two workers) each worker is a run of its own: it inherits
    # the controller's environment, so it claims a domain of its own rather than share it.
    if os.environ.get('PYTEST_XDIST_WORKER'):
        os.environ['BEARING_TEST_DOMAIN_ID'] = str(isolated_domain_id())
    else:
        os.environ.setdefault('BEARING_TEST_DOMAIN_ID', str(isolated_domain_id()))
    os.environ['ROS_DOMAIN_ID'] = os.environ['BEARING_TEST_DOMAIN_ID']
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


@pytest.fixture
def rclpy_node(request):
    """An rclpy node in the test process, on the isolated domain."""
    import re

    import rclpy
    rclpy.init()
    node = rclpy.create_node('test_' + re.sub(r'\W', '_', request.node.name)[:50])
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


@pytest.fixture
def start_node(tmp_path):
    """start_node(pkg, exe, *args, env=None) -> NodeProcess; all are stopped at teardown."""
    started = []

    def _start(pkg, exe, *args, env=None):
        p = NodeProcess(pkg, exe, list(args), ros_env(env), tmp_path)
        started.append(p)
        return p

    yield _start
    for p in reversed(started):
        p.stop()
