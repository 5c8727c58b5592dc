"""ros2msg schema text and type hashes, checked against rosbags' independent implementation."""
import pytest

from bearing_bag import BagError
from bearing_bag.schema import SEPARATOR, field_types, msg_definition, type_hash


def test_field_types_resolves_arrays_bounds_and_package():
    text = ('# comment\nHeader header\nstring<=8 name\nint32[3] a\nPoint[] pts\n'
            'geometry_msgs/Vector3[<=4] v\nuint8 K=3\nbuiltin_interfaces/Time t # trailing\n')
    assert field_types(text, 'my_pkg') == ['std_msgs/Header', 'my_pkg/Point',
                                           'geometry_msgs/Vector3', 'builtin_interfaces/Time']


def test_dependencies_depth_first_with_msg_lines():
    text = msg_definition('sensor_msgs/msg/Imu')
    names = [line[5:] for line in text.splitlines() if line.startswith('MSG: ')]
    # Same order as rosbag2 / rosbags: Header, its Time, then the other fields' types.
    assert names == ['std_msgs/Header', 'builtin_interfaces/Time', 'geometry_msgs/Quaternion',
                     'geometry_msgs/Vector3']
    assert text.count(SEPARATOR + '\nMSG: ') == 4


@pytest.mark.parametrize('type_name', ['sensor_msgs/msg/Imu', 'diagnostic_msgs/msg/DiagnosticArray',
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
