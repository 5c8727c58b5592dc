"""Checks of each incoming accelerometer block against its own stream, before analysis.

:class:`BlockCheck` (one per sensor stream) reads only the block's header fields, so it
runs on every block as it arrives and needs no ROS:

* **malformed** (the block is skipped, WARN): ``sample_rate_hz`` not a finite positive
  number, no channels or no samples, or ``data`` not ``channels x num_samples`` long.
  Bad input is WARN, never ERROR: ERROR on ``/diagnostics`` means a bearing fault.
* **inconsistent** (the block is analysed, WARN once per stream, naming the field):
  ``channel_axes`` not one entry per ``channel_names`` entry; ``header.stamp`` more than
  one sample away from where ``first_sample_index / sample_rate_hz`` puts it (the stream's
  first block is the reference: ``stamp = t_first + (index - index_first) / fs``).
* **restart** (the block starts a new stream): the index goes back to 0, or goes back and
  the stamp jumps back by more than ``restart_jump_s``, as when a publisher is restarted
  or a bag loops. The node then forgets the old stream's verdict and starts from
  "collecting" (a smaller step back is a repeat or reordering: the analysis reports and
  resets it as before).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional

__all__ = ['BlockVerdict', 'BlockCheck']


@dataclass
class BlockVerdict:
    """What :meth:`BlockCheck.check` found in one block."""

    accept: bool = True                           # analyse the block
    restart: bool = False                         # it starts a new stream
    warnings: List[str] = field(default_factory=list)   # each WARN once, naming the field


class BlockCheck:
    """Header checks of one sensor's stream of blocks (see the module docstring).

    Parameters
    ----------
    restart_jump_s : float
        A step back in the stamp larger than this [s] (with the index going back) is a
        restarted stream.
    """

    def __init__(self, restart_jump_s: float = 1.0):
        self.restart_jump_s = float(restart_jump_s)
        self._expected: Optional[int] = None      # first_sample_index the next block should have
        self._last_stamp: Optional[float] = None
        self._anchor: Optional[tuple] = None      # (index, stamp [s], fs) the
                                                  # stamps are checked against
        self._warned: set = set()                 # fields already warned about in this stream

    def check(self, first_index: int, fs: float, stamp_s: float, num_samples: int,
              channel_names: int, channel_axes: int, data_size: int) -> BlockVerdict:
        """Check one block (counts of ``channel_names``, ``channel_axes`` and ``data``).

        Parameters
        ----------
        first_index : int
            ``first_sample_index``.
        fs : float
            ``sample_rate_hz`` [Hz].
        stamp_s : float
            ``header.stamp`` [s].
        num_samples, channel_names, channel_axes, data_size : int
            ``num_samples``, ``len(channel_names)``, ``len(channel_axes)``, ``len(data)``.
        """
        v = BlockVerdict()
        if not (math.isfinite(fs) and fs > 0):
            v.accept = False
            v.warnings.append(f'malformed block: sample_rate_hz = {fs!r}, not a finite positive '
                              'number; block skipped')
            return v
        if channel_names == 0 or num_samples == 0 or data_size != channel_names * num_samples:
            v.accept = False
            v.warnings.append(f'malformed block: {data_size} samples for {channel_names} '
                              f'channels x {num_samples}; block skipped')
            return v
        if (self._expected is not None and first_index < self._expected
                and (first_index == 0 or stamp_s < self._last_stamp - self.restart_jump_s)):
            v.restart = True
            self._anchor = None
            self._warned.clear()
        if channel_axes != channel_names and 'channel_axes' not in self._warned:
            self._warned.add('channel_axes')
            v.warnings.append(f'channel_axes has {channel_axes} entries for {channel_names} '
                              'channel_names (one axis per channel expected); block analysed')
        if self._anchor is None or self._anchor[2] != fs:
            self._anchor = (first_index, stamp_s, fs)
        else:
            i0, t0, _ = self._anchor
            want = t0 + (first_index - i0) / fs
            off = stamp_s - want
            if abs(off) > 1.0 / fs + 1e-9 and 'header.stamp' not in self._warned:
                self._warned.add('header.stamp')
                v.warnings.append(f'header.stamp {stamp_s:.9f} s is {off * fs:+.1f} samples off '
                                  f'first_sample_index / sample_rate_hz ({want:.9f} s from the '
                                  'stream\'s first block); block analysed, stamps taken as '
                                  'given')
        self._expected = first_index + num_samples
        self._last_stamp = stamp_s
        return v
