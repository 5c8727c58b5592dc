"""ros2msg schema text and type hashes, checked against rosbag2's rule and rosbags'
implementation."""
import os
from pathlib import Path

import pytest

from bearing_bag import BagError
from bearing_bag.schema import SEPARATOR, field_types, msg_definition, type_hash


def test_field_types_resolves_arrays_bounds_and_package():
    text = ('# comment\nHeader header\nstring<=8 name\nint32[3] a\nPoint[] pts\n'
            'geometry_msgs/Vector3[<=4] v\nuint8 K=3\nbuiltin_interfaces/Time t # trailing\n')
    # A bare type is of the message's own package (rosidl), also 'Header' (not ROS 1's).
    assert field_types(text, 'my_pkg') == ['my_pkg/Header', 'my_pkg/Point',
                                           'geometry_msgs/Vector3', 'builtin_interfaces/Time']


def test_dependencies_depth_first_each_level_sorted():
    text = msg_definition('sensor_msgs/msg/Imu')
    names = [line[5:] for line in text.splitlines() if line.startswith('MSG: ')]
    # rosbag2: Imu's own dependencies sorted (geometry_msgs/* < std_msgs/Header), each
    # followed by its own dependencies (Header -> builtin_interfaces/Time).
    assert names == ['geometry_msgs/Quaternion', 'geometry_msgs/Vector3', 'std_msgs/Header',
                     'builtin_interfaces/Time']
    assert text.count('\n\n' + SEPARATOR + '\nMSG: ') == 4


def _share_msg(pkg, name):
    """The installed .msg file, byte for byte (what rosbag2 reads from the ament index)."""
    for prefix in os.environ['AMENT_PREFIX_PATH'].split(os.pathsep):
        p = Path(prefix) / 'share' / pkg / 'msg' / f'{name}.msg'
        if p.is_file():
            return p.read_bytes().decode('utf-8')
    raise AssertionError(f'{pkg}/msg/{name}.msg not installed')


# The text rosbag2 (Jazzy, LocalMessageDefinitionSource::get_full_text) writes: the root
# .msg verbatim; per dependency "\n" + 80 "=" + "\nMSG: pkg/Type\n" + its .msg verbatim.
# Order written out by hand from the .msg files: depth first, each level sorted.
ROSBAG2_ORDER = {
    # DiagnosticArray: {diagnostic_msgs/DiagnosticStatus, std_msgs/Header}; DiagnosticStatus:
    # {diagnostic_msgs/KeyValue}; Header: {builtin_interfaces/Time}.
    'diagnostic_msgs/msg/DiagnosticArray': ['diagnostic_msgs/DiagnosticStatus',
                                            'diagnostic_msgs/KeyValue', 'std_msgs/Header',
                                            'builtin_interfaces/Time'],
    'bearing_msgs/msg/AccelerometerBlock': ['std_msgs/Header', 'builtin_interfaces/Time'],
}


@pytest.mark.parametrize('type_name', sorted(ROSBAG2_ORDER))
def test_schema_text_is_byte_for_byte_what_rosbag2_writes(type_name):
    pkg, _, name = type_name.split('/')
    expected = _share_msg(pkg, name)
    for dep in ROSBAG2_ORDER[type_name]:
        expected += '\n' + '=' * 80 + '\nMSG: ' + dep + '\n' + _share_msg(*dep.split('/'))
    got = msg_definition(type_name)
    assert got.encode('utf-8') == expected.encode('utf-8')
    assert '\n\n' + '=' * 80 + '\n' in got                   # the blank line rosbag2 has


def test_bag_schema_record_carries_the_rosbag2_text(tmp_path):
    from mcap.reader import make_reader

    from bearing_bag.writer import BagWriter
    t = 'diagnostic_msgs/msg/DiagnosticArray'
    w = BagWriter(tmp_path / 'b')
    w.add_topic('/diagnostics', t, [])
    w.close()
    with open(next((tmp_path / 'b').glob('*.mcap')), 'rb') as f:
        schemas = list(make_reader(f).get_summary().schemas.values())
    expected = _share_msg('diagnostic_msgs', 'DiagnosticArray')
    for dep in ROSBAG2_ORDER[t]:
        expected += '\n' + '=' * 80 + '\nMSG: ' + dep + '\n' + _share_msg(*dep.split('/'))
    assert [(s.name, s.encoding, s.data) for s in schemas] == [(t, 'ros2msg', expected.encode())]


@pytest.mark.parametrize('type_name',
                         ['sensor_msgs/msg/Imu', 'diagnostic_msgs/msg/DiagnosticArray',
                                       'rosgraph_msgs/msg/Clock'])
def test_schema_parses_to_the_fields_rosbags_knows(type_name, jazzy_store):
    from rosbags.typesys import get_types_from_msg
    text = msg_definition(type_name)
    parsed = {}
    parts = text.split(SEPARATOR + '\n')
    parsed.update(get_types_from_msg(parts[0], type_name))
    for part in parts[1:]:
        head, _, body = part.partition('\n')
        pkg, name = head[5:].split('/')
        parsed.update(get_types_from_msg(body, f'{pkg}/msg/{name}'))
    for name, (consts, fields) in parsed.items():
        ref_consts, ref_fields = jazzy_store.fielddefs[name]
        assert [f[0] for f in fields] == [f[0] for f in ref_fields], name
        assert sorted(c[0] for c in consts) == sorted(c[0] for c in ref_consts), name


def test_type_hash_equals_rosbags_rihs01(jazzy_store):
    for t in ('std_msgs/msg/Header', 'sensor_msgs/msg/Imu', 'rosgraph_msgs/msg/Clock'):
        assert type_hash(t) == jazzy_store.hash_rihs01(t)


def test_bearing_msgs_hash_matches_rosbags_hash_of_our_schema(jazzy_store):
    from rosbags.typesys import get_types_from_msg
    text = msg_definition('bearing_msgs/msg/AccelerometerBlock')
    jazzy_store.register(get_types_from_msg(text.split(SEPARATOR)[0],
                                            'bearing_msgs/msg/AccelerometerBlock'))
    assert type_hash('bearing_msgs/msg/AccelerometerBlock') == \
        jazzy_store.hash_rihs01('bearing_msgs/msg/AccelerometerBlock')


def test_unknown_type_names_the_fix():
    with pytest.raises(BagError, match=r'no_such_pkg/msg/Nope.*AMENT_PREFIX_PATH'):
        msg_definition('no_such_pkg/msg/Nope')
    with pytest.raises(BagError, match='pkg/msg/Type'):
        msg_definition('justonename')
