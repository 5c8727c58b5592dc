"""tools/bench.py: repeated runs give min/median/max per key with the date; a partial run
keeps the other keys (and their dates); --only merges only the named keys."""
import json
import sys

from rigtest import ROOT

sys.path.insert(0, str(ROOT / 'tools'))
import bench  # noqa: E402


def test_repeat_records_the_range_and_a_partial_run_keeps_the_rest(tmp_path):
    benches, reports = tmp_path / 'bench', tmp_path / 'reports'
    benches.mkdir()
    counter = tmp_path / 'calls'
    # A module whose speed is 3, 1, 2 on its three runs (a file counts the calls).
    (benches / 'bench_fake.py').write_text(
        'from pathlib import Path\n'
        f'C = Path({str(counter)!r})\n'
        'def run():\n'
        '    k = int(C.read_text()) if C.exists() else 0\n'
        '    C.write_text(str(k + 1))\n'
        "    return {'fake_rtf': [3.0, 1.0, 2.0][k % 3], 'fake_note': f'run {k}', 'fake_soak': k}\n")
    (benches / 'bench_other.py').write_text("def run():\n    return {'other_mb_s': 7.5}\n")
    assert bench.main(['other'], benches, reports) == 0
    first = json.loads((reports / 'bench.json').read_text())
    assert bench.main(['--repeat', '3', '--only', 'fake_rtf,fake_note', 'fake'], benches, reports) == 0
    out = json.loads((reports / 'bench.json').read_text())
    assert out['fake_rtf'] == 2.0                                   # the median of 3, 1, 2
    assert {k: out['_runs']['fake_rtf'][k] for k in ('min', 'median', 'max', 'n')} == \
        {'min': 1.0, 'median': 2.0, 'max': 3.0, 'n': 3}
    assert out['fake_note'] == 'run 2' and out['_runs']['fake_note']['n'] == 3
    assert 'fake_soak' not in out                                   # not in --only
    assert out['other_mb_s'] == 7.5                                 # kept from the first run ...
    assert out['_runs']['other_mb_s'] == first['_runs']['other_mb_s']   # ... with its date
    md = (reports / 'bench.md').read_text()
    assert f"| `fake_rtf` | 2.0 | 1.0 - 3.0 | 3 | {out['_runs']['fake_rtf']['date_utc']} |" in md
