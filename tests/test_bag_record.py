"""The recorder as a process records what a publisher process sends over DDS, byte for byte;
after SIGKILL the repaired bag keeps every complete chunk."""
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from bag_late_talker import subscription_delays_s
from rigtest import ROOT, ros_env

pytestmark = pytest.mark.integration
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bag_talker import expected_block  # noqa: E402


def _talker(tmp_path, n, rate, samples=5120):
    log = open(tmp_path / 'talker.log', 'w')
    return subprocess.Popen([sys.executable, str(HERE / 'bag_talker.py'), str(n), str(rate),
                             str(samples), str(tmp_path / 'sent.sha256')],
                            env=ros_env(), stdout=log, stderr=subprocess.STDOUT)


def _rig_run(*args, timeout=60):
    return subprocess.run([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'), *args],
                          env=ros_env(), capture_output=True, text=True, timeout=timeout)


def test_recorder_records_every_message_byte_exact(start_node, tmp_path):
    import hashlib

    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    from bearing_bag.schema import type_hash
    bag = tmp_path / 'rec'
    params = tmp_path / 'recorder.yaml'           # parameters from a file, as with ros2 run
    params.write_text(f'recorder:\n  ros__parameters:\n    output: {bag}\n'
                      '    topics: [accel/uniaxial]\n    chunk_size_kb: 512\n')
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '--params-file', str(params))
    assert rec.wait_for_output('recording', 60.0), rec.output()
    n = 150                                       # 3 s at 50 blocks/s of 40 kB = 2 MB/s
    talker = _talker(tmp_path, n, 50.0)
    assert talker.wait(timeout=60) == 0, (tmp_path / 'talker.log').read_text()
    assert rec.stop(signal.SIGTERM) == 0, rec.output()     # SIGTERM finalizes like Ctrl-C
    assert f'{n} of {n} received messages written' in rec.output()
    sent = (tmp_path / 'sent.sha256').read_text().split()
    assert len(sent) == n
    files = sorted(bag.glob('*.mcap'))
    got = []
    for f in files:
        with open(f, 'rb') as fh:
            r = make_reader(fh, validate_crcs=True)
            for schema, ch, m in r.iter_messages():
                assert ch.topic == '/accel/uniaxial'
                assert schema.name == 'bearing_msgs/msg/AccelerometerBlock'
                assert ch.metadata['topic_type_hash'] == \
                    type_hash('bearing_msgs/msg/AccelerometerBlock')
                assert 'reliability: reliable' in ch.metadata['offered_qos_profiles']
                got.append(hashlib.sha256(m.data).hexdigest())
    assert got == sent                            # every message, in order, byte-exact
    with AnyReader([bag]) as r:
        assert r.message_count == n
        blocks = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages()]
    assert [b.first_sample_index for b in blocks] == [k * 5120 for k in range(n)]
    for k in (0, n // 2, n - 1):
        ref = expected_block(k, 5120)
        assert blocks[k].header.stamp.sec == ref.header.stamp.sec
        assert blocks[k].header.stamp.nanosec == ref.header.stamp.nanosec
        np.testing.assert_array_equal(np.frombuffer(blocks[k].data, np.float32),
                                      np.frombuffer(ref.data, np.float32))


def _rosbag2_records(path):
    """The ``rosbag2`` metadata records of an MCAP file, also of one cut short."""
    from mcap.exceptions import McapError
    from mcap.records import Metadata
    from mcap.stream_reader import StreamReader
    out = []
    with open(path, 'rb') as f:
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                if isinstance(rec, Metadata) and rec.name == 'rosbag2':
                    out.append(dict(rec.metadata))
        except (McapError, EOFError, ValueError, struct.error):
            pass                                   # the cut: a truncated last record
    return out


def test_sigkill_then_repair_keeps_all_complete_chunks(start_node, tmp_path):
    from rosbags.highlevel import AnyReader

    from bearing_bag import BagError
    from bearing_bag.reader import BagReader
    bag = tmp_path / 'killed'
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={bag}',
                     '-p', 'flush_interval_s:=0.2', '-p', 'chunk_size_kb:=256')
    assert rec.wait_for_output('recording', 60.0), rec.output()
    talker = _talker(tmp_path, 100000, 50.0)
    try:
        assert rec.wait_for_output('subscribed to /accel/uniaxial', timeout=30), rec.output()
        time.sleep(3.0)
        rec.proc.send_signal(signal.SIGKILL)
        rec.proc.wait(timeout=10)
    finally:
        talker.terminate()
        talker.wait(timeout=10)
    with pytest.raises(BagError, match='truncated'):
        BagReader(bag)
    # Before any repair, the killed file already carries rosbag2's metadata record (written
    # at open, as rosbag2 does); read with the mcap stream reader up to the cut.
    records = _rosbag2_records(next(bag.glob('*.mcap')))
    assert records, 'no rosbag2 metadata record in the killed file'
    info = yaml.safe_load(records[0]['serialized_metadata'])
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['killed_0.mcap'] and info['ros_distro'] == 'jazzy'
    res = _rig_run('bearing_bag', 'bag_repair', str(bag))
    assert res.returncode == 0, res.stderr
    assert 'repaired' in res.stdout
    with AnyReader([bag]) as r:
        idx = [r.deserialize(raw, c.msgtype).first_sample_index // 5120
               for c, _, raw in r.messages() if c.topic == '/accel/uniaxial']
    # 3 s at 50 blocks/s, chunks closed every 0.2 s: at most ~0.2 s (+ discovery) lost.
    assert len(idx) >= 100, len(idx)
    assert idx == list(range(idx[0], idx[0] + len(idx)))     # no gap: complete chunks only


def test_unwritable_output_is_a_clear_error(tmp_path):
    blocker = tmp_path / 'not_a_dir'
    blocker.write_text('')
    t0 = time.monotonic()
    res = _rig_run('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={blocker}/bag',
                   timeout=30)
    assert res.returncode == 1
    assert f'{blocker}/bag: cannot create the bag folder' in res.stderr
    assert 'choose a writable output path' in res.stderr
    assert time.monotonic() - t0 < 20          # exits, does not retry in a loop


def test_file_size_limit_mid_recording_stops_cleanly_and_data_stays_valid(tmp_path):
    """A write that the OS refuses (here RLIMIT_FSIZE -> EFBIG, as a full disk gives ENOSPC)
    stops the recording with a clear error and exit code 1; the chunks written stay valid."""
    import resource

    from rosbags.highlevel import AnyReader
    bag = tmp_path / 'limited'
    limit = 3_000_000

    def limit_file_size():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    log = open(tmp_path / 'rec.log', 'w+')
    rec = subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'), 'bearing_bag',
                            'recorder', '--ros-args', '-p', f'output:={bag}',
                            '-p', 'chunk_size_kb:=256'],
                           env=ros_env(), stdout=log, stderr=subprocess.STDOUT,
                           preexec_fn=limit_file_size)
    talker = _talker(tmp_path, 400, 50.0)        # 16 MB in 8 s: the limit is hit after ~1.5 s
    try:
        rc = rec.wait(timeout=60)
    finally:
        talker.terminate()
        talker.wait(timeout=10)
    out = (tmp_path / 'rec.log').read_text()
    assert rc == 1, out
    assert 'limited_0.mcap: write failed: File too large' in out and 'bag_repair' in out, out
    assert out.count('recording stopped') == 1, out               # once, not in a loop
    res = _rig_run('bearing_bag', 'bag_repair', str(bag))
    assert res.returncode == 0, res.stderr
    with AnyReader([bag]) as r:
        idx = [r.deserialize(raw, c.msgtype).first_sample_index // 5120
               for c, _, raw in r.messages() if c.topic == '/accel/uniaxial']
    assert len(idx) >= 30 and idx == list(range(idx[0], idx[0] + len(idx)))


def test_topics_that_appear_later_are_recorded_from_their_first_message(start_node, tmp_path):
    """The recorder runs first; then 8 topics appear one after another (0.23 s apart, so
    they fall at every phase of the recorder's graph poll), each publishing 400 counters at
    200 Hz from the moment it exists, transient_local with a history of 100 messages (0.5 s,
    the budget the recorder's discovery is designed for: bearing_bag/recorder.py). The bag
    must hold every counter from 0 of every topic: the recorder finds each new topic within
    the publisher's 0.5 s history, subscribes transient_local (the publisher's durability)
    and so gets what was published before its subscription matched. A recorder that
    subscribes later than 0.5 s after a topic appears loses that topic's first counters and
    fails here (recorder_late_topic_ms in bench/bench_bag.py measures the delay). The delays
    are printed."""
    from rosbags.highlevel import AnyReader
    bag = tmp_path / 'late'
    n_topics, count, depth = 8, 400, 100
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={bag}')
    assert rec.wait_for_output('recording', 60.0), rec.output()
    log = tmp_path / 'late_talker.log'
    talker = subprocess.Popen([sys.executable, str(HERE / 'bag_late_talker.py'), str(n_topics),
                               '0.23', '200', str(count), str(depth)],
                              env=ros_env(), stdout=open(log, 'w'), stderr=subprocess.STDOUT)
    assert talker.wait(timeout=90) == 0, log.read_text()
    assert rec.stop() == 0, rec.output()
    delays_ms = {t: round(d * 1e3) for t,
                 d in subscription_delays_s(log.read_text(), rec.output()).items()}
    print('appearance -> subscription [ms]:', delays_ms)
    with AnyReader([bag]) as r:
        got = {}
        for c, _, raw in r.messages():
            if c.topic.startswith('/late/'):
                got.setdefault(c.topic, []).append(r.deserialize(raw, c.msgtype).data)
    assert sorted(got) == [f'/late/t{i}' for i in range(n_topics)], (sorted(got), rec.output())
    missing = {t: count - len(v) for t, v in got.items() if v != list(range(count))}
    first = {t: v[0] for t, v in got.items()}
    assert not missing, (f'messages missing per topic {missing}, first counter in the bag '
                         f'{first}, appearance -> subscription [ms] {delays_ms}')
    from bearing_bag.reader import BagReader
    offered = {t: {p['durability'] for p in i.offered_qos_profiles}
               for t, i in BagReader(bag).topics.items() if t.startswith('/late/')}
    assert all(d == {'transient_local'} for d in offered.values()), offered
