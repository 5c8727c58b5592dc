"""No message loss: a node that publishes a spectrum larger than Fast DDS's default
512 KiB shared-memory segment followed by small spectra on sibling topics (the long-window
diagnostic node of the demo) loses none of them in the bag, even when it exits 0.3 s after
its last burst (the demo stops the producers before the recorder).

Without the rig's Fast DDS profile (FASTRTPS_DEFAULT_PROFILES_FILE, docs/bags.md) this fails:
the later samples of a burst do not fit the publisher's segment, their first send is
dropped, and reliable delivery repairs them only on the writer's heartbeat (3 s by default),
so 0-6 of the 8 samples of a small-spectrum topic reached the bag (numbers in docs/bags.md).
"""
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rigtest import ROOT, ros_env

pytestmark = pytest.mark.integration
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bag_burst_talker import CHANNELS, TOPICS  # noqa: E402

PROFILE = ROOT / 'bearing_bag' / 'bearing_bag' / 'fastdds_no_loss.xml'
BURSTS = 4


def test_recorder_keeps_every_message_of_large_and_small_bursts(start_node, tmp_path):
    from rosbags.highlevel import AnyReader

    from bearing_bag.reader import BagReader
    dds = {'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE)}
    bag = tmp_path / 'burst'
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={bag}', env=dds)
    assert rec.wait_for_output('recording', 60.0), rec.output()
    log = open(tmp_path / 'talker.log', 'w')
    talker = subprocess.Popen([sys.executable, str(HERE / 'bag_burst_talker.py'), str(BURSTS),
                               '0.3', '0.3'], env=ros_env(dds), stdout=log,
                              stderr=subprocess.STDOUT)
    assert talker.wait(timeout=60) == 0, (tmp_path / 'talker.log').read_text()
    assert rec.stop(signal.SIGINT) == 0, rec.output()
    counts = {k: v.message_count for k, v in BagReader(bag).topics.items()}
    expected = {f'/{t}': BURSTS * len(CHANNELS) for t, _ in TOPICS}
    assert {k: counts.get(k, 0) for k in expected} == expected, rec.output()
    # every (window, channel) once on every topic, not duplicates of some
    with AnyReader([bag]) as r:
        seen = {}
        for c, _, raw in r.messages():
            m = r.deserialize(raw, c.msgtype)
            seen.setdefault(c.topic, []).append((m.header.stamp.sec, m.channel_name))
    want = sorted((k, ch) for k in range(BURSTS) for ch in CHANNELS)
    assert {t: sorted(v) for t, v in seen.items()} == {t: want for t in expected}


def test_stop_signal_during_a_burst_keeps_what_dds_delivered(start_node, tmp_path):
    """SIGINT right after a fast burst: what DDS already delivered to the recorder's
    subscription but the executor had not taken yet is still written. Before the drain
    (rclpy's signal handler shut the context at once) 8 and 360 of the 400 blocks reached the
    bag in two runs; now all 400, in order, from block 0."""
    from rosbags.highlevel import AnyReader
    dds = {'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE)}
    bag = tmp_path / 'stopped'
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={bag}',
                     '-p', 'topics:=[accel/uniaxial]', env=dds)
    assert rec.wait_for_output('recording', 60.0), rec.output()
    log_path = tmp_path / 'talker.log'
    n = 400                                     # 400 x 40 kB as fast as the talker can
    talker = subprocess.Popen([sys.executable, str(HERE / 'bag_talker.py'), str(n), '100000'],
                              env=ros_env(dds), stdout=open(log_path, 'w'),
                              stderr=subprocess.STDOUT)
    try:
        end = time.monotonic() + 60.0
        while f'published {n}' not in log_path.read_text() and time.monotonic() < end:
            time.sleep(0.005)
        assert rec.stop(signal.SIGINT) == 0, rec.output()
    finally:
        talker.terminate()
        talker.wait(timeout=10)
    out = rec.output()
    m = re.search(r'stopping: (\d+) messages taken after the stop signal', out)
    assert m, out
    with AnyReader([bag]) as r:
        idx = [r.deserialize(raw, c.msgtype).first_sample_index // 5120
               for c, _, raw in r.messages()]
    assert idx == list(range(n)), (len(idx), out)
