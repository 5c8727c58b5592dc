"""The match of the real CWRU records with their simulated twins (`make bench`; keys merged into
reports/bench.json). Runs what `make match` runs (tools/match.py: every ``.mat`` record in
``../shared/data/real/cwru``, rig ``cwru_stand``, seed 0) and writes reports/match.md/.json too.

- ``match_records_within_tolerance``: records whose twin is within every tolerance (docs/match.md);
- ``match_records``: records compared;
- ``match_checks_passed`` / ``match_checks``: the single comparisons (verdict, fault line, RMS,
  kurtosis, crest factor, SES lines, band powers) within tolerance / made.

Run alone: ``python tools/bench.py match``.
"""
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
import match  # noqa: E402


def run() -> dict:
    reports = ROOT / 'reports'
    if match.main(['--reports', str(reports)]) != 0:
        raise RuntimeError('tools/match.py failed')
    doc = json.loads((reports / 'match.json').read_text())
    checks = [c for r in doc['results'] for c in r['checks']]
    return {'match_records_within_tolerance': doc['records_within_tolerance'],
            'match_records': doc['records'],
            'match_checks_passed': sum(c['pass'] for c in checks), 'match_checks': len(checks)}
