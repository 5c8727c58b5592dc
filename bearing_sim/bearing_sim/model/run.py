"""Offline driver: run a :class:`BearingModel` over a whole speed profile."""

from __future__ import annotations

from typing import Dict, Tuple

import numpy as np

from .bearing_model import BearingModel
from .config import ModelConfig


def simulate(config: ModelConfig, speed_t_s, speed_rad_s, duration_s: float,
             block_s: float = 0.1, keep_states: bool = True
             ) -> Tuple[np.ndarray, np.ndarray, Dict[str, np.ndarray]]:
    """Simulate ``duration_s`` seconds block by block, as the simulation node does.

    Returns
    -------
    t_s : ndarray (n,)
        Sample times [s].
    accel_m_s2 : ndarray (n, 2)
        Outer-ring acceleration x, y [m/s^2].
    states : dict
        The blocks' states concatenated (empty if ``keep_states`` is False).
    """
    m = BearingModel(config)
    fs = config.output_rate_hz
    n_total = int(round(duration_s * fs))
    nb = max(1, int(round(block_s * fs)))
    acc = np.empty((n_total, 2))
    states = {}
    i = 0
    while i < n_total:
        n = min(nb, n_total - i)
        blk = m.advance(n, speed_t_s, speed_rad_s)
        acc[i:i + n] = blk.accel_m_s2
        if keep_states:
            for k, v in blk.states.items():
                states.setdefault(k, []).append(v)
        i += n
    states = {k: np.concatenate(v) for k, v in states.items()}
    return np.arange(n_total) / fs, acc, states
