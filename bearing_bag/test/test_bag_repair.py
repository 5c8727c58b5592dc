"""Repair after a hard kill keeps exactly the messages of every complete chunk."""
import numpy as np
import pytest
from mcap.reader import make_reader

from bearing_bag import BagError
from bearing_bag.reader import BagReader
from bearing_bag.repair import repair_bag
from bearing_bag.writer import BagWriter


def _complete_bag(path, n=500):
    rng = np.random.default_rng(7)
    payloads = [rng.integers(0, 256, 400, dtype=np.uint8).tobytes() for _ in range(n)]
    w = BagWriter(path, chunk_size=8 * 1024, custom_data={'bearing': 'ER16K'})
    w.add_topic('/accel/uniaxial', 'bearing_msgs/msg/AccelerometerBlock')
    for i, p in enumerate(payloads):
        w.write('/accel/uniaxial', p, i * 1_000_000)
    w.close()
    return path / f'{path.name}_0.mcap', payloads


def _chunk_ends(f):
    """(end offset of chunk record, messages in chunks up to it) from the intact summary."""
    with open(f, 'rb') as fh:
        s = make_reader(fh).get_summary()
    out, total = [], 0
    for ci in s.chunk_indexes:
        with open(f, 'rb') as fh:
            r = make_reader(fh)
            total += sum(1 for _ in r.iter_messages(starting_at=ci.message_start_time,
                                                    ending_at=ci.message_end_time))
        out.append((ci.chunk_start_offset + ci.chunk_length, total))
    return out


@pytest.mark.parametrize('cut', ['after_chunk', 'mid_chunk'])
def test_repair_keeps_every_complete_chunk(tmp_path, cut):
    src, payloads = _complete_bag(tmp_path / 'src')
    ends = _chunk_ends(src)
    k = len(ends) // 2
    end, expected = ends[k]
    offset = end + 3 if cut == 'after_chunk' else (ends[k][0] + ends[k + 1][0]) // 2
    bag = tmp_path / 'killed'
    bag.mkdir()
    # What SIGKILL leaves: the file up to some byte, no summary, no metadata.yaml.
    (bag / 'killed_0.mcap').write_bytes(src.read_bytes()[:offset])
    with pytest.raises(BagError, match='truncated'):
        BagReader(bag)
    (rep,) = repair_bag(bag)
    assert not rep.was_complete and rep.messages == expected
    got = [m.data for m in BagReader(bag).messages()]
    assert got == payloads[:expected]
    assert (bag / 'killed_0.mcap.orig').stat().st_size == offset   # original kept
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as r:
        assert r.message_count == expected
    # The per-file rosbag2 record, as rosbag2 writes it, describes what was kept.
    import yaml
    rec = BagReader(bag).metadata_records['rosbag2']
    info = yaml.safe_load(rec['serialized_metadata'])
    assert info['message_count'] == expected and info['version'] == 9


def test_complete_bag_left_alone_and_metadata_rebuilt(tmp_path):
    src, payloads = _complete_bag(tmp_path / 'b')
    before = src.read_bytes()
    (tmp_path / 'b' / 'metadata.yaml').unlink()
    (rep,) = repair_bag(tmp_path / 'b')
    assert rep.was_complete and src.read_bytes() == before
    r = BagReader(tmp_path / 'b')
    assert r.message_count == len(payloads) and r.topics['/accel/uniaxial'].message_count == 500


def test_split_bag_killed_in_second_file(tmp_path):
    w = BagWriter(tmp_path / 's', chunk_size=4096, max_file_bytes=30_000)
    w.add_topic('/shaft_state', 'bearing_msgs/msg/ShaftState')
    rng = np.random.default_rng(2)
    payloads = [rng.integers(0, 256, 300, dtype=np.uint8).tobytes() for _ in range(300)]
    for i, p in enumerate(payloads):
        w.write('/shaft_state', p, i * 1_000_000)
    w.flush()
    # simulated kill: the last file is never finished
    files = sorted((tmp_path / 's').glob('*.mcap'))
    assert len(files) >= 3
    repair_bag(tmp_path / 's')
    got = [m.data for m in BagReader(tmp_path / 's').messages()]
    assert got == payloads          # flush() had put every message in a complete chunk


def test_not_mcap_is_not_repaired(tmp_path):
    d = tmp_path / 'x'
    d.mkdir()
    (d / 'x_0.mcap').write_bytes(b'hello world, not a bag')
    with pytest.raises(BagError, match='not an MCAP file'):
        repair_bag(d)


def test_corrupt_chunk_in_a_complete_file_is_dropped_and_the_rest_kept(tmp_path):
    src, payloads = _complete_bag(tmp_path / 'b')
    with open(src, 'rb') as fh:
        cis = make_reader(fh).get_summary().chunk_indexes
    ends = _chunk_ends(src)
    k = 3
    first, last = ends[k - 1][1], ends[k][1]            # messages [first, last) are in chunk k
    data = bytearray(src.read_bytes())
    data[cis[k].chunk_start_offset + cis[k].chunk_length - 20] ^= 0x55   # content, not framing
    src.write_bytes(bytes(data))
    with pytest.raises(BagError, match='corrupt MCAP data'):
        list(BagReader(tmp_path / 'b').messages())
    (rep,) = repair_bag(tmp_path / 'b')
    assert not rep.was_complete and 'corrupt chunk' in rep.problem
    got = [m.data for m in BagReader(tmp_path / 'b').messages()]
    assert got == payloads[:first] + payloads[last:]
