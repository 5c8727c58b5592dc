"""The bags shipped in bags/ are what bags/README.md says: readable by rosbags and by the
mcap reader with CRCs, and their samples are the CWRU files' samples x 9.80665."""
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CWRU = ROOT.parent / 'shared' / 'data' / 'real' / 'cwru'
SHIPPED = {'cwru_OR007_6_0': ('12k_Drive_End_OR007@6_0_130.mat', 'X130', 'outer_race', 1796),
           'cwru_IR007_0': ('12k_Drive_End_IR007_0_105.mat', 'X105', 'inner_race', 1797)}


@pytest.mark.parametrize('name', sorted(SHIPPED))
def test_shipped_bag_matches_its_source(name):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader
    from scipy.io import loadmat
    src, var, condition, rpm = SHIPPED[name]
    bag = ROOT / 'bags' / name
    for f in bag.glob('*.mcap'):
        with open(f, 'rb') as fh:
            n = sum(1 for _ in make_reader(fh, validate_crcs=True).iter_messages())
    with AnyReader([bag]) as r:
        assert r.message_count == n
        blocks = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages()
                  if c.topic == '/accel/uniaxial']
        health = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages()
                  if c.topic == '/bearing_health']
    assert health[0].condition == condition and health[0].bearing == 'SKF_6205_2RS'
    raw = loadmat(str(CWRU / src))
    data = np.concatenate([np.frombuffer(b.data, np.float32).reshape(3, b.num_samples)
                           for b in blocks], axis=1)
    for i, key in enumerate(('DE', 'FE', 'BA')):
        np.testing.assert_array_equal(data[i], (raw[f'{var}_{key}_time'].ravel() * 9.80665)
                                      .astype(np.float32))
    assert float(raw[f'{var}RPM'].ravel()[0]) == rpm
