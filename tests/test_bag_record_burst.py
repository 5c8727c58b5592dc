"""Issue 6, no message loss: a node that publishes a spectrum larger than Fast DDS's default
512 KiB shared-memory segment followed by small spectra on sibling topics (the long-window
diagnostic node of the demo) loses none of them in the bag, even when it exits 0.3 s after
its last burst (the demo stops the producers before the recorder).

Without the rig's Fast DDS profile (FASTRTPS_DEFAULT_PROFILES_FILE, docs/bags.md) this fails:
the later samples of a burst do not fit the publisher's segment, their first send is
dropped, and reliable delivery repairs them only on the writer's heartbeat (3 s by default),
so 0-6 of the 8 order spectra reached the bag (measured 2026-12-12, 11 of 11 runs lost).
"""
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from rigtest import ROOT, ros_env

pytestmark = pytest.mark.integration
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bag_burst_talker import CHANNELS, TOPICS  # noqa: E402

PROFILE = ROOT / 'bearing_diag' / 'bearing_diag' / 'bag' / 'fastdds_no_loss.xml'
BURSTS = 4


def test_recorder_keeps_every_message_of_large_and_small_bursts(start_node, tmp_path):
    from bearing_diag.bag.reader import BagReader
    from rosbags.highlevel import AnyReader
    dds = {'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE)}
    bag = tmp_path / 'burst'
    rec = start_node('bearing_diag', 'recorder', '--ros-args', '-p', f'output:={bag}', env=dds)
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
