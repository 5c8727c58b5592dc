"""QoS profiles: what we write is what rosbags reads; version-8 integer enums are accepted."""
import pytest

from bearing_bag import BagError
from bearing_bag.qos import INFINITE_NS, dump_qos_yaml, make_profile, parse_qos_profiles


def test_yaml_round_trip_through_rosbags():
    from rosbags.interfaces import QosDurability, QosHistory, QosReliability
    from rosbags.rosbag2.metadata import parse_qos
    prof = make_profile(depth=50, durability='transient_local', deadline_ns=INFINITE_NS,
                        lifespan_ns=1_500_000_000)
    (q,) = parse_qos(dump_qos_yaml([prof]))
    assert q.depth == 50 and q.history == QosHistory.KEEP_LAST
    assert q.reliability == QosReliability.RELIABLE
    assert q.durability == QosDurability.TRANSIENT_LOCAL
    # RMW_DURATION_INFINITE = INT64_MAX ns is written as rosbag2 writes it.
    assert (q.deadline.sec, q.deadline.nsec) == (9223372036, 854775807)
    assert (q.lifespan.sec, q.lifespan.nsec) == (1, 500_000_000)


def test_integer_enums_of_older_bags():
    (p,) = parse_qos_profiles('- {history: 1, depth: 5, reliability: 2, durability: 2,'
                              ' liveliness: 1}')
    assert (p['history'], p['reliability'], p['durability']) == ('keep_last', 'best_effort',
                                                                 'volatile')


@pytest.mark.parametrize('bad', ['- {reliability: sometimes}', '- {history: 9}', '{a: 1}', '[: x'])
def test_invalid_profiles_raise(bad):
    with pytest.raises(BagError):
        parse_qos_profiles(bad)
