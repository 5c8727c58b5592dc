"""tools/impact_phase.py: the impact amplitudes' modulation with the shaft angle, on impact trains
whose modulation is known by construction."""
import numpy as np
import pytest

FS = 12000.0
SHAFT_HZ = 29.95
FAULT_HZ = 162.19          # BPFI of a 6205 at that speed: not a whole multiple of the shaft


def _impact_train(amplitude_of_phase, seconds=10.0, mode_hz=3400.0, zeta=0.04):
    """Impacts at the fault rate, each a decaying ring of the stand's resonance, amplitude a
    function of the shaft angle [rad] at which it comes; a little Gaussian floor."""
    n = int(seconds * FS)
    x = np.random.default_rng(0).normal(0.0, 0.05, n)
    t_ring = np.arange(int(0.004 * FS)) / FS
    ring = np.exp(-zeta * 2 * np.pi * mode_hz * t_ring) * np.sin(2 * np.pi * mode_hz * t_ring)
    for t in np.arange(0.01, seconds - 0.01, 1.0 / FAULT_HZ):
        i = int(round(t * FS))
        x[i:i + ring.size] += amplitude_of_phase(2 * np.pi * ((t * SHAFT_HZ) % 1.0)) * ring
    return x


def test_a_load_zone_shows_at_1x_and_a_turning_direction_at_2x():
    import impact_phase

    # impacts 1 + 0.5 cos(phi): depth 0.5 at 1x (2 |sum a e^-i phi| / sum a = 0.5), 0 at 2x
    s = impact_phase.impact_phase_statistics(
        _impact_train(lambda phi: 1.0 + 0.5 * np.cos(phi)), FS, FAULT_HZ, SHAFT_HZ)
    assert s['impacts'] == pytest.approx(FAULT_HZ * 10, abs=3)
    # tolerance: the envelope's ring-up and the floor bend each amplitude by a few per cent
    assert s['mod_1x'] == pytest.approx(0.5, abs=0.05)
    assert s['mod_2x'] < 0.05
    # |cos phi| + 0.5: the vertical projection of a turning impact, no load zone
    s = impact_phase.impact_phase_statistics(
        _impact_train(lambda phi: 0.5 + abs(np.cos(phi))), FS, FAULT_HZ, SHAFT_HZ)
    # depth at 2x: 2 * (2 / (3 pi)) / (0.5 + 2 / pi) = 0.37 (Fourier series of |cos|)
    assert s['mod_2x'] == pytest.approx(2 * (2 / (3 * np.pi)) / (0.5 + 2 / np.pi), abs=0.05)
    assert s['mod_1x'] < 0.05


def test_impacts_alike_have_no_spread():
    import impact_phase

    s = impact_phase.impact_phase_statistics(_impact_train(lambda phi: 1.0), FS, FAULT_HZ,
                                             SHAFT_HZ)
    assert s['spread'] < 0.05 and s['mod_1x'] < 0.05 and s['mod_2x'] < 0.05
