"""Two processes exchange bearing_msgs over real DDS on loopback, isolated domain."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rigtest import Collector, another_isolated_domain_id, ros_env, spin_until

pytestmark = pytest.mark.integration
HERE = Path(__file__).resolve().parent


def test_accelerometer_block_crosses_processes(rclpy_node, tmp_path):
    from bearing_msgs.msg import AccelerometerBlock
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    got = Collector()
    rclpy_node.create_subscription(AccelerometerBlock, 'accel/triaxial', got, 10)
    log = open(tmp_path / 'talker.log', 'w')
    talker = subprocess.Popen([sys.executable, str(HERE / 'plumbing_talker.py')], env=ros_env(),
                              stdout=log, stderr=subprocess.STDOUT)
    try:
        assert spin_until(rclpy_node, lambda: len(got) >= 3, timeout=30.0), \
            f'no blocks received; talker log:\n{(tmp_path / "talker.log").read_text()}'
    finally:
        talker.terminate()
        talker.wait(timeout=10)
    msgs = got.msgs()
    for m in msgs:
        n = m.num_samples
        assert m.sensor_id == 'triaxial' and list(m.channel_names) == ['x', 'y', 'z']
        data = np.frombuffer(m.data, dtype=np.float32).reshape(3, n)
        i = np.arange(m.first_sample_index, m.first_sample_index + n)
        # Content is a pure function of the stream sample index (see plumbing_talker.py).
        np.testing.assert_allclose(data[0], np.sin(2 * np.pi * 100.0 * i / m.sample_rate_hz),
                                   atol=1e-6)
        np.testing.assert_array_equal(data[1], np.float32(0.5))
        np.testing.assert_array_equal(data[2], (i % 7).astype(np.float32))
        # Header stamp = time of the first sample.
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        assert t == pytest.approx(m.first_sample_index / m.sample_rate_hz, abs=1e-9)
    idx = [m.first_sample_index for m in msgs]
    assert all(b - a == msgs[0].num_samples for a, b in zip(idx, idx[1:])), idx


def test_domain_is_isolated_from_other_domains(rclpy_node, tmp_path):
    """A talker on another domain id is not heard here, while a listener on that domain
    hears it (the positive control: without it, a talker that never published would pass)."""
    from bearing_msgs.msg import AccelerometerBlock
    got = Collector()
    rclpy_node.create_subscription(AccelerometerBlock, 'accel/triaxial', got, 10)
    other = another_isolated_domain_id()      # held by this run: no other run's nodes there
    assert other != int(os.environ['ROS_DOMAIN_ID'])
    env = ros_env({'ROS_DOMAIN_ID': other})
    talker = subprocess.Popen([sys.executable, str(HERE / 'plumbing_talker.py')], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    listener = subprocess.Popen([sys.executable, str(HERE / 'plumbing_listener.py'), '40'],
                                env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        # Spin here for as long as the other domain's listener needs to hear the talker,
        # and 2 s more (the talker publishes at 20 Hz: 40 more blocks it could leak).
        spin_until(rclpy_node, lambda: listener.poll() is not None, timeout=45.0)
        spin_until(rclpy_node, lambda: len(got) > 0, timeout=2.0)
        heard = listener.communicate(timeout=10)[0]
    finally:
        listener.kill()
        talker.terminate()
        talker.wait(timeout=10)
    assert listener.returncode == 0, \
        f'the listener on domain {other} did not hear the talker: {heard}'
    assert len(got) == 0


def test_this_process_holds_the_domain_its_nodes_use():
    """The run's domain is one this very process holds the lock of. Under pytest-xdist each
    worker inherits the controller's environment: were that domain kept, both workers' nodes
    would share one graph (the lock would be this worker's, the domain the controller's)."""
    import fcntl

    import rigproc
    domain = int(os.environ['ROS_DOMAIN_ID'])
    assert rigproc._DOMAIN_LOCK is not None and rigproc._DOMAIN_LOCK[0] == domain
    assert int(ros_env()['ROS_DOMAIN_ID']) == domain
    # And the lock is held: another open file description cannot take it.
    with open(rigproc._DOMAIN_LOCK[1].name, 'w') as f:
        with pytest.raises(OSError):
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
