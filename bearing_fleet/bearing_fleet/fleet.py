"""fleet: start, watch and stop every node of every rig of a fleet file.

Usage::

    fleet FLEET_FILE [--duration S] [--log-dir DIR] [--check]

``FLEET_FILE`` is a path or the name of a bundled fleet file (``two_rigs`` =
``share/bearing_fleet/config/two_rigs.yaml``). The file format is in
:mod:`bearing_fleet.fleet_file` and docs/fleet.md.

- Every node of every rig is its own process, found as ``ros2 run`` finds it (ament index,
  then ``<prefix>/lib/<pkg>/<exe>``) and started with ``--ros-args -r __ns:=/<rig>
  --params-file <log dir>/<rig>.params.yaml``; its output goes to ``<log dir>/<rig>.<node>.log``.
- Watching: a node that exits is reported at once with its exit code and the last lines of its
  log. ``on_failure: keep_running`` (the default) keeps every other node running -- one broken
  rig must not stop a plant's others -- and the fleet stops when no node is left;
  ``on_failure: stop_fleet`` stops the whole fleet at the first failure.
- Every ``status_period_s`` the launcher prints one line per rig: its nodes (up / exited) and its
  health from ``/diagnostics`` (aggregated as ``fleet_monitor`` does, :mod:`bearing_fleet.health`).
- With ``ROS_DISCOVERY_SERVER`` set, recorders run as super clients; when a server is on another
  host, nothing starts before a network interface other than loopback runs (a participant
  created before announces only 127.0.0.1 and the server never reaches it; docs/fleet.md).
- Stopping (Ctrl-C, SIGTERM, ``--duration`` elapsed or all nodes gone): SIGINT to every rig node,
  then to the recorders once the producers are down (so the bags get everything that was
  sent), SIGKILL to whatever still runs after ``stop_timeout_s``. A second Ctrl-C kills at once.

Exit code: 0 when every node ran and stopped cleanly, 1 when any node failed (exited on its own
with a non-zero code, or needed SIGKILL), 2 for a bad fleet file or command line.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from collections import deque
from pathlib import Path
from typing import Dict, List, Optional

from bearing_fleet.errors import FleetFileError
from bearing_fleet.fleet_file import Fleet, NodeSpec, load_fleet, resolve_fleet_file
from bearing_fleet.health import StatusStore, format_table, summarize

TAIL_LINES = 15
POLL_S = 0.1
#: A node held back by ``NodeSpec.start_after`` starts after this long anyway [s], saying so.
START_AFTER_TIMEOUT_S = 120.0
#: With a discovery server on another host, how long the launcher waits for a running network
#: interface before it gives up [s] (docs/fleet.md, "Known: a participant created before its
#: host's network runs is never reached").
NETWORK_WAIT_S = 60.0


def discovery_server_addresses(value: str) -> List[str]:
    """The IP addresses (or host names) in a ``ROS_DISCOVERY_SERVER`` value.

    ``'10.0.0.5:11811;;10.0.0.6'`` -> ``['10.0.0.5', '10.0.0.6']`` (``;`` separates the
    servers, an empty entry keeps a server id free, the port is optional; IPv6 as ``[::1]:11811``).
    """
    out = []
    for entry in value.split(';'):
        entry = entry.strip()
        if entry:
            if entry.startswith('['):                               # [IPv6]:PORT
                out.append(entry[1:entry.find(']')])
            else:
                out.append(entry.rsplit(':', 1)[0] if entry.count(':') == 1 else entry)
    return out


def is_loopback(address: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``."""
    return address.startswith('127.') or address in ('::1', 'localhost')


def has_ipv4_address(interface: str) -> bool:
    """True when ``interface`` has an IPv4 address (``SIOCGIFADDR``)."""
    import fcntl
    import socket
    import struct
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            fcntl.ioctl(sock.fileno(), 0x8915, struct.pack('256s', interface.encode()[:15]))
        except OSError:
            return False
    return True


def running_interfaces(sys_class_net: str = '/sys/class/net',
                       has_ipv4=has_ipv4_address) -> List[str]:
    """Network interfaces other than loopback that the kernel reports running (operstate up,
    or unknown as for TAP devices) and that have an IPv4 address: the ones a Fast DDS
    participant created now would announce. It reads the interfaces once, at creation, and
    announces only 127.0.0.1 when there is none, which no remote discovery server can reach."""
    out = []
    for name in sorted(os.listdir(sys_class_net)) if os.path.isdir(sys_class_net) else []:
        try:
            state = Path(sys_class_net, name, 'operstate').read_text().strip()
            flags = int(Path(sys_class_net, name, 'flags').read_text(), 16)
        except (OSError, ValueError):
            continue
        # 0x8: IFF_LOOPBACK
        if not flags & 0x8 and state in ('up', 'unknown') and has_ipv4(name):
            out.append(name)
    return out


def find_executable(package: str, executable: str) -> str:
    """``<prefix>/lib/<package>/<executable>`` of the package's ament index prefix (as ``ros2
    run``)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise FleetFileError(f'package {package!r} is not in the ament index '
                             '(AMENT_PREFIX_PATH); build the workspace (make build) and source '
                             'it (. tools/env.sh)') from None
    path = os.path.join(prefix, 'lib', package, executable)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise FleetFileError(f'no executable {executable!r} in package {package!r} ({path})')
    return path


def _read(path: Path) -> str:
    try:
        return path.read_text(errors='replace')
    except OSError:
        return ''


def tail(path: Path, n: int = TAIL_LINES) -> str:
    try:
        with open(path, 'rb') as f:
            return ''.join(line.decode(errors='replace') for line in deque(f, maxlen=n))
    except OSError:
        return ''


class Child:
    """One node process of the fleet."""

    def __init__(self, spec: NodeSpec, cmd: List[str], env: dict, log_path: Path):
        self.spec = spec
        self.log_path = log_path
        self.cmd = cmd
        self._log = open(log_path, 'wb')
        self.proc = subprocess.Popen(cmd, env=env, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
        self.signalled = False     # we asked it to stop
        self.killed = False        # we had to SIGKILL it
        self.reported = False

    @property
    def label(self) -> str:
        return self.spec.fqn

    def poll(self) -> Optional[int]:
        return self.proc.poll()

    def interrupt(self) -> None:
        if self.proc.poll() is None:
            self.signalled = True
            try:
                self.proc.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.killed = True
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait(timeout=10)

    def failed(self) -> bool:
        """Exited on its own with a non-zero code, or needed SIGKILL."""
        rc = self.proc.returncode
        if rc is None:
            return False
        if self.killed:
            return True
        if self.signalled and rc in (0, -signal.SIGINT):
            return False
        return rc != 0

    def close(self) -> None:
        self._log.close()


class FleetRunner:
    """Starts the fleet's processes, watches them, prints the table and stops them."""

    def __init__(self, fleet: Fleet, log_dir: Path, out=sys.stdout):
        self.fleet = fleet
        self.log_dir = log_dir
        self.out = out
        self.children: List[Child] = []
        self.pending: List[tuple] = []      # (spec, cmd, log path, deadline): held by start_after
        servers = discovery_server_addresses(self.env().get('ROS_DISCOVERY_SERVER', ''))
        self.discovery_server = bool(servers)
        self.remote_servers = [a for a in servers if not is_loopback(a)]
        self.stop_requested: Optional[str] = None
        self.signals = 0
        self.store = StatusStore()
        self.failures: List[str] = []

    def say(self, text: str) -> None:
        print(f'[fleet] {text}', file=self.out, flush=True)

    # -- start ------------------------------------------------------------------------------
    def env(self, spec: Optional[NodeSpec] = None) -> dict:
        """The environment of a node process (of the launcher itself without ``spec``)."""
        env = dict(os.environ)
        if self.fleet.domain_id is not None:
            env['ROS_DOMAIN_ID'] = str(self.fleet.domain_id)
        env['PYTHONUNBUFFERED'] = '1'
        if spec is not None and spec.node == 'recorder' and env.get('ROS_DISCOVERY_SERVER'):
            # a discovery-server CLIENT learns only the endpoints matching its own: the recorder
            # finds its topics in the whole graph, so it must be a super client (docs/fleet.md)
            env['ROS_SUPER_CLIENT'] = 'TRUE'
        return env

    def commands(self, stamp: str) -> List[tuple]:
        """(spec, command line) of every node; writes the parameters files."""
        import yaml
        specs = self.fleet.nodes(stamp)
        by_rig: Dict[str, List[NodeSpec]] = {}
        for s in specs:
            by_rig.setdefault(s.rig or 'fleet', []).append(s)
        files = {}
        for rig, nodes in by_rig.items():
            path = self.log_dir / f'{rig.strip("/").replace("/", "_") or "fleet"}.params.yaml'
            path.write_text(yaml.safe_dump(Fleet.params_document(nodes), sort_keys=False))
            files[rig] = path
        out = []
        for s in specs:
            exe = find_executable(s.package, s.executable)
            out.append((s, [exe, *s.ros_args(str(files[s.rig or 'fleet']))]))
        return out

    def wait_for_network(self, timeout_s: float = NETWORK_WAIT_S) -> bool:
        """With a discovery server on another host: wait until a network interface runs (a node
        started before would announce only 127.0.0.1 and never be reached, without an error).
        False when none came within ``timeout_s`` or a stop was requested meanwhile."""
        if not self.remote_servers or running_interfaces():
            return True
        self.say('no network interface is running yet; nodes started now would announce only '
                 f'127.0.0.1 and the discovery server at {", ".join(self.remote_servers)} could '
                 f'never reach them: waiting up to {timeout_s:g} s')
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and self.stop_requested is None:
            time.sleep(0.2)
            if running_interfaces():
                self.say(f'network up ({", ".join(running_interfaces())}); starting')
                return True
        return False

    def start(self, stamp: str) -> None:
        deadline = time.monotonic() + START_AFTER_TIMEOUT_S
        for spec, cmd in self.commands(stamp):
            log = self.log_dir / (
                f'{(spec.rig.strip("/").replace("/", "_") + ".") if spec.rig else ""}'
                f'{spec.node}.log')
            if spec.start_after:
                self.pending.append((spec, cmd, log, deadline))
            else:
                self.children.append(Child(spec, cmd, self.env(spec), log))
        n = len(self.children) + len(self.pending)
        self.say(f'starting {n} processes for {len(self.fleet.rigs)} rig(s) '
                 f'({", ".join(r.namespace for r in self.fleet.rigs)}); logs in {self.log_dir}'
                 + (f'; {len(self.pending)} wait for their consumers (start_after)' if self.pending
                    else '')
                 + ('; discovery server: recorders as super clients' if self.discovery_server
                    else ''))
        self.release_pending()

    def release_pending(self) -> None:
        """Start each held node whose ``start_after`` texts are all in its rig's logs, or whose
        gate cannot open any more (a gating node exited) or timed out (said in the output)."""
        for item in list(self.pending):
            spec, cmd, log, deadline = item
            by_node = {c.spec.node: c for c in self.children if c.spec.rig == spec.rig}
            missing = [(n, text) for n, text in spec.start_after
                       if n in by_node and text not in _read(by_node[n].log_path)]
            exited = [n for n, _ in missing if by_node[n].poll() is not None]
            late = time.monotonic() >= deadline
            if missing and not exited and not late:
                continue
            if missing:
                why = f'{", ".join(sorted(set(exited)))} exited' if exited else \
                    f'no "{missing[0][1]}" in the {missing[0][0]} log within ' \
                    f'{START_AFTER_TIMEOUT_S:g} s'
                self.say(f'starting {spec.fqn} anyway: {why}')
            self.pending.remove(item)
            self.children.append(Child(spec, cmd, self.env(spec), log))

    # -- watch ------------------------------------------------------------------------------
    def check_children(self) -> None:
        self.release_pending()
        for c in self.children:
            rc = c.poll()
            if rc is None or c.reported:
                continue
            c.reported = True
            if c.signalled:
                continue
            how = (f'exit code {rc}' if rc >= 0
                   else f'killed by signal {-rc} ({signal.Signals(-rc).name})')
            if rc != 0:
                self.failures.append(f'{c.label}: {how}')
            self.say(f'{c.label} ({c.spec.package}/{c.spec.executable}) exited on its own: '
                     f'{how}; last lines of {c.log_path}:\n' + ''.join(
                         f'    {line}\n' for line in tail(c.log_path).splitlines()))
            if rc != 0 and self.fleet.on_failure == 'stop_fleet' and self.stop_requested is None:
                self.stop_requested = f'{c.label} failed and on_failure is stop_fleet'
        if self.stop_requested is None and all(c.poll() is not None for c in self.children):
            self.stop_requested = 'no node is running any more'

    def node_states(self) -> Dict[str, str]:
        states: Dict[str, str] = {}
        for r in self.fleet.rigs:
            cs = [c for c in self.children if c.spec.rig == r.namespace]
            held = [p[0].node for p in self.pending if p[0].rig == r.namespace]
            up = sum(c.poll() is None for c in cs)
            gone = [
                f'{c.spec.node} exited {c.proc.returncode}' for c in cs if c.poll() is not None]
            gone += [f'{n} waiting' for n in held]
            states[r.namespace] = f'{up}/{len(cs) + len(held)} up' + (
                f' ({", ".join(gone)})' if gone else '')
        return states

    def table(self) -> str:
        sums = summarize(self.store.items(), time.monotonic(),
                         max(5.0, 2 * self.fleet.status_period_s),
                         [r.namespace for r in self.fleet.rigs])
        return format_table(sums, extra=self.node_states(), width=160)

    # -- stop -------------------------------------------------------------------------------
    def stop(self) -> None:
        self.say(f'stopping: {self.stop_requested}')
        self.pending.clear()              # held nodes that never started
        producers = [c for c in self.children if c.spec.node != 'recorder']
        recorders = [c for c in self.children if c.spec.node == 'recorder']
        for group in (producers, recorders):
            for c in group:
                c.interrupt()
            end = time.monotonic() + self.fleet.stop_timeout_s
            while (time.monotonic() < end and any(c.poll() is None for c in group)
                   and self.signals < 2):
                time.sleep(POLL_S)
            for c in group:
                if c.poll() is None:
                    self.say(f'{c.label} did not stop within {self.fleet.stop_timeout_s:g} s'
                             + (' (second signal)' if self.signals >= 2 else '') + ': SIGKILL')
                    c.kill()
                    self.failures.append(f'{c.label}: needed SIGKILL')
        for c in self.children:
            rc = c.proc.wait()
            if c.signalled and not c.killed and rc not in (0, -signal.SIGINT):
                self.failures.append(f'{c.label}: exit code {rc} on stop')
                self.say(f'{c.label} stopped with exit code {rc}; last lines:\n'
                         + ''.join(f'    {line}\n' for line in tail(c.log_path).splitlines()))
            c.close()


def _parse_args(argv):
    ap = argparse.ArgumentParser(prog='fleet', description='Start, watch and stop a fleet of rigs '
                                 '(every node of every rig in its own process).')
    ap.add_argument('fleet_file', help='fleet YAML file, or the name of a bundled one (two_rigs)')
    ap.add_argument('--duration', type=float, default=0.0,
                    help='stop after this many seconds [s]; 0 = run until Ctrl-C / SIGTERM')
    ap.add_argument('--log-dir', default='',
                    help='folder for the nodes\' logs and parameters files '
                    '(default: $ROS_LOG_DIR or ~/.ros/log, in fleet_<date>-<time>)')
    ap.add_argument('--check', action='store_true',
                    help='validate the fleet file, print every command and exit')
    return ap.parse_args(argv)


def main(args=None):
    argv = sys.argv[1:] if args is None else list(args)
    # ros2 run style: ignore a trailing --ros-args block
    # (the fleet has no ROS parameters of its own)
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    opts = _parse_args(argv)
    stamp = time.strftime('%Y%m%d-%H%M%S')
    try:
        fleet = load_fleet(resolve_fleet_file(opts.fleet_file))
    except FleetFileError as exc:
        print(f'[fleet] invalid fleet file: {exc}', file=sys.stderr, flush=True)
        return 2
    if opts.log_dir:
        log_dir = Path(opts.log_dir)
    else:
        base = os.environ.get('ROS_LOG_DIR') or os.path.join(os.environ.get(
            'ROS_HOME', os.path.expanduser('~/.ros')),
                                                             'log')
        log_dir = Path(base) / f'fleet_{stamp}'
    log_dir.mkdir(parents=True, exist_ok=True)
    runner = FleetRunner(fleet, log_dir)
    if opts.check:
        try:
            for _spec, cmd in runner.commands(stamp):
                print(' '.join(cmd))
        except FleetFileError as exc:
            print(f'[fleet] {exc}', file=sys.stderr, flush=True)
            return 2
        return 0
    if fleet.domain_id is not None:
        os.environ['ROS_DOMAIN_ID'] = str(fleet.domain_id)

    def on_signal(signum, frame):
        runner.signals += 1
        if runner.stop_requested is None:
            runner.stop_requested = f'{signal.Signals(signum).name} received'
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    if not runner.wait_for_network():
        if runner.stop_requested is not None:
            return 0
        print(f'[fleet] no network interface is running after {NETWORK_WAIT_S:g} s: the '
              f'discovery server at {", ".join(runner.remote_servers)} could never reach nodes '
              'started now (they would announce only 127.0.0.1); bring the network up first '
              '(systemd: After=network-online.target), or run the server on this host '
              '(ROS_DISCOVERY_SERVER=127.0.0.1:PORT)', file=sys.stderr, flush=True)
        return 1
    try:
        runner.start(stamp)
    except FleetFileError as exc:
        print(f'[fleet] {exc}', file=sys.stderr, flush=True)
        runner.stop_requested = 'start failed'
        runner.stop()
        return 2

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile
    from rclpy.signals import SignalHandlerOptions

    from bearing_fleet.fleet_monitor import items_from_msg
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('fleet')
    node.create_subscription(DiagnosticArray, '/diagnostics',
                             lambda m: runner.store.update(items_from_msg(m, time.monotonic())),
                             QoSProfile(depth=100))
    t0 = time.monotonic()
    next_table = t0 + fleet.status_period_s
    try:
        while runner.stop_requested is None:
            rclpy.spin_once(node, timeout_sec=POLL_S)
            runner.check_children()
            now = time.monotonic()
            if fleet.status_period_s > 0 and now >= next_table:
                next_table = now + fleet.status_period_s
                print(f'[fleet] t = {now - t0:.0f} s\n' + runner.table(), flush=True)
            if opts.duration > 0 and now - t0 >= opts.duration:
                runner.stop_requested = f'--duration {opts.duration:g} s elapsed'
        runner.stop()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if runner.failures:
        runner.say('failed: ' + '; '.join(runner.failures))
        return 1
    runner.say('all nodes stopped cleanly')
    return 0


if __name__ == '__main__':
    sys.exit(main())
