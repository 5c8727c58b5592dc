"""A rig on one host, its diagnostics and recorder on another (docs/fleet.md).

Two emulated hosts on this machine: two network namespaces joined by a veth pair
(10.254.0.1/24 on host A, 10.254.0.2/24 on host B: addresses that exist only inside the
namespaces this test makes), each with its own /dev/shm (one mount namespace per host
that all of the host's processes enter, so Fast DDS cannot take shared memory across
hosts and must use UDP over the link). Host A runs speed_profile + simulation (real time,
outer-race spall at 600 rpm); host B runs the diagnostic node, the recorder and a probe
subscriber; the simulation and host B's three start at once, as soon as both ends of the link
run (a participant created before announces only 127.0.0.1, docs/fleet.md). Each case
asserts that BPFO detections arrive on host B and that the bag written on host B holds every
block of both streams (first_sample_index continuous, count = duration / block duration), for:

(a) multicast discovery (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, route 224.0.0.0/4 on the veth);
(b) the Fast DDS discovery server (``rig-discovery-server`` on host A, ``ROS_DISCOVERY_SERVER``
    in every node) with no multicast route at all, so only the server can join the hosts;
(c) multicast discovery over a link with ``tc netem delay 20ms loss 5%`` both ways (reliable
    QoS must repair every lost fragment; every process uses bearing_fleet/config/
    fastdds_lossy_link.xml, MTU-sized UDP messages: with the default 64 kB datagrams most
    blocks never arrive, docs/fleet.md). On a kernel without ``sch_netem`` (this machine's)
    the link is two TAP devices joined by tests/link_emulator.py, which applies the same delay
    and per-frame loss in user space.

Needs root (CI runs as root): a machine where the namespaces cannot be made FAILS with the
reason. The namespaces, their processes and the veth pair are removed in every case.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bearing_common.node import matched_text
from rigtest import ROOT, NodeProcess, ros_env

pytestmark = pytest.mark.integration
HERE = Path(__file__).resolve().parent
DURATION_S = 6.0           # stream time of each case [s]
BLOCK_S = 0.1
N_BLOCKS = int(round(DURATION_S / BLOCK_S))
RATES = {'triaxial': 25600, 'uniaxial': 51200}
ADDR = {'A': '10.254.0.1', 'B': '10.254.0.2'}
DS_PORT = 11811


def _sh(*cmd, check=True):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    if check and r.returncode != 0:
        raise RuntimeError(f'{" ".join(cmd)} failed ({r.returncode}): {r.stderr.strip()}')
    return r


class _Proc:
    def __init__(self, name, cmd, env, log_dir):
        self.log_path = log_dir / f'{name}.log'
        self.proc = subprocess.Popen(cmd, env=env, stdout=open(self.log_path, 'w'),
                                     stderr=subprocess.STDOUT, start_new_session=True)

    def output(self):
        return self.log_path.read_text(errors='replace')

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=5)
        return self.proc.returncode


class Host:
    """A network namespace with its own /dev/shm, held by one process that every node enters."""

    def __init__(self, netns: str, log_dir: Path):
        self.netns = netns
        self.holder = subprocess.Popen(
            ['ip', 'netns', 'exec', netns, 'unshare', '--mount', '--propagation', 'private', 'sh',
             '-c',
             'mount -t tmpfs -o size=512m tmpfs /dev/shm && echo ready && exec sleep 100000'],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
        line = self.holder.stdout.readline().strip()
        if line != 'ready':
            raise RuntimeError(f'could not give host {netns} its own /dev/shm: {line} '
                               f'{self.holder.stdout.read()[:500]}')
        self.log_dir = log_dir
        self.procs = []

    @property
    def prefix(self):
        return ['nsenter', '-t', str(self.holder.pid), '--net', '--mount', '--']

    def node(self, pkg, exe, *args, env=None):
        p = NodeProcess(pkg, exe, list(args), env, self.log_dir, prefix=self.prefix)
        self.procs.append(p)
        return p

    def run(self, name, cmd, env):
        """Any other command inside the host; stopped with SIGINT (then SIGKILL) at teardown."""
        p = _Proc(name, [*self.prefix, *cmd], env, self.log_dir)
        self.procs.append(p)
        return p

    def stop(self):
        for p in reversed(self.procs):
            p.stop()
        if self.holder.poll() is None:
            os.killpg(self.holder.pid, signal.SIGKILL)
            self.holder.wait(timeout=10)


def _kernel_has_netem() -> bool:
    ns = f'brigQ{os.getpid() % 100000}'
    _sh('ip', 'netns', 'add', ns)
    try:
        return _sh('ip', 'netns', 'exec', ns, 'tc', 'qdisc', 'add', 'dev', 'lo', 'root', 'netem',
                   'delay', '1ms', check=False).returncode == 0
    finally:
        _sh('ip', 'netns', 'del', ns, check=False)


def _wait_running(netns: str, dev: str, timeout_s: float = 30.0) -> None:
    """Wait until the kernel reports ``dev`` running (operstate up, or unknown for a TAP device).

    A veth end is reported NO-CARRIER, operstate down, for up to a few seconds after both ends
    were set up. Fast DDS reads the interfaces once, when a participant is created, and skips
    those not running: a participant created in that window announces only 127.0.0.1 (and
    host id 127.1 in its GUID prefix), so the discovery server on the other host sends its
    discovery data into its own loopback and the participant never matches anything, without an
    error (docs/fleet.md, "Known: a participant created before its host's network runs is never
    reached")."""
    deadline = time.monotonic() + timeout_s
    state = ''
    while time.monotonic() < deadline:
        state = _sh('ip', 'netns', 'exec', netns, 'cat', f'/sys/class/net/{dev}/operstate',
                    check=False).stdout.strip()
        if state in ('up', 'unknown'):
            return
        time.sleep(0.02)
    pytest.fail(f'{dev} in {netns} not running {timeout_s:g} s after it was set up (operstate '
                f'{state!r})')


@pytest.fixture
def two_hosts(tmp_path):
    """(host A, host B, link): ``link(multicast, delay_s=0, loss=0)`` joins the hosts; the
    namespaces exist only for the test and are deleted after it, whatever happens."""
    if os.geteuid() != 0:
        pytest.fail('the two-host test needs root to create network namespaces (CI runs as root); '
                    f'this process runs as uid {os.geteuid()}')
    for tool in ('ip', 'unshare', 'nsenter', 'tc'):
        if shutil.which(tool) is None:
            pytest.fail(f'the two-host test needs {tool!r} (iproute2 / util-linux) on PATH')
    tag = f'{os.getpid() % 100000}'
    ns = {'A': f'brigA{tag}', 'B': f'brigB{tag}'}
    dev = {'A': f'vbA{tag}', 'B': f'vbB{tag}'}
    hosts, emulators = [], []
    try:
        for h in 'AB':
            r = _sh('ip', 'netns', 'add', ns[h], check=False)
            if r.returncode != 0:
                pytest.fail(f'cannot create network namespace {ns[h]}: {r.stderr.strip()} (needs '
                            'root and a kernel with network namespaces)')
            _sh('ip', 'netns', 'exec', ns[h], 'ip', 'link', 'set', 'lo', 'up')
        hosts = [Host(ns['A'], tmp_path), Host(ns['B'], tmp_path)]

        def link(multicast: bool, delay_s: float = 0.0, loss: float = 0.0):
            netem = (delay_s or loss) and _kernel_has_netem()
            if (delay_s or loss) and not netem:
                # This kernel has no sch_netem: the same delay and loss by a user-space link of
                # two TAP devices (tests/link_emulator.py) in place of the veth pair.
                emu = subprocess.Popen([sys.executable, str(HERE / 'link_emulator.py'), ns['A'],
                                        dev['A'], ns['B'], dev['B'], str(delay_s), str(loss), '1'],
                                       stdout=open(tmp_path / 'link_emulator.log', 'w'),
                                       stderr=subprocess.STDOUT)
                emulators.append(emu)
                deadline = time.monotonic() + 20
                while 'ready' not in (tmp_path / 'link_emulator.log').read_text():
                    assert emu.poll() is None and time.monotonic() < deadline, \
                        (tmp_path / 'link_emulator.log').read_text()
                    time.sleep(0.05)
            else:
                _sh('ip', 'link', 'add', dev['A'], 'netns', ns['A'], 'type', 'veth', 'peer',
                    'name', dev['B'], 'netns', ns['B'])
            for h in 'AB':
                x = ('ip', 'netns', 'exec', ns[h])
                _sh(*x, 'ip', 'addr', 'add', f'{ADDR[h]}/24', 'dev', dev[h])
                _sh(*x, 'ip', 'link', 'set', dev[h], 'up')
                if multicast:
                    _sh(*x, 'ip', 'route', 'add', '224.0.0.0/4', 'dev', dev[h])
                if netem:
                    _sh(*x, 'tc', 'qdisc', 'add', 'dev', dev[h], 'root', 'netem', 'delay',
                        f'{delay_s * 1e3:g}ms', 'loss', f'{loss * 100:g}%')
            for h in 'AB':
                _wait_running(ns[h], dev[h])
            return 'tc netem' if netem else ('user-space TAP link' if delay_s or loss else 'veth')

        hosts[1].rx_bytes = lambda: int(_sh('ip', 'netns', 'exec', ns['B'], 'cat',
                                            f'/sys/class/net/{dev["B"]}/statistics/rx_bytes').stdout)
        yield hosts[0], hosts[1], link
    finally:
        for h in hosts:
            h.stop()
        for e in emulators:
            e.send_signal(signal.SIGINT)
            try:
                e.wait(timeout=10)
            except subprocess.TimeoutExpired:
                e.kill()
        for h in 'AB':
            r = _sh('ip', 'netns', 'pids', ns[h], check=False)
            for pid in r.stdout.split():
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except (ProcessLookupError, ValueError):
                    pass
            _sh('ip', 'netns', 'del', ns[h], check=False)      # also removes the veth pair
        left = _sh('ip', 'netns', 'list', check=False).stdout
        assert ns['A'] not in left and ns['B'] not in left, f'namespaces left behind: {left}'


def _bag_blocks(bag: Path):
    from rclpy.serialization import deserialize_message

    from bearing_bag.reader import BagReader
    from bearing_msgs.msg import AccelerometerBlock
    out = {sid: [] for sid in RATES}
    for m in BagReader(bag).messages(['/accel/triaxial', '/accel/uniaxial']):
        b = deserialize_message(m.data, AccelerometerBlock)
        out[b.sensor_id].append((b.first_sample_index, b.num_samples, b.sample_rate_hz))
    return out


def _run_case(a: Host, b: Host, tmp_path: Path, env: dict, recorder_env=None, probe_env=None):
    bag = tmp_path / 'bag_host_b'
    # Every process of both hosts at once (the link runs already, see two_hosts): the simulation
    # streams once it has seen the three subscribers; the speed profile, below, once the recorder
    # has matched the simulation on its own side.
    diag = b.node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'diagnostics_period_s:=0.5',
                  env=env)
    rec = b.node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={bag}',
                 '-p', 'topics:=[accel/triaxial, accel/uniaxial, fault_detection]',
                 env={**env, **(recorder_env or {})})
    probe = b.run('probe', [sys.executable, str(HERE / 'fleet_probe.py'), str(N_BLOCKS),
                            os.environ.get('FLEET_PROBE_TIMEOUT', '150')], {**env,
                                                                            **(probe_env or {})})
    sim = a.node('bearing_sim', 'simulation', '--ros-args', '-p', 'condition:=outer_race',
                 '-p', f'duration_s:={DURATION_S}', '-p', 'start_after_subscribers:=3', env=env)
    # The bag must hold every block: the profile (no block before its first state) starts once
    # the recorder has matched the simulation on its side, which can be after the simulation saw
    # the recorder's subscription (a volatile subscription drops what comes before).
    for topic in ('/accel/triaxial', '/accel/uniaxial'):
        assert rec.wait_for_output(matched_text(topic, 1), 150.0), \
            f'--- recorder:\n{rec.output()[-2000:]}\n--- sim:\n{sim.output()[-2000:]}'
    speed = a.node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'preset:=seed_600rpm',
                   env=env)
    def logs():
        # first what the processes are doing (a CI excerpt may keep only the start and the end)
        procs = {'sim': sim.proc, 'speed': speed.proc, 'diag': diag.proc, 'recorder': rec.proc,
                 'probe': probe.proc}
        state = ', '.join(f'{k} ' + ('running' if p.poll() is None else f'exited {p.returncode}')
                          for k, p in procs.items())
        waiting = [ln for ln in sim.output().splitlines() if 'waiting for' in ln][-1:]
        return (f'{state}; sim: {waiting[0] if waiting else "streamed"}\n--- diag (host '
                f'B):\n{diag.output()[-1500:]}\n--- recorder:\n{rec.output()[-1500:]}\n--- '
                f'probe:\n{probe.output()[-1500:]}\n--- speed:\n{speed.output()[-800:]}\n--- sim '
                f'(host A):\n{sim.output()[-2500:]}')
    try:
        rc = probe.proc.wait(timeout=170)      # the probe gives up after 150 s itself
    except subprocess.TimeoutExpired:
        rc = None
    text = probe.output()
    assert rc == 0 and 'PROBE done' in text, logs()
    report = json.loads(text.split('PROBE done ', 1)[1].splitlines()[0])
    assert report['bpfo_detected'] >= 1 and not report['detected_other'], report
    assert rec.stop(signal.SIGINT) == 0, rec.output()
    # the blocks crossed the link: host B's veth received
    # at least their payload, three subscribers'
    # worth (diagnostic, recorder, probe: DDS sends each reader its own copy over UDP)
    payload = N_BLOCKS * sum(rate * BLOCK_S * ch * 4 for rate, ch in zip(RATES.values(), (3, 2)))
    assert b.rx_bytes() >= 3 * payload, (b.rx_bytes(), payload)
    blocks = _bag_blocks(bag)
    for sid, rate in RATES.items():
        n = int(rate * BLOCK_S)
        idx = sorted(i for i, _, _ in blocks[sid])
        assert all(k == n for _, k, _ in blocks[sid]), sid
        # every block, once: 0, n, 2n, ... (N_BLOCKS - 1) n
        assert idx == [k * n for k in range(N_BLOCKS)], \
            (sid, len(idx), sorted(set(range(0, N_BLOCKS * n, n)) - set(idx))[:20], logs())
    return report


def _env(**extra):
    """The test's isolated domain, discovery across the subnet (ros_env() says LOCALHOST)."""
    env = ros_env()
    env.pop('ROS_DISCOVERY_SERVER', None)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
    env.update({k: str(v) for k, v in extra.items()})
    return env


def test_rig_and_consumers_on_two_hosts_with_multicast_discovery(two_hosts, tmp_path):
    a, b, link = two_hosts
    assert link(multicast=True) == 'veth'
    _run_case(a, b, tmp_path, _env())


def test_rig_and_consumers_on_two_hosts_with_the_discovery_server(two_hosts, tmp_path):
    a, b, link = two_hosts
    link(multicast=False)                          # no multicast route: only the server joins them
    server = a.run('discovery_server',
                   [sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-discovery-server'),
                                        '-i', '0', '-l', ADDR['A'], '-p', str(DS_PORT)], ros_env())
    deadline = time.monotonic() + 30
    while 'Server is running' not in server.output():
        assert server.proc.poll() is None and time.monotonic() < deadline, server.output()
        time.sleep(0.1)
    # A discovery-server CLIENT learns only the endpoints that match its own; the recorder finds
    # its topics by looking at the whole graph (as `ros2 topic list` does), so it must be a
    # SUPER_CLIENT (docs/fleet.md). The diagnostic node and the probe are plain CLIENTs.
    _run_case(a, b, tmp_path, _env(ROS_DISCOVERY_SERVER=f'{ADDR["A"]}:{DS_PORT}'),
              recorder_env={'ROS_SUPER_CLIENT': 'TRUE'})


def test_rig_and_consumers_on_two_hosts_over_a_lossy_delayed_link(two_hosts, tmp_path):
    a, b, link = two_hosts
    how = link(multicast=True, delay_s=0.020, loss=0.05)
    print(f'lossy link: {how}')
    # UDP messages no larger than the MTU, so DDS repairs lost fragments, not whole blocks
    profile = ROOT / 'bearing_fleet' / 'config' / 'fastdds_lossy_link.xml'
    _run_case(a, b, tmp_path, _env(FASTRTPS_DEFAULT_PROFILES_FILE=profile))
    if how != 'tc netem':         # the emulator dropped about 5 % of the frames each way
        emu_log = (tmp_path / 'link_emulator.log').read_text()
        for line in (x for x in emu_log.splitlines() if x.startswith('from ')):
            fwd, drop = int(line.split()[3]), int(line.split()[5])
            assert 0.03 < drop / (fwd + drop) < 0.07, emu_log
