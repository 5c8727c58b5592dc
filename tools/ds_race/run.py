#!/usr/bin/env python3
"""Reproducer: do participants that start at the same instant all match through a discovery server?

    . tools/env.sh && python tools/ds_race/run.py --runs 20 [options]      # as root

Per run: two emulated hosts (network namespaces joined by a veth pair, no multicast route,
each with its own /dev/shm, as tests/test_fleet_hosts.py makes them), the discovery server
(``rig-discovery-server``) on host A, and the graph of the two-host test in plain rclpy
participants (tools/ds_race/participant.py):

    host A  sim    pub accel/triaxial, accel/uniaxial                (CLIENT)
    host B  diag   sub accel/*, pub fault_detection                  (--roles, default CLIENT)
            rec    sub accel/*, fault_detection                      (default SUPER_CLIENT)
            probe  sub accel/*, fault_detection                      (default SUPER_CLIENT)

``--order``: ``b-then-a`` (host B's three started in the same few ms, then sim once they are
up: the test's original order), ``all`` (all four at once), ``serial`` (one at a time, each
after the previous printed READY). A run passes when every endpoint has matched all of its
peers within ``--timeout`` s (the rmw's matched events, both sides). A failing run prints the
missing matches, ``ss -uapn`` and the UDP counters of both hosts. Prints one line per run (with
the state of the link when the participants started) and a summary with the load average.

``--wait-link`` starts nothing before both veth ends are running; ``--strace-server`` records
what the server sent and received (decode with tools/ds_race/locators.py). Not part of
``make test`` (each run takes 2-20 s); docs/fleet.md has the numbers and the cause: a participant
created while its host's veth still reports NO-CARRIER announces only 127.0.0.1.
"""
import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
ADDR = {'A': '10.254.0.1', 'B': '10.254.0.2'}
PORT = 11811
TOPICS = ['accel/triaxial', 'accel/uniaxial']
GRAPH = {   # name: (host, pubs {topic: expected subscribers}, subs)
    'sim': ('A', {t: 3 for t in TOPICS}, []),
    'diag': ('B', {'fault_detection': 2}, TOPICS),
    'rec': ('B', {}, TOPICS + ['fault_detection']),
    'probe': ('B', {}, TOPICS + ['fault_detection']),
}
UDP_ONLY = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors><transport_descriptor><transport_id>udp</transport_id><type>UDPv4</type>
  </transport_descriptor></transport_descriptors>
  <participant profile_name="p" is_default_profile="true"><rtps>
    <userTransports><transport_id>udp</transport_id></userTransports>
    <useBuiltinTransports>false</useBuiltinTransports></rtps></participant>
</profiles>
"""


def sh(*cmd, check=True):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    if check and r.returncode != 0:
        raise RuntimeError(f'{" ".join(cmd)}: {r.stderr.strip()}')
    return r


class Host:
    def __init__(self, ns):
        self.ns = ns
        self.holder = subprocess.Popen(
            ['ip', 'netns', 'exec', ns, 'unshare', '--mount', '--propagation', 'private', 'sh',
             '-c',
             'mount -t tmpfs -o size=512m tmpfs /dev/shm && echo ready && exec sleep 100000'],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
        assert self.holder.stdout.readline().strip() == 'ready'
        self.prefix = ['nsenter', '-t', str(self.holder.pid), '--net', '--mount', '--']
        self.procs = []

    def start(self, name, cmd, env, log_dir):
        log = open(log_dir / f'{name}.log', 'w')
        p = subprocess.Popen([*self.prefix, *cmd], env=env, stdout=log, stderr=subprocess.STDOUT,
                             start_new_session=True)
        p.log_path = log_dir / f'{name}.log'
        self.procs.append(p)
        return p

    def stop_procs(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in self.procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        self.procs = []

    def close(self):
        self.stop_procs()
        os.killpg(self.holder.pid, signal.SIGKILL)
        self.holder.wait()


def make_hosts(tag):
    ns = {h: f'dsr{h}{tag}' for h in 'AB'}
    dev = {h: f'vdr{h}{tag}' for h in 'AB'}
    for h in 'AB':
        sh('ip', 'netns', 'add', ns[h])
        sh('ip', 'netns', 'exec', ns[h], 'ip', 'link', 'set', 'lo', 'up')
    sh('ip', 'link', 'add', dev['A'], 'netns', ns['A'], 'type', 'veth', 'peer', 'name', dev['B'],
       'netns', ns['B'])
    for h in 'AB':
        sh('ip', 'netns', 'exec', ns[h], 'ip', 'addr', 'add', f'{ADDR[h]}/24', 'dev', dev[h])
        sh('ip', 'netns', 'exec', ns[h], 'ip', 'link', 'set', dev[h], 'up')
    return ns, {h: Host(ns[h]) for h in 'AB'}


def link_down(ns):
    """The veth ends that the kernel does not report running yet (operstate not 'up')."""
    out = []
    for h in 'AB':
        state = sh('ip', 'netns', 'exec', ns[h], 'cat',
                   f'/sys/class/net/vdr{h}{ns[h][4:]}/operstate', check=False).stdout.strip()
        if state != 'up':
            out.append(f'{h}:{state}')
    return out


def drop_hosts(ns, hosts):
    for h in hosts.values():
        h.close()
    for n in ns.values():
        for pid in sh('ip', 'netns', 'pids', n, check=False).stdout.split():
            try:
                os.kill(int(pid), signal.SIGKILL)
            except (ProcessLookupError, ValueError):
                pass
        sh('ip', 'netns', 'del', n, check=False)


def expected():
    """{(participant, 'pub'|'sub', topic): count} of a complete discovery."""
    out = {}
    for name, (_, pubs, subs) in GRAPH.items():
        out.update({(name, 'pub', t): n for t, n in pubs.items()})
        out.update({(name, 'sub', t): 1 for t in subs})
    return out


def matched(log_path):
    got = {}
    for line in Path(log_path).read_text(errors='replace').splitlines():
        if line.startswith('MATCH '):
            _, kind, topic, n = line.split()
            got[(kind, topic)] = int(n)
    return got


def one_run(args, hosts, env_of, log_dir):
    wrap = (['strace', '-f', '-qq', '-s', '2048', '-xx', '-e',
             'trace=sendto,sendmsg,recvfrom,recvmsg,bind',
             '-o', str(log_dir / 'server.strace')] if args.strace_server else [])
    server = hosts['A'].start('server', [*wrap, sys.executable, str(
        ROOT / 'tools' / 'bin' / 'rig-discovery-server'),
                                         '-i', '0', '-l', ADDR['A'], '-p',
                                         str(PORT)], env_of('server'), log_dir)
    t0 = time.monotonic()
    while 'Server is running' not in server.log_path.read_text():
        assert server.poll() is None and time.monotonic() - t0 < 30, server.log_path.read_text()
        time.sleep(0.05)
    procs = {}

    def start(name):
        host, pubs, subs = GRAPH[name]
        cmd = [sys.executable, str(HERE / 'participant.py'), name]
        for t in pubs:
            cmd += ['--pub', t]
        for t in subs:
            cmd += ['--sub', t]
        procs[name] = hosts[host].start(name, cmd, env_of(name), log_dir)

    def wait_ready(names):
        end = time.monotonic() + 60
        while not all('READY' in procs[n].log_path.read_text() for n in names):
            assert time.monotonic() < end, 'participants not READY in 60 s'
            time.sleep(0.05)
    b = [n for n in GRAPH if GRAPH[n][0] == 'B']
    (log_dir / 'links.txt').write_text(''.join(
        sh('ip', 'netns', 'exec', hosts[h].ns, 'ip', '-o', 'link', 'show', check=False).stdout
        for h in 'AB'))
    if args.order == 'all':
        for n in GRAPH:
            start(n)
    elif args.order == 'b-then-a':
        for n in b:
            start(n)
        wait_ready(b)
        start('sim')
    else:
        for n in b + ['sim']:
            start(n)
            wait_ready([n])
    want = expected()
    end = time.monotonic() + args.timeout
    missing = want
    while time.monotonic() < end:
        got = {n: matched(p.log_path) for n, p in procs.items()}
        missing = {k: v for k, v in want.items() if got[k[0]].get(k[1:], 0) < v}
        if not missing:
            break
        time.sleep(0.2)
    elapsed = time.monotonic() - t0
    ss = None
    if missing:
        ss = {h: sh('ip', 'netns', 'exec', hosts[h].ns, 'ss', '-uapn', check=False).stdout
              + ''.join(ln + '\n'
                        for ln in sh('ip', 'netns', 'exec', hosts[h].ns, 'cat', '/proc/net/snmp',
                                     check=False).stdout.splitlines()
                        if ln.startswith('Udp:'))
              for h in 'AB'}
    for h in hosts.values():
        h.stop_procs()
    return missing, elapsed, ss, {n: matched(p.log_path) for n, p in procs.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--runs', type=int, default=20)
    ap.add_argument('--timeout', type=float, default=20.0)
    ap.add_argument('--order', choices=['b-then-a', 'all', 'serial'], default='b-then-a')
    ap.add_argument('--roles', default='diag=C,rec=S,probe=S',
                    help='C (CLIENT) or S (SUPER_CLIENT) per participant; sim is always C')
    ap.add_argument('--shm', choices=['on', 'off'], default='on',
                    help='off: a UDP-only profile in every process')
    ap.add_argument(
        '--profile',
        help='FASTRTPS_DEFAULT_PROFILES_FILE of every participant (default: the env\'s)')
    ap.add_argument('--server-profile', action='store_true',
                    help='the server gets the same profile too')
    ap.add_argument('--reuse-hosts', action='store_true',
                    help='one pair of hosts for all runs (shm left over)')
    ap.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', '0') or 0))
    ap.add_argument('--logs', default=None)
    ap.add_argument('--wait-link', action='store_true',
                    help='start nothing before both veth ends are running (operstate up)')
    ap.add_argument('--settle', type=float, default=0.0,
                    help='wait this long after making the hosts [s]')
    ap.add_argument('--strace-server', action='store_true',
                    help='strace the server (server.strace in the run logs)')
    args = ap.parse_args()
    if os.geteuid() != 0:
        sys.exit('ds_race: needs root (network namespaces)')
    roles = dict(kv.split('=') for kv in args.roles.split(','))
    log_root = Path(args.logs or tempfile.mkdtemp(prefix='ds_race_'))
    log_root.mkdir(parents=True, exist_ok=True)
    udp = log_root / 'udp_only.xml'
    udp.write_text(UDP_ONLY)
    profile = str(udp) if args.shm == 'off' else (
        args.profile or os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', ''))

    def env_of(name):
        env = dict(os.environ)
        env['ROS_DOMAIN_ID'] = str(args.domain)
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
        env['PYTHONUNBUFFERED'] = '1'
        env.pop('ROS_SUPER_CLIENT', None)
        if profile:
            env['FASTRTPS_DEFAULT_PROFILES_FILE'] = profile
        else:
            env.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
        if name == 'server':
            if not args.server_profile:
                env.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
            env.pop('ROS_DISCOVERY_SERVER', None)
            return env
        env['ROS_DISCOVERY_SERVER'] = f'{ADDR["A"]}:{PORT}'
        if roles.get(name) == 'S':
            env['ROS_SUPER_CLIENT'] = 'TRUE'
        return env
    print(f'ds_race: order={args.order} roles={args.roles} shm={args.shm} '
          f'profile={profile or "(none)"} domain={args.domain} reuse_hosts={args.reuse_hosts} '
          f'logs={log_root}', flush=True)
    fails = 0
    tag = str(os.getpid() % 10000)
    ns, hosts = (make_hosts(tag) if args.reuse_hosts else (None, None))
    t_start = time.monotonic()
    try:
        for i in range(args.runs):
            if not args.reuse_hosts:
                ns, hosts = make_hosts(tag)
            t_link = time.monotonic()
            while args.wait_link and link_down(ns) and time.monotonic() - t_link < 30:
                time.sleep(0.02)
            waited = time.monotonic() - t_link
            down = link_down(ns)
            time.sleep(args.settle)
            log_dir = log_root / f'run{i:02d}'
            log_dir.mkdir()
            try:
                missing, elapsed, ss, got = one_run(args, hosts, env_of, log_dir)
            finally:
                if not args.reuse_hosts:
                    drop_hosts(ns, hosts)
            load = os.getloadavg()[0]
            if missing:
                fails += 1
                print(f'run {i:2d}: FAIL after {elapsed:.1f} s (load {load:.1f}); missing '
                      + ', '.join(f'{n} {k} {t} ({got[n].get((k, t), 0)}/{v})' for (n, k, t),
                                  v in missing.items()),
                      flush=True)
                for h in 'AB':
                    print(f'  ss -uapn host {h}:\n' + ''.join(
                        f'    {ln}\n' for ln in ss[h].splitlines()), flush=True)
            else:
                print(f'run {i:2d}: ok in {elapsed:.1f} s (load {load:.1f})', flush=True)
            print(f'        link at start: {", ".join(down) or "up"}'
                  + (f' (waited {waited:.2f} s)' if args.wait_link else ''), flush=True)
    finally:
        if args.reuse_hosts:
            drop_hosts(ns, hosts)
    print(f'ds_race: {fails} of {args.runs} runs failed ({time.monotonic() - t_start:.0f} s; '
          f'load avg {" ".join(f"{x:.1f}" for x in os.getloadavg())})', flush=True)
    if not args.logs:
        shutil.rmtree(log_root, ignore_errors=True) if not fails else None
    return 1 if fails else 0


if __name__ == '__main__':
    sys.exit(main())
