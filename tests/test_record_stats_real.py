"""The record statistics on the real CWRU recordings against the numbers the rig's match starts
from.

Reference: the table of the CWRU comparison (docs/match.md), computed from the drive-end channel of
12k_Drive_End_OR007@6_0_130.mat: RMS 0.67 g, kurtosis 7.7, crest factor 5.4, band shares 2.5-3.5 /
3.5-4.5 / 4.5-6 kHz 77 / 21 / 1 %, below 500 Hz 0 %. Tolerances are the rounding of those numbers
(half a unit of their last digit; kurtosis 7.65 rounds to 7.7). The SES lines over their floor are
10 log10 of the SES ratio, as the diagnostic node measures them; the table quoted them as 20 log10
(56.1 / 54.3 / 52.7 dB), i.e. twice these within 1 dB (the rest: the floor window and band).
"""
import pytest

from bearing_common.catalog import load_bearing
from bearing_diag.dsp.record_stats import G, record_statistics
from realdata import cwru


def test_or007_statistics_match_the_reference_table():
    x, fs, shaft_hz = cwru('12k_Drive_End_OR007@6_0_130')
    bpfo = load_bearing('SKF_6205_2RS').fault_frequencies_hz(shaft_hz)['BPFO']
    st = record_statistics(x, fs, bpfo)
    assert st['rms_g'] == pytest.approx(0.67, abs=0.005)
    assert st['rms_m_s2'] == pytest.approx(0.67 * G, abs=0.005 * G)
    assert st['kurtosis'] == pytest.approx(7.7, abs=0.06)
    assert st['crest_factor'] == pytest.approx(5.4, abs=0.05)
    share = [100 * s for s in st['band_share']]
    assert share[3:] == pytest.approx([77, 21, 1], abs=0.5)
    assert share[0] == pytest.approx(0, abs=0.5)
    assert [2 * db for db in st['ses_line_db']] == pytest.approx([56.1, 54.3, 52.7], abs=1.0)
    # the lines sit 0.3 % above 1x/2x/3x BPFO (CWRU's geometry vs the catalog's,
    # docs/diagnostics.md)
    assert ([f / (h * bpfo) for h, f in zip((1, 2, 3), st['ses_line_hz'])]
            == pytest.approx([1.003] * 3, abs=0.002))


def test_healthy_record_has_no_fault_line():
    x, fs, shaft_hz = cwru('normal_0_97')
    bpfo = load_bearing('SKF_6205_2RS').fault_frequencies_hz(shaft_hz)['BPFO']
    st = record_statistics(x, fs, bpfo)
    assert max(st['ses_line_db']) < 8.0            # the node's detection threshold
    assert st['kurtosis'] == pytest.approx(3.0, abs=0.5)
