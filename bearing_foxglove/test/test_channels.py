"""Whitelist and QoS rules of the bridge (the rules of ROS 2's foxglove_bridge)."""
import pytest
from bearing_foxglove.channels import PublisherQos, compile_whitelist, is_whitelisted, subscription_qos


def test_whitelist_matches_the_whole_name():
    wl = compile_whitelist(['/rig1/.*', '/diagnostics', ''])
    assert len(wl) == 2                                  # empty entries ignored
    assert is_whitelisted('/rig1/accel/triaxial', wl)
    assert is_whitelisted('/diagnostics', wl)
    assert not is_whitelisted('/rig2/accel/triaxial', wl)
    assert not is_whitelisted('/diagnostics_agg', wl)    # a prefix match is not enough
    assert not is_whitelisted('/x/rig1/accel', wl)


def test_bad_regex_names_the_entry():
    with pytest.raises(ValueError, match=r"topic_whitelist entry '/rig\[' is not a valid"):
        compile_whitelist(['.*', '/rig['])


def test_qos_follows_the_publishers():
    rel = PublisherQos(depth=50, reliable=True, transient_local=False)
    latched = PublisherQos(depth=10, reliable=True, transient_local=True)
    best = PublisherQos(depth=5, reliable=False, transient_local=False)
    # One reliable publisher of depth 50, clamped to max 25.
    q = subscription_qos([rel], 1, 25)
    assert (q.depth, q.reliable, q.transient_local) == (25, True, False)
    # Latched publisher: transient_local, so a late client still gets the last state.
    q = subscription_qos([latched], 1, 25)
    assert (q.depth, q.reliable, q.transient_local) == (10, True, True)
    # Mixed: a reliable subscription would not match the best-effort publisher.
    q = subscription_qos([rel, best], 1, 100)
    assert (q.depth, q.reliable, q.transient_local) == (55, False, False)
    # transient_local only if every publisher offers it.
    assert not subscription_qos([latched, rel], 1, 100).transient_local
    # Depth 0 (what the graph reports with Fast DDS) counts as 1 per publisher, so two
    # latched publishers of depth 1 both keep their sample; then the lower clamp applies.
    unknown = PublisherQos(0, True, True)
    assert subscription_qos([unknown, unknown], 1, 25).depth == 2
    assert subscription_qos([unknown], 3, 25).depth == 3
    with pytest.raises(ValueError):
        subscription_qos([], 1, 25)
