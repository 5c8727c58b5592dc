"""Bad parameters and arguments, from outside: every executable refuses them at start with
one line naming the problem and the fix, exit code 2, no traceback.

Each case is a real process started as a user would (``rig-run PKG EXE ARGS``); the cases
run a few at a time, since each process spends its first seconds importing.
"""
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

from rigtest import ROOT, ros_env

pytestmark = pytest.mark.integration
BAG = str(ROOT / 'bags' / 'cwru_OR007_6_0')
# diagnostics-only entries
DATASETS_YAML = ROOT / 'bearing_common' / 'bearing_common' / 'datasets.yaml'
NODES = {   # executable -> (package, positional arguments,
            # a declared parameter, a misspelling of it)
    'speed_profile': ('bearing_sim', [], 'preset', 'presett'),
    'simulation': ('bearing_sim', [], 'condition', 'conditon'),
    'diagnostic': ('bearing_diag', [], 'bearing', 'bearng'),
    'recorder': ('bearing_bag', [], 'output', 'outptu'),
    'player': ('bearing_bag', [BAG], 'rate', 'rtae'),
}
ARRAYS = {'diagnostic': 'accel_topics', 'recorder': 'topics', 'player': 'topics'}


def _cases(tmp):
    """(id, argv after rig-run, expected exit code, texts the output must hold)."""
    out = []
    for exe, (pkg, pos, param, typo) in NODES.items():
        out += [
            (f'{exe}-no-assignment', [pkg, exe, *pos, '--ros-args', '-p', f'{param}=x'], 2,
             ['invalid command-line arguments', 'name:=value']),
            (f'{exe}-missing-params-file', [pkg, exe, *pos, '--ros-args', '--params-file',
                                            '/nonexistent.yaml'], 2,
             ['invalid command-line arguments', '--params-file <existing file>']),
            (f'{exe}-misspelt-parameter', [pkg, exe, *pos, '--ros-args', '-p', f'{typo}:=1.0'], 2,
             [f"unknown parameter(s): '{typo}' (did you mean '{param}'?)"]),
            (f'{exe}-misspelt-ros-args', [pkg, exe, *pos, '--ros-arg', '-p', f'{param}:=1.0'], 2,
             ["unknown option --ros-arg (did you mean '--ros-args'?)"]),
        ]
    for exe, param in ARRAYS.items():
        pkg, pos = NODES[exe][:2]
        out.append((f'{exe}-empty-list', [pkg, exe, *pos, '--ros-args', '-p', f'{param}:=[]'], 2,
                    [f"parameter '{param}' has no value: an empty list ([]) has no type"]))
    full = tmp / 'full'
    full.mkdir()
    (full / 'x').write_text('')
    notbag = tmp / 'notbag'
    notbag.mkdir()
    junk = tmp / 'junk.mcap'
    junk.write_bytes(b'not an mcap file at all')
    out += [
        ('recorder-range', ['bearing_bag', 'recorder', '--ros-args', '-p', 'chunk_size_kb:=1'], 2,
         ["parameter 'chunk_size_kb'"]),
        ('recorder-output-exists',
         ['bearing_bag', 'recorder', '--ros-args', '-p', f'output:={full}'], 2,
         [f"parameter 'output': {full}: exists and is not an empty folder"]),
        ('player-range', ['bearing_bag', 'player', BAG, '--ros-args', '-p', 'rate:=5000.0'], 2,
         ["parameter 'rate' = 5000.0 is not valid (allowed: 0.1 .. 1000.0)"]),
        ('player-int-for-double', ['bearing_bag', 'player', BAG, '--ros-args', '-p', 'rate:=2'], 2,
         ["parameter 'rate' = '2' is of type integer; it must be double (write 2.0)"]),
        ('player-no-such-bag', ['bearing_bag', 'player', str(tmp / 'nope')], 2,
         [f"parameter 'bag': {tmp / 'nope'}: no such bag folder or file"]),
        ('player-two-bags', ['bearing_bag', 'player', BAG, BAG], 2, ['unexpected argument(s)']),
        ('player-unknown-topic',
         ['bearing_bag', 'player', BAG, '--ros-args', '-p', 'topics:=[nope]'], 2,
         ["parameter 'topics': no topic /nope in"]),
        ('player-not-a-bag', ['bearing_bag', 'player', str(junk)], 1, ['not an MCAP file']),
        ('bag_repair-no-such-path', ['bearing_bag', 'bag_repair', str(tmp / 'nope')], 2,
         ['no such bag folder or file']),
        ('bag_repair-no-mcap', ['bearing_bag', 'bag_repair', str(notbag)], 2, ['no .mcap files']),
        ('bag_repair-bad-option', ['bearing_bag', 'bag_repair', '--bogus', str(notbag)], 2,
         ['unrecognized arguments: --bogus']),
        ('bag_repair-not-mcap', ['bearing_bag', 'bag_repair', str(junk)], 1, ['not an MCAP file']),
        ('bag_convert-no-such-file', ['bearing_bag', 'bag_convert', str(tmp / 'x.mat')], 2,
         ['no such file']),
        ('bag_convert-output-exists', ['bearing_bag', 'bag_convert', str(junk), '-o', str(full)],
         2, ['exists and is not an empty folder']),
        ('simulation-diagnostics-only-entry',
         ['bearing_sim', 'simulation', '--ros-args', '-p', 'bearing:=SKF_6203_2RS',
                                               '-p', f'catalog_file:={DATASETS_YAML}'], 2,
         ["bearing 'SKF_6203_2RS'",
          'diagnostics-only entry: the physics model also needs inner_groove_radius_m']),
        ('simulation-no-such-catalog', ['bearing_sim', 'simulation', '--ros-args', '-p',
                                        f'catalog_file:={tmp / "nope.yaml"}'], 2,
         [f"parameter 'bearing' / 'catalog_file': catalog {tmp / 'nope.yaml'}: cannot read it"]),
        ('bag_convert-block-duration',
         ['bearing_bag', 'bag_convert', str(junk), '--block-duration', '0'], 2,
         ['--block-duration 0.0 s is out of range']),
    ]
    return out


@pytest.fixture(scope='module')
def results(tmp_path_factory):
    """Run every case (4 at a time); id -> (case, exit code, output, BEARING_RIG_ROOT)."""
    tmp = tmp_path_factory.mktemp('errors')
    cases = _cases(tmp)

    def run(case):
        argv = [sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'), *case[1]]
        root = tmp / 'root' / case[0]          # the recorder's default bags/ folder goes here
        root.mkdir(parents=True)
        try:
            r = subprocess.run(argv, env=ros_env({'BEARING_RIG_ROOT': root}), capture_output=True,
                               text=True, timeout=300)
            return case, r.returncode, r.stdout + r.stderr, root
        except subprocess.TimeoutExpired as exc:
            return case, None, f'did not exit within 300 s: {exc.stdout} {exc.stderr}', root
    with ThreadPoolExecutor(4) as pool:
        return {c[0]: r for c, r in zip(cases, pool.map(run, cases))}


def _ids():
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as d:
        return [c[0] for c in _cases(Path(d))]


@pytest.mark.parametrize('case_id', _ids())
def test_bad_argument_is_refused_with_one_clear_line(results, case_id):
    (_, argv, code, texts), rc, out, root = results[case_id]
    assert rc == code, f'{" ".join(argv)}: exit {rc}, expected {code}\n{out}'
    assert 'Traceback' not in out, out
    for t in texts:
        lines = [ln for ln in out.splitlines() if t in ln]
        assert len(lines) == 1, f'{t!r} should be in exactly one line of:\n{out}'
    if argv[1] == 'recorder':                  # a refused recorder leaves no bag behind
        assert not (root / 'bags').exists(), list((root / 'bags').iterdir())
