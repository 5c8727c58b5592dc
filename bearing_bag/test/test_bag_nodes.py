"""The pure helpers of the recorder and player shells (no node, no DDS)."""

from bearing_bag.qos import make_profile


def test_rclpy_qos_to_profile_and_back():
    from rclpy.duration import Duration
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        LivelinessPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    from bearing_bag.player import qos_from_profiles
    from bearing_bag.recorder import qos_to_dict
    q = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=7,
                   reliability=ReliabilityPolicy.BEST_EFFORT,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL,
                   liveliness=LivelinessPolicy.AUTOMATIC, deadline=Duration(seconds=1.5))
    d = qos_to_dict(q)
    assert (d['history'], d['depth'], d['reliability'], d['durability']) == \
        ('keep_last', 7, 'best_effort', 'transient_local')
    assert d['deadline'] == {'sec': 1, 'nsec': 500_000_000}
    back = qos_from_profiles([d])
    assert back.reliability == ReliabilityPolicy.BEST_EFFORT
    assert back.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert back.depth == 100                   # at least 100 for replay


def test_player_qos_for_mixed_and_discovered_profiles():
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    from bearing_bag.player import qos_from_profiles
    # What discovery reports for a publisher: history unknown, depth 0.
    discovered = make_profile(history='unknown', depth=0, durability='transient_local')
    q = qos_from_profiles([discovered, make_profile(depth=500)])
    assert q.reliability == ReliabilityPolicy.RELIABLE
    assert q.durability == DurabilityPolicy.VOLATILE     # not all were transient_local
    assert q.depth == 500
    assert qos_from_profiles([]).reliability == ReliabilityPolicy.RELIABLE
