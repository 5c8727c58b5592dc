"""The DAQ's anti-alias filtering and decimation from the rig's internal rate to a stream's rate.

A linear-phase FIR low-pass (Kaiser window, cut-off ``passband`` x the output Nyquist
band edge, >= ``stop_db`` attenuation from the output Nyquist frequency up) followed by
keeping every ``factor``-th sample, as a delta-sigma DAQ does. The filter delays
everything by ``(numtaps - 1) / 2`` input samples; :class:`DaqDecimator` reports that
delay so the caller can run its sources ahead by the same amount and keep every stream
aligned with its time stamps. All streams of a rig use the same number of taps, so they
share one delay.
"""

from __future__ import annotations

import numpy as np
from scipy import fft, signal


def daq_fir(factor: int, numtaps: int, passband: float = 0.45) -> np.ndarray:
    """FIR taps of the anti-alias low-pass for decimation by ``factor``.

    Parameters
    ----------
    factor : int
        Decimation factor (1 = filter only).
    numtaps : int
        Number of taps (odd, so the delay is an integer number of samples).
    passband : float
        Edge of the flat pass band as a fraction of the OUTPUT sample rate; the stop band
        starts at 0.5 fs_out and the -6 dB point sits half-way between.

    Returns
    -------
    ndarray
        ``numtaps`` taps with unit DC gain.
    """
    if numtaps % 2 != 1:
        raise ValueError(f'numtaps {numtaps} must be odd (integer group delay)')
    edge = (passband + 0.5) / 2.0 / factor          # -6 dB point in units of fs_in
    h = signal.firwin(numtaps, edge, window=('kaiser', 8.0), fs=1.0)
    return h / h.sum()


def numtaps_for(factor: int, passband: float = 0.45, stop_db: float = 80.0) -> int:
    """Odd number of taps meeting ``stop_db`` from ``0.5 fs_out`` with the pass band flat to
    ``passband fs_out``."""
    width = (0.5 - passband) / factor * 2.0          # transition width, relative
                                                     # to the input Nyquist
    n, _ = signal.kaiserord(stop_db, width)
    return int(n) | 1


class DaqDecimator:
    """Streaming FIR + decimation of blocks whose length is a multiple of ``factor``.

    Output sample ``j`` is the filtered input sample ``j * factor`` (global indices), so
    consecutive blocks join without gap or overlap. The convolution is done by FFT, with the
    filter's spectrum computed once per block length (the same to rounding as a direct sum).
    """

    def __init__(self, factor: int, numtaps: int, n_channels: int, passband: float = 0.45):
        if int(factor) != factor or factor < 1:
            raise ValueError(f'decimation factor {factor} must be an integer >= 1')
        self.factor = int(factor)
        self.h = daq_fir(self.factor, numtaps, passband)
        self.delay_samples = (numtaps - 1) // 2      # at the input rate
        self.n_channels = int(n_channels)
        self._buf = np.zeros((self.n_channels, numtaps - 1))   # history, then the block
        self._spectra = {}                                     # FFT length -> filter spectrum
        self._input = None                                     # the last view input_buffer gave

    def input_buffer(self, n: int) -> np.ndarray:
        """The ``(n_channels, n)`` array the next block of ``n`` samples may be written into
        (channel-major), to be passed to :meth:`process_channels`."""
        self._input = self._block(n)[:, self.h.size - 1:]
        return self._input

    def _block(self, n: int) -> np.ndarray:
        m = self.h.size - 1
        if self._buf.shape[1] != m + n:
            buf = np.zeros((self.n_channels, m + n))
            buf[:, :m] = self._buf[:, :m]
            self._buf = buf
        return self._buf

    def process_channels(self, x: np.ndarray) -> np.ndarray:
        """Filter and decimate one block ``x`` (n_channels, n) -> (n_channels, n // factor)."""
        n = x.shape[1]
        if n % self.factor:
            raise ValueError(f'block of {n} samples is not a multiple of the decimation factor '
                             f'{self.factor}')
        full = self._block(n)
        m = self.h.size - 1
        if x is not self._input:
            full[:, m:] = x
        self._input = None
        nfft = fft.next_fast_len(full.shape[1], real=True)
        spectrum = self._spectra.get(nfft)
        if spectrum is None:
            spectrum = self._spectra[nfft] = fft.rfft(self.h, nfft)
        # circular convolution of length >= the buffer: its samples m.. are the linear 'valid' ones
        y = fft.irfft(fft.rfft(full, nfft, axis=1) * spectrum, nfft,
                      axis=1)[:, m:full.shape[1]:self.factor]
        full[:, :m] = full[:, n:]
        return y

    def process(self, x: np.ndarray) -> np.ndarray:
        """Filter and decimate one block ``x`` (n, n_channels) -> (n // factor, n_channels)."""
        x = np.asarray(x, dtype=float)
        if x.shape[0] % self.factor:
            raise ValueError(f'block of {x.shape[0]} samples is not a multiple of the decimation '
                             f'factor {self.factor}')
        return self.process_channels(x.T).T
