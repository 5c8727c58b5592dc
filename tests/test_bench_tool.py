"""tools/bench.py: repeated runs give min/median/max per key with the date; a partial run
keeps the other keys with their dates, marked stale; --only merges only the named keys; a
failing module or an unmeasured key fails the run; tools/measured_table.py writes the
README's table from the reports."""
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
        "    return {'fake_rtf': [3.0, 1.0, 2.0][k % 3], 'fake_note': f'run {k}', 'fake_soak': "
        "k}\n")
    (benches / 'bench_other.py').write_text("def run():\n    return {'other_mb_s': 7.5}\n")
    assert bench.main(['other'], benches, reports) == 0
    first = json.loads((reports / 'bench.json').read_text())
    assert bench.main(['--repeat', '3', '--only', 'fake_rtf,fake_note', 'fake'], benches,
                      reports) == 0
    out = json.loads((reports / 'bench.json').read_text())
    assert out['fake_rtf'] == 2.0                                   # the median of 3, 1, 2
    assert {k: out['_runs']['fake_rtf'][k] for k in ('min', 'median', 'max', 'n')} == \
        {'min': 1.0, 'median': 2.0, 'max': 3.0, 'n': 3}
    assert out['fake_note'] == 'run 2' and out['_runs']['fake_note']['n'] == 3
    assert 'fake_soak' not in out                                   # not in --only
    assert out['other_mb_s'] == 7.5                                 # kept from the first run ...
    # ... dated, stale
    assert out['_runs']['other_mb_s'] == {**first['_runs']['other_mb_s'], 'stale': True}
    md = (reports / 'bench.md').read_text()
    assert f"| `fake_rtf` | 2.0 | 1.0 - 3.0 | 3 | {out['_runs']['fake_rtf']['date_utc']} |" in md
    assert (f"| `other_mb_s` | 7.5 |  | 1 | {first['_runs']['other_mb_s']['date_utc']} **stale** |"
            in md)


def test_keys_not_refreshed_are_marked_stale_and_a_full_run_clears_them(tmp_path):
    benches, reports = tmp_path / 'bench', tmp_path / 'reports'
    benches.mkdir()
    (benches / 'bench_a.py').write_text("def run():\n    return {'a_rtf': 1.5, 'a_gone': 1}\n")
    (benches / 'bench_b.py').write_text("def run():\n    return {'b_mb_s': 7.5}\n")
    assert bench.main([], benches, reports) == 0
    out = json.loads((reports / 'bench.json').read_text())
    assert out['_meta']['stale_keys'] == [] and not out['_meta']['partial']
    assert {'cpu_model', 'cpu_count', 'value', 'date_utc'} <= set(out['_meta']['yardstick'])
    assert bench.main(['a'], benches, reports) == 0                  # a partial run
    out = json.loads((reports / 'bench.json').read_text())
    assert out['_meta']['partial'] and out['_meta']['stale_keys'] == ['b_mb_s']
    assert out['_runs']['b_mb_s']['stale'] and 'stale' not in out['_runs']['a_rtf']
    assert '**stale**' in (reports / 'bench.md').read_text()
    (benches / 'bench_a.py').write_text("def run():\n    return {'a_rtf': 2.5}\n")
    assert bench.main([], benches, reports) == 0                     # full run: all fresh
    out = json.loads((reports / 'bench.json').read_text())
    # no longer measured: dropped
    assert out['_meta']['stale_keys'] == [] and 'a_gone' not in out
    assert out['a_rtf'] == 2.5 and out['b_mb_s'] == 7.5


def test_a_failing_module_or_an_unmeasured_key_fails_the_run_and_leaves_its_keys_stale(tmp_path):
    benches, reports = tmp_path / 'bench', tmp_path / 'reports'
    benches.mkdir()
    (benches / 'bench_a.py').write_text("def run():\n    return {'a_rtf': 1.5}\n")
    (benches / 'bench_b.py').write_text("def run():\n    return {'b_rigs': 3}\n")
    assert bench.main([], benches, reports) == 0
    (benches / 'bench_a.py').write_text("def run():\n    raise RuntimeError('node exited')\n")
    (benches / 'bench_b.py').write_text("def run():\n    return {'b_rigs': 'failed: node "
                                        "exited'}\n")
    assert bench.main([], benches, reports) == 1
    out = json.loads((reports / 'bench.json').read_text())
    assert set(out['_meta']['errors']) == {'bench_a', 'bench_b'}
    assert 'b_rigs' in out['_meta']['errors']['bench_b']              # names the key
    assert out['_meta']['stale_keys'] == ['a_rtf', 'b_rigs']         # old values, marked
    assert out['a_rtf'] == 1.5 and out['b_rigs'] == 3


def test_measured_table_is_generated_between_the_markers_and_shows_stale_rows(tmp_path):
    import measured_table
    benches, reports = tmp_path / 'bench', tmp_path / 'reports'
    benches.mkdir()
    (benches / 'bench_model.py').write_text(
        "def run():\n    return {'sim_multibody_rtf': 12.5, 'sim_multibody_reference_rtf': 3.4}\n")
    (benches / 'bench_rig.py').write_text("def run():\n    return {'rig_stream_rtf': 15.0}\n")
    assert bench.main([], benches, reports) == 0
    assert bench.main(['model'], benches, reports) == 0
    readme = tmp_path / 'README.md'
    readme.write_text(f'# x\n\nbefore\n{measured_table.BEGIN}\nOLD '
                      f'TABLE\n{measured_table.END}\nafter\n')
    assert measured_table.main(
        ['--readme', str(readme), '--reports', str(reports), '--check']) == 1
    assert measured_table.main(['--readme', str(readme), '--reports', str(reports)]) == 0
    text = readme.read_text()
    assert (text.startswith('# x\n\nbefore\n') and text.endswith('after\n')
            and 'OLD TABLE' not in text)
    # the figure and the yardstick
    assert '12.5x real time' in text and '3.4x real time' in text
    row = next(line for line in text.splitlines() if line.startswith('| Rig stream'))
    # not refreshed by the last run
    assert '*(stale,' in row
    assert measured_table.main(
        ['--readme', str(readme), '--reports', str(reports), '--check']) == 0


def test_the_readme_table_is_the_one_generated_from_the_committed_reports():
    import measured_table
    assert measured_table.main(['--check']) == 0, 'run python tools/measured_table.py'
