"""BagReader refuses what it cannot play with an error naming the file and the problem."""
import shutil

import pytest
from mcap.writer import Writer

from bearing_bag import BagError
from bearing_bag.reader import BagReader
from bearing_bag.writer import BagWriter


def _bag(path, n=200):
    w = BagWriter(path, chunk_size=4096)
    w.add_topic('/shaft_state', 'bearing_msgs/msg/ShaftState')
    for i in range(n):
        w.write('/shaft_state', bytes([i % 256]) * 100, i * 1_000_000)
    w.close()
    return path / f'{path.name}_0.mcap'


def test_reads_folder_and_bare_file(tmp_path):
    f = _bag(tmp_path / 'b')
    for p in (tmp_path / 'b', f):
        r = BagReader(p)
        assert r.message_count == 200 and list(r.topics) == ['/shaft_state']
        msgs = list(r.messages(start_ns=50_000_000))
        assert len(msgs) == 150 and msgs[0].log_time_ns == 50_000_000


def test_not_mcap(tmp_path):
    p = tmp_path / 'x.mcap'
    p.write_bytes(b'SQLite format 3\x00' + bytes(100))
    with pytest.raises(BagError, match=r'x\.mcap: not an MCAP file'):
        BagReader(p)


def test_wrong_profile(tmp_path):
    p = tmp_path / 'foxglove.mcap'
    with open(p, 'wb') as f:
        w = Writer(f)
        w.start(profile='', library='test')
        w.finish()
    with pytest.raises(BagError, match=r"foxglove\.mcap: MCAP profile is '', not 'ros2'"):
        BagReader(p)


def test_foreign_encoding(tmp_path):
    p = tmp_path / 'json.mcap'
    with open(p, 'wb') as f:
        w = Writer(f)
        w.start(profile='ros2', library='test')
        s = w.register_schema('x/msg/Y', 'jsonschema', b'{}')
        c = w.register_channel('/j', 'json', s)
        w.add_message(c, 0, b'{}', 0)
        w.finish()
    with pytest.raises(BagError, match=r"json\.mcap: topic /j has message encoding 'json'"):
        BagReader(p)


def test_truncated_names_the_repair_command(tmp_path):
    f = _bag(tmp_path / 'b')
    data = f.read_bytes()
    f.write_bytes(data[:len(data) // 2])
    with pytest.raises(BagError, match=r'b_0\.mcap: truncated.*bag_repair'):
        BagReader(tmp_path / 'b')


def test_corrupt_chunk_detected_by_crc(tmp_path):
    f = _bag(tmp_path / 'b')
    from mcap.reader import make_reader
    with open(f, 'rb') as fh:
        ci = make_reader(fh).get_summary().chunk_indexes[1]
    data = bytearray(f.read_bytes())
    data[ci.chunk_start_offset + ci.chunk_length - 10] ^= 0xFF   # in the compressed records
    f.write_bytes(bytes(data))
    r = BagReader(tmp_path / 'b')
    with pytest.raises(BagError, match=r'b_0\.mcap: corrupt MCAP data'):
        list(r.messages())


def test_missing_file_listed_in_metadata(tmp_path):
    f = _bag(tmp_path / 'b')
    shutil.move(f, tmp_path / 'elsewhere.mcap')
    with pytest.raises(BagError, match='metadata.yaml lists missing files'):
        BagReader(tmp_path / 'b')
