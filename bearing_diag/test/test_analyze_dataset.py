"""The analyze_dataset command: table, confusion matrix, failures listed, exit codes, Dask."""
import csv
import io
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from bearing_diag.analyze_dataset import main

ROOT = Path(__file__).resolve().parents[2]
CWRU = ROOT.parent / 'shared' / 'data' / 'real' / 'cwru'
OR = CWRU / '12k_Drive_End_OR007@6_0_130.mat'
IR = CWRU / '12k_Drive_End_IR007_0_105.mat'


def _run(*args):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main([str(a) for a in args] + ['--no-progress'])
        except SystemExit as exc:           # argparse errors
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def _table(path):
    return [{k: v for k, v in r.items()} for r in csv.DictReader(Path(path).open())]


def test_table_confusion_matrix_and_failures_at_the_end(tmp_path):
    bad = tmp_path / 'broken.mat'
    bad.write_bytes(b'\x00' * 64)
    labels = tmp_path / 'labels.csv'
    labels.write_text(f'file,truth\n{OR.name},outer_race\n{IR.name},inner_race\n')
    code, out, err = _run(OR, bad, IR, '--labels', labels, '-o', tmp_path / 't.csv', '--workers',
                          '2')
    assert code == 1                                         # one input failed
    rows = _table(tmp_path / 't.csv')
    # one row per input and bearing (CWRU: drive-end and fan-end bearing), one for a failed input
    assert [(Path(r['file']).name, r['bearing']) for r in rows] == [
        (OR.name, 'SKF_6205_2RS'), (OR.name, 'SKF_6203_2RS'), (bad.name, ''),
        (IR.name, 'SKF_6205_2RS'), (IR.name, 'SKF_6203_2RS')]
    rows = [r for r in rows if r['bearing'] != 'SKF_6203_2RS']
    assert rows[0]['predicted'] == 'outer_race' and rows[2]['predicted'] == 'inner_race'
    assert rows[1]['error'].startswith(f'{bad}: cannot read as a MATLAB .mat file')
    assert '2 labelled files, 2 correct (100 %)' in out
    assert err.rstrip().splitlines()[-2:] == ['analyze_dataset: 1 input(s) failed:',
                                              f'  {rows[1]["error"]}']


def test_all_good_inputs_exit_0_and_bad_arguments_exit_2(tmp_path):
    code, out, _ = _run(IR, '-o', tmp_path / 't.csv', '--workers', '1')
    assert code == 0 and 'wrote' in out
    assert _run(tmp_path / 'nothing_here')[0] == 2
    code, _, err = _run(IR, '--bearing', 'SKF6205')
    assert code == 2 and "unknown bearing 'SKF6205'" in err
    code, _, err = _run(IR, '--workers', '0')
    assert code == 2


@pytest.mark.slow
def test_dask_cluster_gives_the_local_table(tmp_path):
    """A real Dask cluster (scheduler + one worker process on loopback) started by the test."""
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as cluster:
        code, _, err = _run(OR, IR, '--scheduler', cluster.scheduler_address, '-o',
                            tmp_path / 'dask.csv')
    assert code == 0, err
    code, _, _ = _run(OR, IR, '--workers', '1', '-o', tmp_path / 'local.csv')
    assert code == 0
    assert _table(tmp_path / 'dask.csv') == _table(tmp_path / 'local.csv')


def test_unreachable_scheduler_exits_2_naming_it():
    code, _, err = _run(IR, '--scheduler', 'tcp://127.0.0.1:9', '--scheduler-timeout', '2')
    assert code == 2 and "cannot reach the Dask scheduler 'tcp://127.0.0.1:9'" in err
