"""bearing_diag.block_check: malformed, inconsistent and restarted accelerometer streams."""
import pytest

from bearing_diag.block_check import BlockCheck

FS = 1000.0


def blk(i, stamp=None, fs=FS, n=100, names=2, axes=2, size=None):
    """Arguments of BlockCheck.check for a block at index ``i`` (stamp i / FS unless given)."""
    return (i, fs, i / FS if stamp is None else stamp, n, names, axes,
            names * n if size is None else size)


# (case, the block, accepted, words of its one warning or None)
MALFORMED = [
    ('good block', blk(0), True, None),
    ('sample_rate_hz 0', blk(0, fs=0.0), False, 'sample_rate_hz = 0.0'),
    ('sample_rate_hz negative', blk(0, fs=-12000.0), False, 'sample_rate_hz = -12000.0'),
    ('sample_rate_hz nan', blk(0, fs=float('nan')), False, 'sample_rate_hz = nan'),
    ('data shorter than channels x num_samples', blk(0, size=150), False,
     '150 samples for 2 channels x 100'),
    ('no channels', blk(0, names=0, axes=0), False, 'for 0 channels'),
    ('channel_axes short: analysed, named', blk(0, axes=1), True,
     'channel_axes has 1 entries for 2 channel_names'),
    ('channel_axes empty', blk(0, axes=0), True, 'channel_axes has 0 entries'),
]


@pytest.mark.parametrize('case, b, accept, words', MALFORMED, ids=[m[0] for m in MALFORMED])
def test_a_single_block(case, b, accept, words):
    v = BlockCheck().check(*b)
    assert v.accept is accept and not v.restart
    if words is None:
        assert v.warnings == []
    else:
        assert len(v.warnings) == 1 and words in v.warnings[0], v.warnings


def run(blocks):
    c = BlockCheck()
    return [c.check(*b) for b in blocks]


def test_axes_mismatch_warns_once_per_stream():
    vs = run([blk(0, axes=1), blk(100, axes=1), blk(200, axes=1)])
    assert [len(v.warnings) for v in vs] == [1, 0, 0] and all(v.accept for v in vs)


# (case, stamps of blocks 0, 100, 200 [samples of offset from i / fs], warnings per block)
STAMPS = [
    ('exact', [0, 0, 0], [0, 0, 0]),
    ('half a sample off: within one sample', [0, 0.5, -0.5], [0, 0, 0]),
    ('two samples late, then again: warned once', [0, 2, 3], [0, 1, 0]),
    ('first block off: the reference, the rest agree with it', [5, 5, 5], [0, 0, 0]),
]


@pytest.mark.parametrize('case, offsets, warned', STAMPS, ids=[s[0] for s in STAMPS])
def test_stamp_against_first_sample_index(case, offsets, warned):
    vs = run([blk(i, stamp=(i + o) / FS) for i, o in zip((0, 100, 200), offsets)])
    assert [len(v.warnings) for v in vs] == warned
    for v in vs:
        for w in v.warnings:
            assert 'header.stamp' in w and 'first_sample_index / sample_rate_hz' in w
    assert all(v.accept for v in vs)


def test_a_gap_with_consistent_stamps_is_not_a_stamp_problem():
    vs = run([blk(0), blk(100), blk(700)])
    assert all(v.warnings == [] for v in vs)


def test_rate_change_takes_a_new_reference():
    vs = run(
        [blk(0), blk(100, fs=2000.0, stamp=5.0), blk(300, fs=2000.0, stamp=5.0 + 200 / 2000.0)])
    assert all(v.warnings == [] for v in vs)


# (case, blocks after 0, 100, 200, restart flags of those)
RESTARTS = [
    ('index back to 0 (publisher restarted, /clock from 0)', [blk(0)], [True]),
    ('index back to 0, stamp forward (real-time restart)', [blk(0, stamp=100.0)], [True]),
    ('index back, stamp 5 s back (bag looped mid-way)', [blk(50, stamp=-5.0)], [True]),
    ('one block repeated: a repeat, not a restart', [blk(100)], [False]),
    ('continues', [blk(300)], [False]),
]


@pytest.mark.parametrize('case, after, flags', RESTARTS, ids=[r[0] for r in RESTARTS])
def test_restart(case, after, flags):
    vs = run([blk(0), blk(100), blk(200)] + after)
    assert [v.restart for v in vs[3:]] == flags
    assert not any(v.restart for v in vs[:3])


def test_after_a_restart_the_stamps_are_checked_against_the_new_stream_and_warned_anew():
    vs = run([blk(0), blk(100, stamp=0.5), blk(0, stamp=50.0), blk(100, stamp=50.1),
              blk(200, stamp=52.0)])
    assert [len(v.warnings) for v in vs] == [0, 1, 0, 0, 1]
    assert vs[2].restart
