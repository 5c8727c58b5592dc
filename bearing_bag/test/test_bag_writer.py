"""BagWriter round trip: read back by rosbags (AnyReader) and by the mcap reader with CRCs."""
import errno
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from bearing_bag import BagError
from bearing_bag.qos import make_profile
from bearing_bag.writer import BagWriter

TOPICS = {'/accel/uniaxial': 'bearing_msgs/msg/AccelerometerBlock',
          '/shaft_state': 'bearing_msgs/msg/ShaftState'}


def _payloads(n, seed=1):
    rng = np.random.default_rng(seed)
    # Random bytes of random sizes: a writer that drops, reorders or alters bytes fails.
    return [rng.integers(0, 256, int(rng.integers(1, 3000)), dtype=np.uint8).tobytes()
            for _ in range(n)]


def _write(bag, n=600, **kw):
    w = BagWriter(bag, **kw)
    w.add_topic('/accel/uniaxial', TOPICS['/accel/uniaxial'], [make_profile(depth=50)])
    w.add_topic('/shaft_state', TOPICS['/shaft_state'], [make_profile(depth=100)])
    sent = []
    for i, data in enumerate(_payloads(n)):
        topic = '/shaft_state' if i % 3 == 0 else '/accel/uniaxial'
        t = 1_000_000_000 + i * 10_000_000            # 10 ms apart
        w.write(topic, data, t)
        sent.append((topic, t, data))
    w.close()
    return sent


def _mcap_messages(bag: Path):
    from mcap.reader import make_reader
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    out = []
    for rel in meta['relative_file_paths']:
        with open(bag / rel, 'rb') as f:
            r = make_reader(f, validate_crcs=True)
            assert r.get_header().profile == 'ros2'
            s = r.get_summary()
            assert s.statistics.message_count == sum(s.statistics.channel_message_counts.values())
            assert all(c.compression == 'zstd' for c in s.chunk_indexes)
            for schema, ch, m in r.iter_messages(log_time_order=True):
                assert schema.encoding == 'ros2msg' and ch.message_encoding == 'cdr'
                assert set(ch.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
                assert ch.metadata['topic_type_hash'].startswith('RIHS01_')
                out.append((ch.topic, m.log_time, m.data))
    return meta, out


def test_round_trip_exact_with_both_readers(tmp_path):
    from rosbags.highlevel import AnyReader
    bag = tmp_path / 'b'
    sent = _write(bag, chunk_size=64 * 1024)
    meta, got = _mcap_messages(bag)
    assert got == sent
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == len(sent)
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    assert counts == {'/shaft_state': 200, '/accel/uniaxial': 400}
    assert meta['starting_time']['nanoseconds_since_epoch'] == sent[0][1]
    assert meta['duration']['nanoseconds'] == sent[-1][1] - sent[0][1]
    with AnyReader([bag]) as r:
        assert {c.topic: c.msgtype for c in r.connections} == TOPICS
        assert r.message_count == len(sent)
        got2 = [(c.topic, t, bytes(raw)) for c, t, raw in r.messages()]
    assert got2 == sent


def test_split_by_size_and_duration(tmp_path):
    from rosbags.highlevel import AnyReader
    bag = tmp_path / 'size'
    sent = _write(bag, chunk_size=16 * 1024, max_file_bytes=200_000)
    meta, got = _mcap_messages(bag)
    assert len(meta['relative_file_paths']) >= 3
    assert sorted(meta['relative_file_paths']) == sorted(p.name for p in bag.glob('*.mcap'))
    assert got == sent
    assert sum(f['message_count'] for f in meta['files']) == len(sent)
    bag2 = tmp_path / 'dur'
    sent = _write(bag2, max_file_duration_s=1.0)       # 600 msgs x 10 ms = 6 s
    meta, got = _mcap_messages(bag2)
    assert got == sent
    for f in meta['files']:
        assert f['duration']['nanoseconds'] <= 1_000_000_000
    assert len(meta['files']) == 6
    with AnyReader([bag2]) as r:
        assert r.message_count == len(sent)


def test_refuses_existing_bag_and_unwritable_path(tmp_path):
    _write(tmp_path / 'b', n=3)
    with pytest.raises(BagError, match='not an empty folder'):
        BagWriter(tmp_path / 'b')
    blocker = tmp_path / 'a_file'
    blocker.write_text('x')
    with pytest.raises(BagError, match='cannot create the bag folder.*writable'):
        BagWriter(blocker / 'bag')


def test_full_disk_gives_clear_error_and_data_written_stays_valid(tmp_path, monkeypatch):
    """The disk fills after ~300 kB: a clear error, and every complete chunk is recoverable."""
    import bearing_bag.writer as wmod
    from bearing_bag.reader import BagReader
    from bearing_bag.repair import repair_bag
    budget = {'left': 300_000}
    real_write = os.write

    def write(fd, data):
        if budget['left'] < len(data):
            raise OSError(errno.ENOSPC, 'No space left on device')
        budget['left'] -= len(data)
        return real_write(fd, data)

    monkeypatch.setattr(wmod.os, 'write', write)
    bag = tmp_path / 'full'
    w = BagWriter(bag, chunk_size=32 * 1024)
    w.add_topic('/shaft_state', TOPICS['/shaft_state'])
    payloads = _payloads(2000, seed=3)
    with pytest.raises(BagError, match=r'disk is full.*bag_repair'):
        for i, p in enumerate(payloads):
            w.write('/shaft_state', p, i * 1000)
    n_tried = i
    with pytest.raises(BagError, match='disk is full'):    # no crash loop: stays failed
        w.write('/shaft_state', b'x', 0)
    w.close()
    monkeypatch.setattr(wmod.os, 'write', real_write)
    repair_bag(bag)
    got = [m.data for m in BagReader(bag).messages()]
    assert 0 < len(got) < n_tried
    assert got == payloads[:len(got)]          # a prefix, byte-exact, nothing invented
