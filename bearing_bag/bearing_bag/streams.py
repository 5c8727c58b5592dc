"""Read an accelerometer channel of a bag back into one array (no rclpy).

The inverse of what :mod:`bearing_bag.convert` writes for a recording: the blocks of the
stream that carries the channel, put in sample order by their ``first_sample_index``.
Used by tools that compare or fit whole records (``rig_calibrate``, ``tools/match.py``).
"""

from __future__ import annotations

from typing import Dict, Tuple

import numpy as np

from .convert import typestore
from .errors import BagError
from .reader import BagReader

__all__ = ['read_channel']

_BLOCK = 'bearing_msgs/msg/AccelerometerBlock'


def read_channel(path, channel: str) -> Tuple[np.ndarray, float, Dict[str, str]]:
    """One channel of a bag's ``AccelerometerBlock`` messages as a contiguous record.

    Parameters
    ----------
    path : path
        Bag folder or ``.mcap`` file.
    channel : str
        Channel name (e.g. ``drive_end``).

    Returns
    -------
    x : ndarray, shape (n,)
        Samples [m/s^2] in order (a gap between blocks is not filled: it is an error).
    fs : float
        Sample rate [Hz].
    custom_data : dict
        The bag's ``custom_data`` (bearing, condition, speed, ...).

    Raises
    ------
    BagError
        When no block carries the channel (the message lists the channels there are), or
        the blocks leave gaps or change rate.
    """
    r = BagReader(path)
    ts = typestore()
    parts, rates, seen = [], set(), set()
    for m in r.messages():
        if m.type.replace('/msg/', '/') != _BLOCK.replace('/msg/', '/'):
            continue
        b = ts.deserialize_cdr(m.data, _BLOCK)
        names = list(b.channel_names)
        seen.update(names)
        if channel not in names:
            continue
        ns = int(b.num_samples)
        d = np.asarray(b.data, dtype=np.float64)
        if d.size != ns * len(names):
            raise BagError(f'{path}: a block of {b.sensor_id} holds {d.size} values for '
                           f'{len(names)} channels x {ns} samples; repair the bag (bag_repair) '
                           'or convert it again')
        parts.append((int(b.first_sample_index), d.reshape(len(names), ns)[names.index(channel)]))
        rates.add(float(b.sample_rate_hz))
    if not parts:
        raise BagError(f'{path}: no accelerometer channel {channel!r}; channels: '
                       f'{", ".join(sorted(seen)) or "none"}')
    if len(rates) != 1:
        raise BagError(f'{path}: channel {channel!r} comes at several rates {sorted(rates)} Hz')
    parts.sort(key=lambda p: p[0])
    i0 = parts[0][0]
    for (k, x), (k2, _) in zip(parts, parts[1:]):
        if k + x.size != k2:
            raise BagError(f'{path}: channel {channel!r} has a gap or overlap at sample '
                           f'{k + x.size - i0} (next block starts at {k2 - i0}); the record is '
                           'not contiguous')
    return np.concatenate([p[1] for p in parts]), rates.pop(), dict(r.custom_data)
