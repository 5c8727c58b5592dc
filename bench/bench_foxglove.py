"""Live-view benchmark (`make bench`): what foxglove_bridge costs per rig.

One real-time rig (speed_profile + simulation, default rates: 25.6 kHz x 3 + 51.2 kHz x 2
channels) and the diagnostic node run as separate processes; foxglove_bridge serves them to
one WebSocket client (``websockets``, subprotocol ``foxglove.sdk.v1``) subscribed to every
topic of the rig and the diagnostics.

Keys:
- ``foxglove_bridge_cpu_pct_per_rig``: CPU of the bridge process (user + system, psutil) over
  ``BENCH_FOXGLOVE_S`` seconds (default 30) while it forwards one rig's topics to one client
  [% of one core].
- ``foxglove_bridge_idle_cpu_pct``: the same with the rig running
  (a client connected but subscribed to nothing: graph polling only) over 10 s [% of one core].
- ``foxglove_bridge_forwarded_mb_s`` / ``foxglove_bridge_forwarded_msgs_s``: what the client
  received during the measurement [MB/s, messages/s].
"""
import json
import os
import re
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))

from rigproc import NodeProcess, ros_env  # noqa: E402

RIG_TOPICS = ('/accel/triaxial', '/accel/uniaxial', '/shaft_state', '/tachometer',
              '/bearing_health', '/spectrum', '/envelope_spectrum', '/order_spectrum',
              '/envelope_order_spectrum', '/order_track', '/fault_detection', '/diagnostics')


def _cpu_pct(proc, seconds):
    import psutil
    p = psutil.Process(proc.pid)
    c0, t0 = p.cpu_times(), time.monotonic()
    time.sleep(seconds)
    c1, t1 = p.cpu_times(), time.monotonic()
    return 100.0 * ((c1.user - c0.user) + (c1.system - c0.system)) / (t1 - t0)


class _Client(threading.Thread):
    def __init__(self, port):
        super().__init__(daemon=True)
        from websockets.sync.client import connect
        self._conn = connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1'],
                             max_size=None, open_timeout=20)
        self.ws = self._conn.__enter__()
        self.channels = {}
        self.msgs = 0
        self.bytes = 0
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            try:
                frame = self.ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            except Exception:
                return
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg['op'] == 'advertise':
                    for ch in msg['channels']:
                        self.channels[ch['topic']] = ch['id']
            elif frame[0] == 0x01:
                self.msgs += 1
                self.bytes += len(frame) - 13

    def subscribe(self, topics):
        subs = [{'id': i + 1, 'channelId': self.channels[t]} for i, t in enumerate(topics)]
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))

    def close(self):
        self.stop.set()
        self.join(timeout=5)
        self._conn.__exit__(None, None, None)


def run() -> dict:
    seconds = float(os.environ.get('BENCH_FOXGLOVE_S', '30'))
    log_dir = Path(tempfile.mkdtemp(prefix='bench_foxglove_'))
    env = ros_env()
    procs = []

    def start(pkg, exe, *args):
        p = NodeProcess(pkg, exe, ['--ros-args', *args], env, log_dir)
        procs.append(p)
        return p

    client = None
    try:
        bridge = start('bearing_foxglove', 'foxglove_bridge', '-p', 'address:=127.0.0.1',
                       '-p', 'port:=0')
        if not bridge.wait_for_output('listening on ws://', 30.0):
            raise RuntimeError(f'foxglove_bridge did not start:\n{bridge.output()[-2000:]}')
        port = int(re.search(r'listening on ws://127\.0\.0\.1:(\d+)', bridge.output()).group(1))
        start('bearing_diag', 'diagnostic')
        start('bearing_sim', 'speed_profile', '-p', 'preset:=seed_600rpm')
        start('bearing_sim', 'simulation', '-p', 'condition:=outer_race')
        client = _Client(port)
        client.start()
        end = time.monotonic() + 60.0
        while time.monotonic() < end and not all(t in client.channels for t in RIG_TOPICS):
            time.sleep(0.2)
        missing = [t for t in RIG_TOPICS if t not in client.channels]
        if missing:
            raise RuntimeError(f'not advertised within 60 s: {missing}\n{bridge.output()[-2000:]}')
        time.sleep(3.0)                                   # rig and diagnostics in steady state
        idle = _cpu_pct(bridge.proc, 10.0)
        client.subscribe(RIG_TOPICS)
        time.sleep(3.0)                                   # subscriptions matched, queues settled
        m0, b0, t0 = client.msgs, client.bytes, time.monotonic()
        busy = _cpu_pct(bridge.proc, seconds)
        dt = time.monotonic() - t0
        if client.msgs == m0:
            raise RuntimeError(f'the client received nothing\n{bridge.output()[-2000:]}')
        return {'foxglove_bridge_cpu_pct_per_rig': round(busy, 1),
                'foxglove_bridge_idle_cpu_pct': round(idle, 1),
                'foxglove_bridge_forwarded_mb_s': round((client.bytes - b0) / dt / 1e6, 3),
                'foxglove_bridge_forwarded_msgs_s': round((client.msgs - m0) / dt, 1)}
    finally:
        if client is not None:
            client.close()
        for p in reversed(procs):
            p.stop()


if __name__ == '__main__':
    print(json.dumps(run(), indent=2))
