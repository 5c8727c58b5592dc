"""Structural resonances of the bearing housing, as streaming digital filters.

The bearing's outer ring, the gears and the shafts shake the housing at its mounting;
the accelerometer sits on the housing, so what it sees is that base motion filtered by
the housing's modes. Each mode ``i`` (natural frequency ``f_i``, damping ratio
``zeta_i``, effective-mass share ``p_i``) responds to the base acceleration ``a`` with a
relative acceleration ``-p_i s^2 / (s^2 + 2 zeta_i w_i s + w_i^2) a``; the total is the
transmissibility

    T(s) = 1 - sum_i p_i s^2 / (s^2 + 2 zeta_i w_i s + w_i^2)

(single mode, p = 1: the classical base-excitation transmissibility
``(2 zeta w s + w^2) / (s^2 + 2 zeta w s + w^2)``). It is 1 at low frequency, about
``p_i / (2 zeta_i)`` at ``f_i``, and ``1 - sum p_i`` far above all modes. This is what makes
a bearing's impacts ring at the housing resonance and gives envelope analysis its band
(Randall & Antoni 2011, section 2).

Discretised with the bilinear transform, pre-warped at each ``f_i`` so the resonance
frequency is exact.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy import signal

from .kernels import housing_modes


def second_order_highpass_sos(f_hz: float, zeta: float, fs_hz: float) -> np.ndarray:
    """Digital ``s^2 / (s^2 + 2 zeta w s + w^2)`` (bilinear, pre-warped at ``f_hz``) as SOS.

    Parameters
    ----------
    f_hz : float
        Natural frequency [Hz], ``0 < f_hz < fs_hz / 2``.
    zeta : float
        Damping ratio (> 0).
    fs_hz : float
        Sample rate [Hz].
    """
    if not (0 < f_hz < 0.5 * fs_hz):
        raise ValueError(f'mode frequency {f_hz} Hz must be between 0 and fs/2 = {0.5 * fs_hz} Hz')
    if not zeta > 0:
        raise ValueError(f'damping ratio {zeta} must be > 0')
    w = 2.0 * fs_hz * math.tan(math.pi * f_hz / fs_hz)   # pre-warped analog frequency
    b, a = signal.bilinear([1.0, 0.0, 0.0], [1.0, 2.0 * zeta * w, w * w], fs=fs_hz)
    return signal.tf2sos(b, a)


def housing_transmissibility(f_hz, modes_hz: Sequence[float], damping: Sequence[float],
                             participation: Sequence[float]) -> np.ndarray:
    """Analog transmissibility ``T(j 2 pi f)`` of the housing (complex, dimensionless)."""
    s = 2j * math.pi * np.asarray(f_hz, dtype=float)
    t = np.ones_like(s)
    for f, z, p in zip(modes_hz, damping, participation):
        w = 2 * math.pi * f
        t = t - p * s ** 2 / (s ** 2 + 2 * z * w * s + w * w)
    return t


class HousingModes:
    """Streaming housing transmissibility for ``n_dirs`` directions (filter state carried).

    Parameters
    ----------
    modes_hz, damping, participation : sequences of float
        One entry per mode: natural frequency [Hz], damping ratio, effective-mass share
        (each in [0, 1], sum <= 1).
    fs_hz : float
        Sample rate [Hz].
    n_dirs : int
        Number of directions filtered independently (3: x, y, z).
    """

    def __init__(self, modes_hz, damping, participation, fs_hz: float, n_dirs: int = 3):
        if not (len(modes_hz) == len(damping) == len(participation)):
            raise ValueError('housing modes: give as many damping ratios and participation '
                             f'factors as mode frequencies (got {len(modes_hz)}, {len(damping)}, '
                             f'{len(participation)})')
        if any(not (0 <= p <= 1) for p in participation) or sum(participation) > 1 + 1e-9:
            raise ValueError(f'housing participation factors {list(participation)} must each be '
                             'in [0, 1] and sum to <= 1 (they are shares of the effective mass)')
        self.participation = np.array([float(p) for p in participation])
        self.sos = np.array(
            [second_order_highpass_sos(f, z, fs_hz) for f, z in zip(modes_hz, damping)])
        # no modes: T = 1 (the sensor sees its mounting's acceleration)
        self.sos = self.sos.reshape(len(self.participation), -1, 6) if len(modes_hz) \
            else np.zeros((0, 1, 6))
        self.zi = np.zeros((len(self.participation), n_dirs, self.sos.shape[1], 2))

    def process(self, x: np.ndarray) -> np.ndarray:
        """Filter one block ``x`` of shape ``(n, n_dirs)`` [m/s^2]; returns the same shape."""
        x = np.ascontiguousarray(x, dtype=float)
        if x.ndim != 2 or x.shape[1] != self.zi.shape[1]:
            raise ValueError(
                f'housing block has shape {x.shape}; expected (n, {self.zi.shape[1]})')
        y = np.empty_like(x)
        housing_modes(x, self.sos, self.zi, self.participation, y)
        return y
