"""Real CWRU records against their simulated twins, held to the match tolerances (docs/match.md).

All five records (the ball fault, the outer-race fault at 0 and 1 hp, the inner-race fault and
the healthy record), each against the twin
that ``make match`` simulates (``cwru_stand`` rig, same condition, size, clock, load, speed and
rate, seed 0), compared by ``tools/match.py``: diagnostic verdict identical, fault line within
0.5 %, RMS within +/-3 dB, kurtosis and crest factor within +/-30 %, SES lines at 1x-3x within
+/-6 dB, band powers within +/-6 dB where the real band holds >= 5 % (the tolerances are
``match.TOLERANCES``).

Every check must pass except those in ``KNOWN_MISSES``, which must still miss (strict: a check that
starts to pass fails here until it is taken off the list); docs/match.md says why each misses.
"""
import match
import pytest

from realdata import REAL

pytestmark = pytest.mark.slow

#: record -> check -> why the twin misses it today (docs/match.md, "Where the twin misses").
KNOWN_MISSES = {
    '12k_Drive_End_B007_0_118': {},         # every check within tolerance: the ball pit is off
                                            # its rolling track (rig file), defect noise only
    '12k_Drive_End_OR007@6_0_130': {},      # every check within tolerance
    '12k_Drive_End_OR007@6_1_131': {},      # every check within tolerance
    '12k_Drive_End_IR007_0_105': {
        'RMS': 'the model\'s inner-race impacts reach the housing as strong as its outer-race '
               'ones (twin 0.67 against 0.67 g); the stand\'s arrive 7 dB weaker (0.29 against '
               '0.67 g): +7.3 dB',
        'kurtosis': 'the model\'s inner-race impacts are 4 times stronger in the load zone than '
                    'round the rest of the race, the stand\'s nearly as strong at 12 o\'clock as '
                    'at 6: kurtosis 14.3 vs 5.4',
        'band 0.5-1.5 kHz': 'the stand\'s inner-race record rings at 1.2-2.8 kHz as well, which '
                            'neither the model nor the fitted path produce (-7.8 dB)',
        'band 2.5-3.5 kHz': 'the stronger impacts, at the block mode (+10.0 dB)'},
    'normal_0_97': {},      # every check within tolerance
}


@pytest.fixture(scope='module')
def results(tmp_path_factory):
    work = tmp_path_factory.mktemp('match')
    return {name: match.match_record(REAL / 'cwru' / f'{name}.mat', work) for name in KNOWN_MISSES}


@pytest.mark.parametrize('record', sorted(KNOWN_MISSES))
def test_twin_within_tolerance_except_the_known_misses(results, record):
    checks = {c['check']: c for c in results[record]['checks']}
    known = KNOWN_MISSES[record]
    assert set(known) <= set(checks), \
        f'known misses {sorted(set(known) - set(checks))} are not checks of {record}'
    missed = {k: c for k, c in checks.items() if not c['pass'] and k not in known}
    assert not missed, f'{record}: twin outside tolerance in ' + '; '.join(
        f"{k}: real {c['real']}, simulated {c['simulated']}, error {c['error']}, tolerance "
        f"{c['tolerance']}"
        for k, c in missed.items())
    now_pass = [k for k in known if checks[k]['pass']]
    assert not now_pass, \
        f'{record}: {now_pass} now within tolerance; take them off KNOWN_MISSES and docs/match.md'


def test_healthy_twin_raises_no_alarm(results):
    r = results['normal_0_97']
    assert r['simulated_diag']['predicted'] == 'healthy'
    assert all(v == 'healthy' for v in r['simulated_diag']['alarms_any_bearing'].values())


@pytest.mark.parametrize('record, fault', [('12k_Drive_End_OR007@6_0_130', 'outer_race'),
                                           ('12k_Drive_End_IR007_0_105', 'inner_race')])
def test_fault_twin_declares_the_fault_on_its_line(results, record, fault):
    r = results[record]
    assert r['real_diag']['predicted'] == fault
    assert r['simulated_diag']['predicted'] == fault
    f_real, f_sim = r['real_diag']['fault_line_hz'], r['simulated_diag']['fault_line_hz']
    assert f_sim == pytest.approx(f_real, rel=match.TOLERANCES['fault_line_rel'])
