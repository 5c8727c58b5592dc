"""Loaders of the real recordings in ../shared/data/real (resolved from the repo root)."""
from pathlib import Path

import numpy as np
import pytest

G = 9.80665                     # standard gravity [m/s^2 per g]
REPO = Path(__file__).resolve().parents[3]
REAL = REPO.parent / 'shared' / 'data' / 'real'


def _need(path: Path) -> Path:
    if not path.exists():
        pytest.fail(f'real recording {path} is missing; the tests need ../shared/data/real next to the repo')
    return path


def cwru(name: str):
    """(x [m/s^2], fs [Hz], shaft_hz [Hz]) of a CWRU drive-end record ``name`` (file stem)."""
    from scipy.io import loadmat
    d = loadmat(_need(REAL / 'cwru' / f'{name}.mat'))
    rec = name.split('_')[-1].zfill(3)
    x = d[f'X{rec}_DE_time'].ravel() * G
    fs = 48000.0 if name.startswith('normal') else 12000.0
    rpm = float(np.ravel(d[f'X{rec}RPM'])[0])
    return x, fs, rpm / 60.0


def mfpt(name: str):
    """(x [m/s^2], fs [Hz], shaft_hz [Hz]) of an MFPT record ``name`` (file stem)."""
    from scipy.io import loadmat
    b = loadmat(_need(REAL / 'mfpt' / f'{name}.mat'))['bearing']
    x = np.ravel(b['gs'][0, 0]) * G
    fs = float(np.ravel(b['sr'][0, 0])[0])
    shaft = float(np.ravel(b['rate'][0, 0])[0])
    return x, fs, shaft
