"""tools/env.sh sources cleanly in a shell with `set -u` (nounset), and leaves it set."""
import os
import subprocess

from rigtest import ROOT


def _bash(*flags, script):
    env = {'HOME': os.environ.get('HOME', '/root'), 'PATH': '/usr/local/bin:/usr/bin:/bin',
           # a fresh login-like shell
           'VENV': os.environ.get('VENV', str(ROOT / '.venv'))}
    return subprocess.run(['bash', *flags, '-c', script], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=60)


def test_env_sh_under_nounset():
    r = _bash('-u', script='. tools/env.sh && echo "root=$BEARING_RIG_ROOT" && case $- in *u*) '
                           'echo nounset;; esac && command -v rig-run && python -c "import '
                           'rclpy, bearing_msgs.msg"')
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert f'root={ROOT}' in lines and 'nounset' in lines
    assert lines[-1] == str(ROOT / 'tools' / 'bin' / 'rig-run')


def test_env_sh_without_nounset_leaves_it_off():
    r = _bash(script='. tools/env.sh && case $- in *u*) echo nounset;; *) echo off;; esac')
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1] == 'off'
