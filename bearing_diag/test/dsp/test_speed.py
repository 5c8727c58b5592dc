"""bearing_diag.dsp.speed: tacho-less shaft speed from a harmonic series."""
import numpy as np
import pytest

from bearing_diag.dsp.spectrum import amplitude_spectrum
from bearing_diag.dsp.speed import estimate_shaft_hz


@pytest.mark.parametrize('shaft_hz', [7.31, 23.7, 41.05])
def test_harmonic_series_gives_its_fundamental(shaft_hz):
    # 1x..5x with decaying amplitudes, a strong non-harmonic resonance, noise.
    rng = np.random.default_rng(4)
    fs, n = 2048.0, 16384
    t = np.arange(n) / fs
    x = sum(1.0 / h * np.cos(2 * np.pi * h * shaft_hz * t + h) for h in range(1, 6))
    x += 2.0 * np.cos(2 * np.pi * 331.0 * t) + rng.normal(0, 0.3, n)
    f, a = amplitude_spectrum(x, fs)
    est = estimate_shaft_hz(f, a, 5.0, 60.0)
    # 0.1 %: sub-bin refinement over harmonics (bin = 0.125 Hz = 0.5-1.7 %)
    assert est.shaft_hz == pytest.approx(shaft_hz, rel=1e-3)
    assert est.margin > 1.3


def test_empty_search_range_is_an_error():
    f = np.linspace(0, 100, 1001)
    with pytest.raises(ValueError, match='speed search range'):
        estimate_shaft_hz(f, np.ones_like(f), 50.0, 40.0)
