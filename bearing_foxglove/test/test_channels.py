"""Whitelist and QoS rules of the bridge (the rules of ROS 2's foxglove_bridge)."""
import pytest
from bearing_foxglove.channels import compile_whitelist, is_whitelisted, subscription_depth

from bearing_common.node import matched_policies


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
    rel = {'depth': 50, 'reliability': 'reliable', 'durability': 'volatile'}
    latched = {'depth': 10, 'reliability': 'reliable', 'durability': 'transient_local'}
    best = {'depth': 5, 'reliability': 'best_effort', 'durability': 'volatile'}

    def qos(pubs, lo, hi):
        return (subscription_depth([p['depth'] for p in pubs], lo, hi),) + matched_policies(pubs)
    # One reliable publisher of depth 50, clamped to max 25.
    assert qos([rel], 1, 25) == (25, 'reliable', 'volatile')
    # Latched publisher: transient_local, so a late client still gets the last state.
    assert qos([latched], 1, 25) == (10, 'reliable', 'transient_local')
    # Mixed: a reliable subscription would not match the best-effort publisher.
    assert qos([rel, best], 1, 100) == (55, 'best_effort', 'volatile')
    # transient_local only if every publisher offers it.
    assert qos([latched, rel], 1, 100)[2] == 'volatile'
    # Depth 0 (what the graph reports with Fast DDS) counts as 1 per publisher, so two
    # latched publishers of depth 1 both keep their sample; then the lower clamp applies.
    assert subscription_depth([0, 0], 1, 25) == 2
    assert subscription_depth([0], 3, 25) == 3
    with pytest.raises(ValueError):
        subscription_depth([], 1, 25)
