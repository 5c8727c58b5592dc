"""Every executable stops cleanly on SIGINT and on SIGTERM at a random moment of its run.

Stress test of the one start/stop path (``bearing_common.node.run_node``): in each round
three real systems run side by side, each on its own ROS domain (the real-time rig with a
diagnostic node, the recorder and a player, the /clock rig with a diagnostic node, a bag
replayed into a diagnostic node and the recorder), and every process is stopped with the
round's signal at its own random moment while it works (publishing blocks, analysing
windows, writing the bag). Each stop must exit 0 with no
traceback. Before run_node took over the signals, rclpy's handler shut the context down
from inside a running callback, and a timer publishing at that moment raised from rcl
(``RuntimeError: Unable to convert call argument '0'``, ``RCLError``): exit 1, a few
percent of the stops.

The seed of the random moments is printed, so a failure can be replayed
(``BEARING_STRESS_SEED=<seed>``). ``BEARING_STRESS_PACKAGES`` maps executables to other
packages, so the same test runs against an older install (e.g.
``recorder:bearing_diag,player:bearing_diag``).
"""
import os
import random
import signal
import subprocess
import time

import pytest

from rigtest import ROOT, another_isolated_domain_id

pytestmark = [pytest.mark.integration, pytest.mark.slow]
ROUNDS = 4                  # 2 with SIGINT, 2 with SIGTERM; 8-12 stops per executable
CWRU_BAG = ROOT / 'bags' / 'cwru_OR007_6_0'

# What each executable logs once it is working (then the random moment starts).
READY = {'speed_profile': 'profile:', 'simulation': 'first shaft_state',
         'diagnostic': 'diagnosing bearing', 'recorder': 'subscribed to', 'player': 'playing'}


#: The package of each executable (docs/architecture.md).
PACKAGE = {'speed_profile': 'bearing_sim', 'simulation': 'bearing_sim',
           'diagnostic': 'bearing_diag', 'recorder': 'bearing_bag', 'player': 'bearing_bag'}


def _package_of(exe: str) -> str:
    """The package of ``exe``; ``BEARING_STRESS_PACKAGES=exe:pkg,...`` overrides it, to run the
    test against an older install where executables lived in other packages."""
    extra = dict(
        kv.split(':') for kv in os.environ.get('BEARING_STRESS_PACKAGES', '').split(',') if kv)
    return extra.get(exe, PACKAGE[exe])


def _systems(tmp_path, k):
    """The three systems: (label, [(exe, args), ...]); each process is stopped."""
    rig = ['-p', 'preset:=seed_600rpm']
    return [
        ('real-time rig', [
            ('speed_profile', ['--ros-args', *rig]),
            ('simulation', ['--ros-args', '-p', 'condition:=outer_race']),
            ('diagnostic', ['--ros-args', '-p', 'bearing:=ER16K']),
            ('recorder', ['--ros-args', '-p', f'output:={tmp_path / f"rig{k}"}',
                          '-p', 'topics:=[accel/triaxial, accel/uniaxial, shaft_state]']),
            # the bag's topics are absolute (a namespace does not move them): its /shaft_state
            # (direct drive, ratio 1) would reach the rig's simulation, which refuses a gearbox
            # mismatch; the accelerometer topic alone is harmless (its own sensor_id)
            ('player', [str(CWRU_BAG), '--ros-args', '-p', 'loop:=true', '-p', 'clock:=false',
                        '-p', 'topics:=[/accel/uniaxial]', '-r', '__ns:=/replay'])]),
        ('/clock rig', [
            ('speed_profile', ['--ros-args', *rig, '-p', 'use_sim_time:=true']),
            ('simulation',
             ['--ros-args', '-p', 'condition:=outer_race', '-p', 'fast_clock:=true']),
            ('diagnostic', ['--ros-args', '-p', 'bearing:=ER16K', '-p', 'use_sim_time:=true'])]),
        ('bag replay', [
            ('player', [str(CWRU_BAG), '--ros-args', '-p', 'loop:=true']),
            ('diagnostic',
             ['--ros-args', '-p', 'use_sim_time:=true', '-p', 'bearing:=SKF_6205_2RS',
                            '-p', 'channels:=[drive_end]']),
            ('recorder', ['--ros-args', '-p', f'output:={tmp_path / f"replay{k}"}',
                          '-p', 'topics:=[accel/uniaxial]'])]),
    ]


def test_every_executable_stops_cleanly_at_random_moments(start_node, tmp_path):
    seed = int(os.environ.get('BEARING_STRESS_SEED', random.randrange(1 << 30)))
    rnd = random.Random(seed)
    print(f'BEARING_STRESS_SEED={seed}')
    pkgs = {exe: _package_of(exe) for exe in READY}
    domains = [int(os.environ['ROS_DOMAIN_ID']), another_isolated_domain_id(),
               another_isolated_domain_id()]
    failures, stops = [], {}
    for k in range(ROUNDS):
        sig = signal.SIGINT if k % 2 == 0 else signal.SIGTERM
        started = [(label, exe, start_node(pkgs[exe], exe, *args, env={'ROS_DOMAIN_ID': dom}))
                   for (label, procs), dom in zip(_systems(tmp_path, k), domains) for exe,
                   args in procs]
        for _, exe, p in started:
            # Generous bound: a loaded machine may take long to import and JIT; a node that
            # never gets there is stopped anyway and its exit is checked the same way.
            p.wait_for_output(READY[exe], 90.0)
        # Each process gets its own random moment within the next 2 s, while the others run.
        t0 = time.monotonic()
        for at, (_, _, p) in sorted(((rnd.uniform(0.0, 2.0), s) for s in started),
                                    key=lambda x: x[0]):
            time.sleep(max(0.0, t0 + at - time.monotonic()))
            if p.alive():
                p.proc.send_signal(sig)
        for label, exe, p in started:
            try:
                code = p.proc.wait(timeout=20.0)
            except subprocess.TimeoutExpired:     # did not stop: kill, and count it as a failure
                code = p.kill_with_stacks()       # (its log then says where it hung)
            out = p.output()
            stops[exe] = stops.get(exe, 0) + 1
            if code != 0 or 'Traceback' in out:
                failures.append(
                    f'{label}, round {k}, {exe} on {sig.name}: exit {code}\n' + out[-6000:])
    print('stops per executable:', stops, 'failures:', len(failures))
    assert not failures, f'{len(failures)} unclean stops (seed {seed}):\n' + '\n\n'.join(failures)
    assert min(stops.values()) >= 2 * ROUNDS


def test_sigusr1_writes_every_threads_stack_and_the_node_goes_on(start_node):
    """What the stress test does with a node that does not stop: SIGUSR1 has it write where
    each of its threads is (Python's faulthandler) into its log, and it keeps working; a later
    SIGTERM still stops it cleanly."""
    p = start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'preset:=seed_600rpm',
                   '-p', 'wait_for_subscribers:=0')
    assert p.wait_for_output(READY['speed_profile'], 90.0), p.output()
    p.proc.send_signal(signal.SIGUSR1)
    assert p.wait_for_output('(most recent call first)', 20.0), p.output()
    time.sleep(1.0)
    out = p.output()
    assert p.alive(), out
    # The main thread is in run_node's spin loop, in this package's node module.
    assert 'bearing_common/node.py' in out and 'run_node' in out, out
    assert p.stop(signal.SIGTERM, timeout=20.0) == 0, p.output()
    assert 'Traceback' not in p.output()
