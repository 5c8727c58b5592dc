"""The fleet launcher and the fleet_monitor aggregator, as processes over DDS.

- ``fleet`` with two rigs: one streams in /clock mode on its own /rig1/clock (fast, fixed
  duration, recorded), the other has a bad parameter. The broken node is reported at once
  with its exit code and its last log lines while the healthy rig keeps running; SIGTERM
  stops every process; the exit code says a node failed; the healthy rig's bag holds every
  block.
- ``fleet_monitor`` fed REP-107 statuses named as the diagnostic nodes of two rigs name
  them: /diagnostics_agg says which rig has which fault where, and a rig that stops
  reporting goes STALE.
"""
import signal
import subprocess
import sys
import time

import psutil
import pytest
import yaml

from rigtest import ROOT, Collector, ros_env, spin_until

pytestmark = pytest.mark.integration
DURATION_S = 4.0
BLOCK_S = 0.1


def _wait_for(pred, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.1)
    return pred()


def _fleet_processes(log_dir):
    """Processes whose command line names a parameters file of this fleet."""
    out = []
    for p in psutil.process_iter(['cmdline']):
        try:
            if any(str(log_dir) in a for a in (p.info['cmdline'] or [])):
                out.append(p)
        except psutil.Error:
            pass
    return out


def _assert_bag_holds_every_block(bags, rig):
    """The rig's bag (one folder ``<rig>_*`` in ``bags``) holds blocks 0 .. DURATION_S of both
    accel streams, each once: index k x num_samples for k = 0 .. n - 1 (message contract)."""
    from rclpy.serialization import deserialize_message

    from bearing_bag.reader import BagReader
    from bearing_msgs.msg import AccelerometerBlock
    (bag,) = list(bags.glob(f'{rig}_*'))
    idx = {'triaxial': [], 'uniaxial': []}
    for m in BagReader(bag).messages([f'/{rig}/accel/triaxial', f'/{rig}/accel/uniaxial']):
        b = deserialize_message(m.data, AccelerometerBlock)
        idx[b.sensor_id].append(b.first_sample_index)
    n_blocks = int(round(DURATION_S / BLOCK_S))
    for sid, rate in (('triaxial', 25600), ('uniaxial', 51200)):
        n = int(rate * BLOCK_S)
        assert sorted(idx[sid]) == [k * n for k in range(n_blocks)], (sid, len(idx[sid]))


def test_fleet_reports_a_dead_node_keeps_the_other_rig_and_stops_everything(tmp_path):
    logs, bags = tmp_path / 'logs', tmp_path / 'bags'
    fleet_file = tmp_path / 'fleet.yaml'
    fleet_file.write_text(yaml.safe_dump({
        'status_period_s': 1.0, 'stop_timeout_s': 20.0, 'monitor': False, 'bag_dir': str(bags),
        'defaults': {'preset': 'seed_600rpm'},
        'rigs': [
            {'namespace': 'rig1', 'condition': 'outer_race', 'fast_clock': True,
             'duration_s': DURATION_S, 'recorder': True},
            {'namespace': 'rig2', 'diagnostic': False,
             'parameters': {'simulation': {'radial_load_n': -5.0}}},
        ]}))
    out = open(tmp_path / 'fleet.out', 'w+')
    fleet = subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'),
                              'bearing_fleet', 'fleet', str(fleet_file), '--log-dir', str(logs)],
                             env=ros_env(), stdout=out, stderr=subprocess.STDOUT,
                             start_new_session=True)
    text = lambda: (tmp_path / 'fleet.out').read_text()                                  # noqa: E731
    sim1 = lambda: (logs / 'rig1.simulation.log').read_text() if (logs / 'rig1.simulation.log').exists() else ''  # noqa: E731,E501
    try:
        # the broken node is reported with its exit code (2: bad parameter) and its last log lines
        assert _wait_for(lambda: '/rig2/simulation (bearing_sim/simulation) exited on its own: '
                                 'exit code 2' in text(), 90), text()
        report = text().split('/rig2/simulation (bearing_sim/simulation) exited on its own', 1)[1]
        assert 'radial_load_n' in report.split('[fleet] t =', 1)[0], report
        # ... while rig1 streams to the end of its duration on its own /clock
        assert _wait_for(lambda: 'duration_s reached' in sim1(),
                         120), sim1()[-3000:] + text()[-3000:]
        assert fleet.poll() is None, text()
        rows = [line for line in text().splitlines() if line.startswith('/rig1 ')]
        assert rows and '4/4 up' in rows[-1], rows[-3:]
        # the next status table after the report shows rig2's simulation as exited (under load
        # rig1 can finish before that table: wait for it, one status period)
        exit_report = '/rig2/simulation (bearing_sim/simulation) exited on its own'
        rows2 = lambda: [line for line in text().split(exit_report, 1)[1].splitlines()   # noqa: E731
                         if line.startswith('/rig2 ')]
        assert _wait_for(lambda: rows2(), 30), text()[-3000:]
        assert '1/2 up (simulation exited 2)' in rows2()[0], rows2()[:3]
        # rig1: 4 nodes, rig2: its speed_profile (rig-run execs the node)
        assert len([p for p in _fleet_processes(logs) if p.pid != fleet.pid]) == 5
    finally:
        if fleet.poll() is None:
            fleet.send_signal(signal.SIGTERM)
        rc = fleet.wait(timeout=60)
    assert 'stopping: SIGTERM received' in text(), text()
    assert rc == 1, text()                                # a node failed
    assert 'failed: /rig2/simulation: exit code 2' in text()
    assert _fleet_processes(logs) == [], [p.info['cmdline'] for p in _fleet_processes(logs)]
    # the recorder (stopped after the producers) holds every block of rig1's streams
    _assert_bag_holds_every_block(bags, 'rig1')


def test_invalid_fleet_file_exits_2_naming_the_rig_and_field(tmp_path):
    f = tmp_path / 'bad.yaml'
    f.write_text('rigs:\n  - namespace: rig1\n  - namespace: rig2\n    conditon: outer_race\n')
    r = subprocess.run([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'), 'bearing_fleet',
                        'fleet', str(f)],
                       env=ros_env(), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "rigs[1] (rig2): unknown key 'conditon'" in r.stderr, r.stderr


def _status(name, level, message, hw):
    from diagnostic_msgs.msg import DiagnosticStatus
    return DiagnosticStatus(name=name, level=bytes([level]), message=message, hardware_id=hw)


def test_fleet_monitor_says_which_rig_has_which_fault_and_which_went_stale(rclpy_node, start_node):
    from diagnostic_msgs.msg import DiagnosticArray
    agg = Collector()
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics_agg', agg, 50)
    pub = rclpy_node.create_publisher(DiagnosticArray, '/diagnostics', 10)
    mon = start_node('bearing_fleet', 'fleet_monitor', '--ros-args', '-p',
                     'rigs:=[rig1, rig2, rig3]',
                     '-p', 'stale_timeout_s:=2.0', '-p', 'publish_period_s:=0.2', '-p',
                     'print_period_s:=1.0')
    assert mon.wait_for_output('aggregating', 60), mon.output()

    def rigs_in(arr):
        return {s.name: s for s in arr.status if s.name.count('/') == 1}

    def publish(rig1=True):
        arr = DiagnosticArray()
        if rig1:
            arr.status += [_status('/rig1/diagnostic: triaxial', 0, 'no bearing fault', 'rig1'),
                           _status('/rig1/diagnostic: shaft speed', 0, 'from shaft_state', 'rig1')]
        arr.status += [_status('/rig2/diagnostic: triaxial', 2, 'bearing fault: BPFO@y (35.37 '
                               'Hz, 20.9 dB), BPFO@z (35.37 Hz, 22.0 dB)', 'rig2'),
                       _status('/rig2/diagnostic: uniaxial', 2,
                               'bearing fault: BPFO@uniaxial_a (35.37 Hz, 30.1 dB)', 'rig2'),
                       _status('/rig2/diagnostic: shaft speed', 0, 'from shaft_state', 'rig2')]
        pub.publish(arr)

    def seen(pred):
        def check():
            publish(rig1=state['rig1'])
            return any(pred(rigs_in(a)) for a in agg.msgs()[-3:])
        return check
    state = {'rig1': True}
    both = lambda r: ('/rig1' in r and r['/rig1'].level == b'\x00' and '/rig2' in r  # noqa: E731
                      and r['/rig2'].level == b'\x02')
    assert spin_until(rclpy_node, seen(both), 30.0), [(s.name, s.level, s.message)
                                                      for a in agg.msgs()[-1:]
                                                      for s in a.status]
    r = rigs_in(agg.msgs()[-1])
    assert r['/rig2'].message == 'BPFO on triaxial, uniaxial'
    assert ({kv.key: kv.value for kv in r['/rig2'].values}['faults']
            == 'BPFO@triaxial, BPFO@uniaxial')
    assert r['/rig2'].hardware_id == 'rig2'
    assert r['/rig3'].level == b'\x03' and r['/rig3'].message == 'no status received'
    children = [s.name for s in agg.msgs()[-1].status if s.name.startswith('/rig2/')]
    assert sorted(children) == ['/rig2/diagnostic: shaft speed', '/rig2/diagnostic: triaxial',
                                '/rig2/diagnostic: uniaxial']
    # rig1 stops reporting: after stale_timeout_s it is STALE, rig2 still ERROR
    state['rig1'] = False
    stale = lambda r: r.get('/rig1') is not None and r['/rig1'].level == b'\x03' and r['/rig2'].level == b'\x02'  # noqa: E731,E501
    assert spin_until(rclpy_node, seen(stale), 30.0), [
        (s.name, s.level) for a in agg.msgs()[-1:] for s in a.status]
    # the printed table
    assert mon.wait_for_output('BPFO on triaxial, uniaxial', 10), mon.output()


def _free_udp_port():
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_fleet_with_a_discovery_server_records_every_block(tmp_path):
    """With ROS_DISCOVERY_SERVER set, the launcher starts its processes together (as without a
    server) and the recorder as a super client: a recorder that stayed a CLIENT would learn no
    topic through the server (it finds its topics in the whole graph), and its bag would be
    empty."""
    port = _free_udp_port()
    env = ros_env({'ROS_DISCOVERY_SERVER': f'127.0.0.1:{port}'})
    server_out = open(tmp_path / 'server.out', 'w+')
    server = subprocess.Popen([sys.executable, str(
        ROOT / 'tools' / 'bin' / 'rig-discovery-server'),
                               '-i', '0', '-l', '127.0.0.1', '-p', str(port)], env=ros_env(),
                              stdout=server_out, stderr=subprocess.STDOUT, start_new_session=True)
    logs, bags = tmp_path / 'logs', tmp_path / 'bags'
    fleet_file = tmp_path / 'fleet.yaml'
    fleet_file.write_text(yaml.safe_dump({
        'status_period_s': 1.0, 'monitor': False, 'bag_dir': str(bags),
        'rigs': [{'namespace': 'ds1', 'preset': 'seed_600rpm', 'condition': 'outer_race',
                  'fast_clock': True,
                  'duration_s': DURATION_S, 'recorder': True, 'diagnostic': False}]}))
    out = open(tmp_path / 'fleet.out', 'w+')
    text = lambda: (tmp_path / 'fleet.out').read_text()                                  # noqa: E731
    sim = lambda: (logs / 'ds1.simulation.log').read_text() if (logs / 'ds1.simulation.log').exists() else ''  # noqa: E731,E501
    fleet = None
    try:
        assert _wait_for(lambda: 'Server is running' in (tmp_path / 'server.out').read_text(),
                         30), \
            (tmp_path / 'server.out').read_text()
        fleet = subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'),
                                  'bearing_fleet', 'fleet',
                                  str(fleet_file), '--log-dir', str(logs)],
                                 env=env, stdout=out, stderr=subprocess.STDOUT,
                                 start_new_session=True)
        assert _wait_for(lambda: 'duration_s reached' in sim(),
                         180), sim()[-3000:] + text()[-3000:]
        assert 'discovery server: recorders as super clients' in text(), text()
        fleet.send_signal(signal.SIGTERM)
        assert fleet.wait(timeout=60) == 0, text()
    finally:
        if fleet is not None and fleet.poll() is None:      # a failed check: stop
                                                            # it as a user would
            fleet.send_signal(signal.SIGTERM)
            try:
                fleet.wait(timeout=60)
            except subprocess.TimeoutExpired:
                fleet.kill()
        for p in _fleet_processes(logs):                      # nothing of the fleet
                                                              # outlives the test
            try:
                p.kill()
            except psutil.Error:
                pass
        server.terminate()
        server.wait(timeout=10)
    _assert_bag_holds_every_block(bags, 'ds1')
