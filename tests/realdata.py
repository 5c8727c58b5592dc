"""The real recordings of ../shared/data/real for the tests, read by bearing_bag's loaders
(the same ones bag_convert uses: one CWRU loader, one MFPT loader)."""
from pathlib import Path

import pytest

from bearing_bag.recordings import load_cwru, load_mfpt

REAL = Path(__file__).resolve().parents[1].parent / 'shared' / 'data' / 'real'


def _need(path: Path) -> Path:
    if not path.exists():
        pytest.fail(f'real recording {path} is missing; the tests need ../shared/data/real next '
                    'to the repo')
    return path


def cwru(name: str, channel: str = 'drive_end'):
    """(x [m/s^2], fs [Hz], shaft_hz [Hz]) of one channel of the CWRU record ``name`` (file
    stem)."""
    rec = load_cwru(_need(REAL / 'cwru' / f'{name}.mat'))
    x, fs = rec.channel(channel)
    return x, fs, rec.shaft_hz


def mfpt(name: str):
    """(x [m/s^2], fs [Hz], shaft_hz [Hz]) of the MFPT record ``name`` (file stem)."""
    rec = load_mfpt(_need(REAL / 'mfpt' / f'{name}.mat'))
    x, fs = rec.channel('radial')
    return x, fs, rec.shaft_hz
