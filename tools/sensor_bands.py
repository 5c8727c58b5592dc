#!/usr/bin/env python3
"""Where a fault record's energy goes: its band powers at the drive-end and fan-end sensors over
the healthy record's (real CWRU records).

For each record and each of the two housing sensors (``drive_end``, ``fan_end``): the record's
RMS [m/s^2] and, per band of :data:`bearing_diag.dsp.record_stats.BANDS_HZ` above 0.5 kHz, the
RMS of what it holds beyond the healthy record ``normal_0_97`` on the same sensor,
``sqrt(max(0, P_record - P_healthy))`` [m/s^2] (band powers from
:func:`~bearing_diag.dsp.record_stats.band_powers`): the fault's own share of the band,
whatever path carried it there. docs/match.md ("Two sensors") has the table this prints.

Usage: python tools/sensor_bands.py [RECORD ...]  (file stems in ../shared/data/real/cwru;
default every record there but the healthy one)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()

import match  # noqa: E402

from bearing_bag.recordings import load_cwru  # noqa: E402
from bearing_diag.dsp.record_stats import BANDS_HZ, band_powers, rms  # noqa: E402

HEALTHY = 'normal_0_97'
SENSORS = ('drive_end', 'fan_end')
#: The bands reported: those of BANDS_HZ above 0.5 kHz (below it, shaft lines and drift).
EDGES_HZ = tuple(e for e in BANDS_HZ if e >= 500.0)


def band_excess_rms(x, fs: float, x_healthy, fs_healthy: float, edges_hz=EDGES_HZ) -> np.ndarray:
    """RMS [m/s^2] of what record ``x`` holds beyond ``x_healthy`` in each band ``edges_hz``
    [Hz]: ``sqrt(max(0, P_x - P_healthy))`` of their band powers (each record's own rate)."""
    p, _ = band_powers(x, fs, edges_hz)
    p0, _ = band_powers(x_healthy, fs_healthy, edges_hz)
    return np.sqrt(np.maximum(p - p0, 0.0))


def main(argv=None) -> int:
    names = (argv if argv is not None else sys.argv[1:]) or sorted(
        p.stem for p in match.DATA.glob('*.mat') if p.stem != HEALTHY)
    healthy = load_cwru(match.DATA / f'{HEALTHY}.mat')
    healthy_channels = {sensor: healthy.channel(sensor) for sensor in SENSORS}   # once
    bands = ', '.join(f'{a / 1e3:g}-{b / 1e3:g}' for a, b in zip(EDGES_HZ[:-1], EDGES_HZ[1:]))
    print(f'| record | sensor | RMS [m/s^2] | beyond {HEALTHY}, per band {bands} kHz [m/s^2] '
          '| beyond it, all bands |')
    print('|---|---|---|---|---|')
    for name in names:
        rec = load_cwru(match.DATA / f'{name}.mat')
        for sensor in SENSORS:
            x, fs = rec.channel(sensor)
            ex = band_excess_rms(x, fs, *healthy_channels[sensor])
            print(f"| {name} | {sensor} | {rms(x):.2f} | {' / '.join(f'{v:.2f}' for v in ex)} "
                  f'| {float(np.sqrt(np.sum(ex ** 2))):.2f} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
