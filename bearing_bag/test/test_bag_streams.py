"""read_channel gives back, sample for sample, the channel that bag_convert's converter wrote."""
from pathlib import Path

import numpy as np
import pytest

from bearing_bag import BagError
from bearing_bag.convert import recording_to_bag
from bearing_bag.recordings import load_recording
from bearing_bag.streams import read_channel

ROOT = Path(__file__).resolve().parents[2]
CWRU_OR = ROOT.parent / 'shared' / 'data' / 'real' / 'cwru' / '12k_Drive_End_OR007@6_0_130.mat'


def test_channel_comes_back_as_written(tmp_path):
    rec = load_recording(CWRU_OR)
    recording_to_bag(rec, tmp_path / 'bag')
    for ch in ('drive_end', 'base'):
        x, fs, custom = read_channel(tmp_path / 'bag', ch)
        want, fs_want = rec.channel(ch)
        assert fs == fs_want
        # the blocks carry float32 (AccelerometerBlock.data): equal to float32 rounding
        np.testing.assert_allclose(x, want, rtol=2 ** -23, atol=0)
    assert custom['bearing'] == 'SKF_6205_2RS'


def test_unknown_channel_lists_the_channels(tmp_path):
    recording_to_bag(load_recording(CWRU_OR), tmp_path / 'bag')
    with pytest.raises(BagError, match='channels: base, drive_end, fan_end'):
        read_channel(tmp_path / 'bag', 'vertical')
