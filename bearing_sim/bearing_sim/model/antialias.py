"""Streaming anti-alias decimation of the integrator's output to the published rate.

The integrator writes one box-averaged acceleration per step at ``fs_int = R * fs_out``.
A linear-phase Kaiser FIR low-pass (pass band to 0.4 fs_out, stop band from 0.6 fs_out,
>= 80 dB down) is applied at the kept samples only, so anything that would alias into
[0, 0.4 fs_out] is attenuated by >= 80 dB. The filter is centred (zero delay): the
model integrates ``delay`` steps ahead of the last published sample.

References
----------
J. F. Kaiser, "Nonrecursive digital filter design using the I0-sinh window function",
Proc. IEEE ISCAS 1974; scipy.signal.kaiserord / firwin.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.signal import firwin, kaiserord

PASS_EDGE = 0.4      # x fs_out
STOP_EDGE = 0.6      # x fs_out
STOP_DB = 80.0


def design_decimator(factor: int, fs_out_hz: float):
    """Return ``(taps, delay)``: a centred FIR for decimation by ``factor``.

    ``len(taps) = 2 * delay + 1`` and ``delay`` is a multiple of ``factor``, so output
    sample k is centred on integrator step ``k * factor``.
    """
    if factor == 1:
        return np.ones(1), 0
    fs_int = factor * fs_out_hz
    width = (STOP_EDGE - PASS_EDGE) * fs_out_hz / (0.5 * fs_int)
    ntaps, beta = kaiserord(STOP_DB, width)
    half = int(np.ceil((ntaps - 1) / 2 / factor)) * factor
    taps = firwin(2 * half + 1, 0.5 * (PASS_EDGE + STOP_EDGE) * fs_out_hz,
                  window=('kaiser', beta), fs=fs_int)
    return taps, half


@njit(cache=True, nogil=True)
def fir_decimate(seg, rev, factor, n, out):
    """``out[k, c] = sum_j rev[j] * seg[k * factor + j, c]`` for ``k < n``, summed in tap order.

    The FIR evaluated at the kept samples only. Each channel is split into its ``factor``
    phases (``seg[q::factor]``, contiguous), so that the inner loop runs over the output
    samples with independent sums (it vectorises without reassociating them): the same sums
    in the same order as the dot product of each sample's window with ``rev``, ~4x faster than
    numpy's product of the strided window view (which is not a BLAS layout).

    Parameters
    ----------
    seg : ndarray, (m, channels), m >= (n - 1) * factor + len(rev)
        Integrator samples [m/s^2].
    rev : ndarray
        The taps, reversed.
    factor : int
        Decimation factor R.
    n : int
        Output samples.
    out : ndarray, (n, channels)
        Written [m/s^2].
    """
    n_taps = rev.shape[0]
    m = seg.shape[0]
    phases = np.empty((factor, (m + factor - 1) // factor))
    acc = np.empty(n)
    for c in range(seg.shape[1]):
        for i in range(m):
            phases[i % factor, i // factor] = seg[i, c]
        acc[:] = 0.0
        for j in range(n_taps):
            h = rev[j]
            row = phases[j % factor]
            p = j // factor
            for k in range(n):
                acc[k] += h * row[k + p]
        for k in range(n):
            out[k, c] = acc[k]


class StreamingDecimator:
    """Centred FIR decimator with carried history (pre-history = zeros = equilibrium)."""

    def __init__(self, factor: int, fs_out_hz: float, channels: int = 2):
        self.factor = int(factor)
        self.taps, self.delay = design_decimator(self.factor, fs_out_hz)
        self._rev = self.taps[::-1].copy()
        # samples for integrator steps g in [first_step, ...); first_step starts at -delay
        self._buf = np.zeros((self.delay, channels))
        self.first_step = -self.delay

    def push(self, x: np.ndarray) -> None:
        self._buf = np.concatenate([self._buf, x], axis=0) if len(self._buf) else x.copy()

    def pull(self, k0: int, n: int) -> np.ndarray:
        """Output samples k0..k0+n-1 (needs steps up to (k0+n-1)*R + delay pushed)."""
        R, d = self.factor, self.delay
        start = k0 * R - d - self.first_step
        stop = (k0 + n - 1) * R + d - self.first_step + 1
        if start < 0 or stop > len(self._buf):
            raise RuntimeError('decimator: integrator steps missing for the requested samples')
        seg = np.ascontiguousarray(self._buf[start:stop])
        out = np.empty((n, seg.shape[1]))
        fir_decimate(seg, self._rev, R, n, out)
        # keep what the next block needs: steps from (k0+n)*R - d on
        keep_from = (k0 + n) * R - d - self.first_step
        self._buf = self._buf[keep_from:].copy()
        self.first_step += keep_from
        return out
