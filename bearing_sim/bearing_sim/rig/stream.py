"""Block timing of the rig's accelerometer streams: which block is due, its stamp and indices.

No ROS imports: the ``simulation`` node asks a :class:`BlockSchedule` what to do and fills
messages with what it answers. The contract it implements (docs/architecture.md, "Rig
timing"; docs/rig.md, "Timing"):

- The stream starts at the stamp ``t_s`` of the first accepted shaft state (integer ns) in
  fast /clock mode; in real time at that stamp + ``T - lookahead_s`` - 1 us
  (:meth:`BlockSchedule.start_ns_for`: the model windows then end just before the states of
  the grid). Block ``k`` covers ``[t_s + k T, t_s + (k + 1) T)``; its stamp (integer ns) and
  ``first_sample_index`` follow from ``k`` alone, so there is no gap, overlap or drift.
- The model and drivetrain run ``lookahead_s`` (the DAQ filter delay) ahead of the
  stream: block ``k`` needs the shaft speed over the *model window*
  ``[k T + lookahead_s, (k + 1) T + lookahead_s]`` (stream time, seconds since ``t_s``),
  and the model's sample ``m`` is at stream time ``m / fs + lookahead_s``.
- A health switch requested at stream time ``t`` takes effect at the first block ``k``
  whose model window starts at or after ``t``; the first sample of each stream that
  carries it is ``k n_block + ceil(lookahead_s rate)`` (the look-ahead delays it), at
  time ``stamp(k) + lookahead_s``.
- Real time: block ``k`` is due once the clock has passed its end; it is computed when
  the received states cover its window. When they do not and no state has arrived for
  ``timeout_s``, the last speed is held: the first time once the block is also
  ``timeout_s`` overdue (a busy machine that delivers late states is waited for), then,
  until a state arrives again, for every block as soon as it is due (so a dead speed
  source costs one late burst, not a late stream).
- Fast /clock mode: the clock is set 1 ns beyond the end of the next model window, so
  float rounding of a state's stream time cannot leave the window uncovered.
"""

from __future__ import annotations

import math
from typing import Dict, Mapping, Optional, Tuple

import numpy as np

from bearing_common.units import NS_PER_S

__all__ = ['BlockSchedule', 'NOT_DUE', 'WAIT', 'COMPUTE', 'HOLD', 'DONE', 'REAL_TIME_MARGIN_NS',
           'model_inputs', 'window_knots']

#: :meth:`BlockSchedule.real_time_action` answers.
NOT_DUE = 'not_due'      # the clock has not passed the end of the next block
WAIT = 'wait'            # due, but the states do not cover it yet: wait for them
COMPUTE = 'compute'      # due and covered
HOLD = 'hold'            # due, states stale: hold the last speed over the window, then compute
DONE = 'done'            # duration_s reached
#: Real time: a block's model window ends this long before a state of the grid [ns], more
#: than the float rounding of stream times (~1e-11 s after a day of stream) can eat.
REAL_TIME_MARGIN_NS = 1000



class BlockSchedule:
    """Timing of one rig's block stream.

    Parameters
    ----------
    block_duration_s : float
        Block length T [s].
    lookahead_s : float
        How far the model runs ahead of the stream time [s] (the DAQ filter delay).
    rates_hz : mapping of str to float
        Sample rate of each stream [Hz], by sensor id.
    samples_per_block : mapping of str to int
        Samples per block of each stream (``T x rate``).
    duration_s : float
        Stop after this much stream time [s]; 0 = never.
    timeout_s : float
        Real time: a shaft state older than this is stale [s].
    """

    def __init__(self, block_duration_s: float, lookahead_s: float, rates_hz: Mapping[str, float],
                 samples_per_block: Mapping[str, int], duration_s: float = 0.0,
                 timeout_s: float = 0.5):
        self.block_s = float(block_duration_s)
        self.block_ns = self.block_s * NS_PER_S
        self.lookahead_s = float(lookahead_s)
        self.rates_hz = dict(rates_hz)
        self.n_block = {k: int(v) for k, v in samples_per_block.items()}
        self.timeout_s = float(timeout_s)
        self.max_blocks = (int(math.ceil(duration_s / self.block_s - 1e-9)) if duration_s > 0
                           else None)
        #: Samples into a block of the first one carrying a switch made at its boundary.
        self.switch_offset = {
            k: int(math.ceil(self.lookahead_s * r - 1e-9)) for k, r in self.rates_hz.items()}
        self.t_start_ns: Optional[int] = None
        self.k = 0                  # next block to compute
        self.holding = False        # real time: holding the last speed since the last state

    # -- start ------------------------------------------------------------------------------
    @property
    def started(self) -> bool:
        return self.t_start_ns is not None

    def accepts_start(self, state_ns: int, now_ns: int, real_time: bool) -> bool:
        """Whether a state stamped ``state_ns`` may start the stream at ``now_ns``: in real time
        it must be at most one block old (a start-up backlog must not put the start in the past).

        One block, not more: a start on an older state makes the first blocks due at once,
        and they then leave within milliseconds of the publishers' creation, before a
        subscriber's side of the match is complete (a volatile subscriber drops them: 1-23
        first blocks lost in about half the runs of a test with a 1 s bound)."""
        return not real_time or now_ns - state_ns <= self.block_ns

    def start(self, t_start_ns: int) -> None:
        """Block 0 starts at ``t_start_ns`` [ns]."""
        self.t_start_ns = int(t_start_ns)

    def start_ns_for(self, state_ns: int, real_time: bool) -> int:
        """The start of block 0 [ns] for a stream started by a state stamped ``state_ns``.

        Fast /clock mode: ``state_ns``. Real time: ``state_ns + T - lookahead_s -``
        :data:`REAL_TIME_MARGIN_NS`, so that each block's model window ends just before a state
        of the grid the first one is on (when ``T`` is a multiple of the state period): a block
        is computed as soon as that state arrives, ``lookahead_s`` after its end, instead of
        when the next state after a window that ends ``lookahead_s`` past a grid state comes
        (one state period, 20 ms at 50 Hz, after its end).
        """
        if not real_time:
            return int(state_ns)
        return (int(state_ns) + int(round(self.block_ns))
                - int(round(self.lookahead_s * NS_PER_S)) - REAL_TIME_MARGIN_NS)

    @property
    def done(self) -> bool:
        return self.max_blocks is not None and self.k >= self.max_blocks

    def advance(self) -> None:
        """Block ``k`` was published; the next one is ``k + 1``."""
        self.k += 1

    # -- block k ----------------------------------------------------------------------------
    def stream_time_s(self, t_ns: int) -> float:
        """Stream time [s] (since the first sample of block 0) of node-clock time ``t_ns``."""
        return (t_ns - self.t_start_ns) * 1e-9

    def window(self, k: int) -> Tuple[float, float]:
        """Stream time [s] of the model window of block ``k``: (start, end)."""
        t0 = k * self.block_s + self.lookahead_s
        return t0, t0 + self.block_s

    def stamp_ns(self, k: int) -> int:
        """Stamp of block ``k`` (time of its first sample) [ns]."""
        return self.t_start_ns + int(round(k * self.block_ns))

    def end_ns(self, k: int) -> int:
        """End of block ``k`` (= stamp of block ``k + 1``) [ns]."""
        return self.stamp_ns(k + 1)

    def first_sample_index(self, k: int, sensor_id: str) -> int:
        return k * self.n_block[sensor_id]

    # -- health switches ---------------------------------------------------------------------
    def switch_effective(self, k: int, request_s: float) -> bool:
        """Whether a switch requested at stream time ``request_s`` [s] takes effect at block ``k``
        (the first block boundary at or after it: never retroactively)."""
        return self.window(k)[0] >= request_s

    def health_first_indices(self, k: int) -> Dict[str, int]:
        """First sample index per stream that carries a health state set at block ``k``
        (block 0: the stream's first sample)."""
        return {s: self.first_sample_index(k, s) + (self.switch_offset[s] if k > 0 else 0)
                for s in self.n_block}

    def health_stamp_ns(self, k: int) -> int:
        """Time [ns] of the first sample carrying a health state set at block ``k``."""
        return self.stamp_ns(k) + (int(round(self.lookahead_s * NS_PER_S)) if k > 0 else 0)

    # -- pacing ------------------------------------------------------------------------------
    def real_time_action(self, now_ns: int, covered: bool, state_age_s: float) -> str:
        """What to do about block ``k`` at node-clock time ``now_ns`` [ns].

        Parameters
        ----------
        covered : bool
            The received states cover the block's model window.
        state_age_s : float
            Wall time since the last received state [s] (inf if none).

        Returns
        -------
        str
            :data:`DONE`, :data:`NOT_DUE`, :data:`COMPUTE`, :data:`WAIT` or :data:`HOLD`
            (the caller holds the speed, calls :meth:`held`, then computes).
        """
        if self.done:
            return DONE
        end = self.end_ns(self.k)
        if now_ns < end:
            return NOT_DUE
        if covered:
            return COMPUTE
        if state_age_s > self.timeout_s and (self.holding
                                             or (now_ns - end) * 1e-9 > self.timeout_s):
            return HOLD
        return WAIT

    def late_s(self, k: int, now_ns: int) -> float:
        """How long after its end block ``k`` leaves at ``now_ns`` [s]."""
        return (now_ns - self.end_ns(k)) * 1e-9

    def held(self) -> None:
        """The last speed was held over block ``k``'s window (stale states)."""
        self.holding = True

    def state_received(self) -> None:
        """A shaft state arrived: the speed is live again."""
        self.holding = False

    def clock_target_ns(self, k: int) -> int:
        """Fast mode: the /clock [ns] that makes speed_profile cover block ``k``'s model window
        (1 ns beyond its end)."""
        return self.t_start_ns + int(math.ceil(self.window(k)[1] * NS_PER_S)) + 1


def model_inputs(track, window: Tuple[float, float], lookahead_s: float, n_model: int,
                 model_rate_hz: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the bearing model and the chain need for one model window.

    Parameters
    ----------
    track : bearing_sim.rig.speed_track.ShaftSpeedTrack
        Received speed knots (stream time [s]); must cover ``window``.
    window : (float, float)
        Model window (start, end), stream time [s].
    lookahead_s : float
        Model time 0 = stream time ``lookahead_s`` [s].
    n_model : int
        Model samples per block.
    model_rate_hz : float

    Returns
    -------
    knot_times_s : ndarray
        Knot times in model time [s], starting at the window start and ending at its end.
    knot_speeds_rad_s : ndarray
        Shaft speed at those knots [rad/s] (linear in between).
    speed_rad_s : ndarray
        Shaft speed at each model sample of the window [rad/s] (for the drivetrain).
    """
    kt, kw = window_knots(track, window, lookahead_s)
    w = track.speed_at(window[0] + np.arange(n_model) / model_rate_hz)
    return kt, kw, w


def window_knots(track, window: Tuple[float, float],
                 lookahead_s: float) -> Tuple[np.ndarray, np.ndarray]:
    """The speed knots the bearing model takes over ``window`` (stream time [s]): one at each
    end (interpolated) and the received ones between, times in model time (minus
    ``lookahead_s``) [s], speeds [rad/s]. A window that ends at a received knot (the part of a
    block the states cover so far) gets that knot's own speed."""
    a, b = window
    kt, kw = track.knots(a, b)
    inner = (kt > a) & (kt < b)
    kt = np.concatenate([[a], kt[inner], [b]])
    kw = np.concatenate([[track.speed_at(a)], kw[inner], [track.speed_at(b)]])
    return kt - lookahead_s, kw
