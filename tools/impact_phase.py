#!/usr/bin/env python3
"""How a record's fault impacts vary with the shaft angle: real CWRU records against their twins.

Each impact is a peak of the 2-5 kHz band-passed Hilbert envelope of the drive-end channel, at
least 0.7 fault periods after the one before; its amplitude is the largest envelope value of
the 3.2-3.7 kHz band (the stand's resonance) within 2 ms of it, and its shaft angle is
``t f_r mod 1`` (the records have no tacho, so the angle is relative). Per record: the mean
amplitude [m/s^2], its spread (std / mean) and its modulation depth at 1x and 2x the shaft,
``2 |sum a_k exp(-i m phi_k)| / sum a_k``: a load that changes round the shaft (the load zone
passing an inner-race defect; a load turning with the shaft) modulates at 1x, the direction of
a rotating defect's impacts seen by a one-axis sensor at 2x. docs/match.md ("Impacts by shaft
angle") has the table this prints.

Usage: python tools/impact_phase.py [RECORD ...]  (file stems in ../shared/data/real/cwru;
default the inner- and outer-race records)
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy import signal

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()

import match  # noqa: E402

from bearing_bag.recordings import load_cwru  # noqa: E402
from bearing_bag.streams import read_channel  # noqa: E402
from bearing_common.catalog import load_bearing  # noqa: E402

DEFAULT = ('12k_Drive_End_IR007_0_105', '12k_Drive_End_OR007@6_0_130',
           '12k_Drive_End_OR007@6_1_131')
PICK_BAND_HZ = (2000.0, 5000.0)
AMPLITUDE_BAND_HZ = (3200.0, 3700.0)


def band_envelope(x, fs, band_hz):
    """Hilbert envelope of a band at the full rate (the diagnostics'
    :func:`~bearing_diag.dsp.envelope.squared_envelope` decimates to the band: the largest of its
    few samples per impact gave impacts alike a spread of 0.2)."""
    sos = signal.butter(4, [band_hz[0], band_hz[1]], 'bandpass', fs=fs, output='sos')
    return np.abs(signal.hilbert(signal.sosfiltfilt(sos, x)))


def impact_phase_statistics(x, fs, fault_hz, shaft_hz):
    """Mean, spread and 1x/2x shaft modulation depth of the impact amplitudes."""
    pick = band_envelope(x, fs, PICK_BAND_HZ)
    peaks, _ = signal.find_peaks(pick, distance=int(0.7 * fs / fault_hz))
    env = band_envelope(x, fs, AMPLITUDE_BAND_HZ)
    w = int(0.002 * fs)
    peaks = peaks[peaks + w < len(x)]
    a = np.array([env[p:p + w].max() for p in peaks])
    phi = 2 * np.pi * ((peaks / fs * shaft_hz) % 1.0)
    depth = [2 * abs(np.sum(a * np.exp(-1j * m * phi))) / np.sum(a) for m in (1, 2)]
    return {'impacts': len(a), 'mean': float(a.mean()), 'spread': float(a.std() / a.mean()),
            'mod_1x': float(depth[0]), 'mod_2x': float(depth[1])}


def main(argv=None) -> int:
    names = (argv if argv is not None else sys.argv[1:]) or list(DEFAULT)
    print('| record | | impacts | mean [m/s^2] | spread | modulation 1x / 2x shaft |')
    print('|---|---|---|---|---|---|')
    with tempfile.TemporaryDirectory(prefix='impact_phase_') as work:
        for name in names:
            path = match.DATA / f'{name}.mat'
            spec = match.twin_spec(path)
            x_real, fs_real = load_cwru(path).channel(match.CHANNEL)
            twin = Path(work) / name
            match.simulate_twin(spec, twin)
            x_sim, fs_sim, _ = read_channel(twin, match.CHANNEL)
            shaft_hz = spec['rpm'] / 60.0
            fault_hz = load_bearing(spec['bearing']).fault_frequencies_hz(shaft_hz)[
                match.FAULT_TYPE[spec['condition']]]
            for label, x, fs in (('real', x_real, fs_real), ('twin', x_sim, fs_sim)):
                s = impact_phase_statistics(x, fs, fault_hz, shaft_hz)
                print(f"| {name} | {label} | {s['impacts']} | {s['mean']:.2f} | {s['spread']:.2f} "
                      f"| {s['mod_1x']:.2f} / {s['mod_2x']:.2f} |")
    return 0


if __name__ == '__main__':
    sys.exit(main())
