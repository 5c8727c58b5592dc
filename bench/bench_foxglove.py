"""Live-view benchmark (`make bench`): what foxglove_bridge costs per rig, and whether it
loses a block on a loaded machine.

One real-time rig (speed_profile + simulation, default rates: 25.6 kHz x 3 + 51.2 kHz x 2
channels) and the diagnostic node run as separate processes; foxglove_bridge serves them to
WebSocket clients (``websockets``, each offering one subprotocol) subscribed to every topic
of the rig and the diagnostics. Two phases:

1. quiet: one client (``foxglove.sdk.v1``), the cost keys below;
2. loaded: as many CPU burners as cores (busy loops, separate processes) beside the rig,
   the bridge process stopped (SIGSTOP/SIGCONT) for 0.5 s every 5 s, and two clients at
   once, one per subprotocol (``foxglove.sdk.v1``, ``foxglove.websocket.v1``), each counting
   the accel blocks it gets. A stall of 0.5 s is 5 blocks per stream arriving at once when
   the bridge runs again: with a subscription depth of 1 most of them are lost.

Keys (phase 1):
- ``foxglove_bridge_cpu_pct_per_rig``: CPU of the bridge process (user + system, psutil) over
  ``BENCH_FOXGLOVE_S`` seconds (default 30) while it forwards one rig's topics to one client
  [% of one core].
- ``foxglove_bridge_rig_rtf``: how fast the rig ran during the measurement (accel blocks/s
  x 0.1 s; 1.0 = real time). On a loaded machine the simulation falls behind real time.
- ``foxglove_bridge_cpu_pct_per_100_msgs_s``: (busy - idle) CPU per 100 forwarded messages
  per second: the cost is per message (a Python callback each), so this scales the number
  to another message rate; ``foxglove_bridge_msgs_s_per_topic`` gives the rates measured
  (shaft_state is paced by speed_profile at 200 Hz whatever the simulation's speed).
- ``foxglove_bridge_idle_cpu_pct``: the same with the rig running
  (a client connected but subscribed to nothing: graph polling only) over 10 s [% of one core].
- ``foxglove_bridge_forwarded_mb_s`` / ``foxglove_bridge_forwarded_msgs_s``: what the client
  received during the measurement [MB/s, messages/s].

Keys (phase 2, ``BENCH_FOXGLOVE_S`` seconds under load):
- ``foxglove_bridge_accel_forwarded_fraction``: the smallest, over both clients and both
  accel streams, of blocks received / blocks published in that span (from
  ``first_sample_index``); 1.0 = no block lost for either subprotocol;
  ``foxglove_bridge_accel_forwarded_fraction_by_client`` gives each one.
- ``foxglove_bridge_loaded_rig_rtf``: the rig's speed meanwhile (blocks published, from
  ``first_sample_index``, x 0.1 s / s);
  ``foxglove_bridge_loaded_stalls`` the number of stalls.
- ``foxglove_bridge_loaded_dropped``: messages the bridge dropped for the two clients at
  ``send_buffer_limit`` (from its log line when a client disconnects; 0 = both kept up).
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

BLOCK_S = 0.1                # the rig's block length [s]: 10 blocks/s per stream in real time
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


SUBPROTOCOLS = ('foxglove.sdk.v1', 'foxglove.websocket.v1')
STALL_S = 0.5                # the bridge process stopped for this long [s] ...
STALL_PERIOD_S = 5.0         # ... once per this period [s] in the loaded phase


def _burners(n):
    """n busy-loop processes (CPU load beside the rig); stop them with _stop_burners."""
    import subprocess
    return [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(n)]


class _Stalls(threading.Thread):
    """Stops a process (SIGSTOP) for ``stall_s`` every ``period_s`` until stopped: what a
    loaded machine does to a process that gets no CPU for a while."""

    def __init__(self, pid, stall_s=STALL_S, period_s=STALL_PERIOD_S):
        super().__init__(daemon=True)
        self.pid, self.stall_s, self.period_s = pid, stall_s, period_s
        self.stop = threading.Event()
        self.count = 0

    def run(self):
        import signal
        while not self.stop.wait(self.period_s - self.stall_s):
            os.kill(self.pid, signal.SIGSTOP)
            try:
                self.stop.wait(self.stall_s)
            finally:
                os.kill(self.pid, signal.SIGCONT)
            self.count += 1


def _stop_burners(procs):
    for p in procs:
        p.kill()
    for p in procs:
        p.wait(timeout=10)


class _Client(threading.Thread):
    def __init__(self, port, subprotocol='foxglove.sdk.v1'):
        super().__init__(daemon=True)
        from websockets.sync.client import connect
        self._conn = connect(f'ws://127.0.0.1:{port}', subprotocols=[subprotocol],
                             max_size=None, open_timeout=20)
        self.ws = self._conn.__enter__()
        self.channels = {}
        self.msgs = 0
        self.bytes = 0
        self.per_sub = {}                 # subscription id -> messages received
        self.index_subs = set()           # subscriptions whose payloads are kept
        self.payloads = {}
        self.schemas = {}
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
                        self.schemas[ch['topic']] = (ch['schemaName'], ch['schema'])
            elif frame[0] == 0x01:
                self.msgs += 1
                self.bytes += len(frame) - 13
                sub_id = int.from_bytes(frame[1:5], 'little')
                self.per_sub[sub_id] = self.per_sub.get(sub_id, 0) + 1
                if sub_id in self.index_subs:
                    self.payloads.setdefault(sub_id, []).append(bytes(frame[13:]))

    def subscribe(self, topics):
        subs = [{'id': i + 1, 'channelId': self.channels[t]} for i, t in enumerate(topics)]
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))

    def close(self):
        self.stop.set()
        self.join(timeout=5)
        self._conn.__exit__(None, None, None)


def _forwarded(client, published_out=None):
    """Per accel topic: blocks received / blocks the rig published in that span
    (from first_sample_index, decoded with rosbags from the advertised schema); the
    numbers published go to ``published_out`` (topic -> blocks) when given."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    out = {}
    for i, topic in enumerate(RIG_TOPICS[:2]):
        name, text = client.schemas[topic]
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(text, name))
        blocks = [store.deserialize_cdr(p, name) for p in client.payloads.get(i + 1, [])]
        if len(blocks) < 2:
            out[topic] = 0.0
            continue
        n = blocks[0].num_samples
        published = (blocks[-1].first_sample_index - blocks[0].first_sample_index) // n + 1
        if published_out is not None:
            published_out[topic] = published
        out[topic] = round(len(blocks) / published, 3)
    return out


def _wait_channels(client, bridge):
    end = time.monotonic() + 60.0
    while time.monotonic() < end and not all(t in client.channels for t in RIG_TOPICS):
        time.sleep(0.2)
    missing = [t for t in RIG_TOPICS if t not in client.channels]
    if missing:
        raise RuntimeError(f'not advertised within 60 s: {missing}\n{bridge.output()[-2000:]}')


def _rtf(client, s0, dt):
    return min(client.per_sub.get(i + 1, 0) - s0.get(i + 1, 0) for i in range(2)) / dt * BLOCK_S


def _quiet_phase(bridge, port, seconds):
    client = _Client(port)
    client.start()
    try:
        _wait_channels(client, bridge)
        time.sleep(3.0)                                   # rig and diagnostics in steady state
        idle = _cpu_pct(bridge.proc, 10.0)
        client.subscribe(RIG_TOPICS)
        time.sleep(3.0)                                   # subscriptions matched, queues settled
        m0, b0, t0 = client.msgs, client.bytes, time.monotonic()
        s0 = dict(client.per_sub)
        busy = _cpu_pct(bridge.proc, seconds)
        dt = time.monotonic() - t0
        rate = {t: round((client.per_sub.get(i + 1, 0) - s0.get(i + 1, 0)) / dt, 2)
                for i, t in enumerate(RIG_TOPICS)}
        if client.msgs == m0:
            raise RuntimeError(f'the client received nothing\n{bridge.output()[-2000:]}')
        return {'foxglove_bridge_cpu_pct_per_rig': round(busy, 1),
                'foxglove_bridge_rig_rtf': round(_rtf(client, s0, dt), 2),
                'foxglove_bridge_cpu_pct_per_100_msgs_s':
                    round(100.0 * (busy - idle) / max(1e-9, (client.msgs - m0) / dt), 1),
                'foxglove_bridge_msgs_s_per_topic': rate,
                'foxglove_bridge_idle_cpu_pct': round(idle, 1),
                'foxglove_bridge_forwarded_mb_s': round((client.bytes - b0) / dt / 1e6, 3),
                'foxglove_bridge_forwarded_msgs_s': round((client.msgs - m0) / dt, 1)}
    finally:
        client.close()


def _loaded_phase(bridge, port, seconds):
    clients = [_Client(port, sub) for sub in SUBPROTOCOLS]
    burners = []
    try:
        for c in clients:
            c.start()
            _wait_channels(c, bridge)
            c.subscribe(RIG_TOPICS)
        burners = _burners(os.cpu_count() or 2)
        time.sleep(3.0)                                   # subscriptions matched, load on
        t0 = time.monotonic()
        for c in clients:
            c.index_subs.update((1, 2))                   # the two accel topics
        stalls = _Stalls(bridge.proc.pid)
        stalls.start()
        time.sleep(seconds)
        stalls.stop.set()
        stalls.join()
        time.sleep(2.0)                                   # the last stall's backlog delivered
        for c in clients:
            c.index_subs.clear()
        dt = time.monotonic() - t0
    finally:
        _stop_burners(burners)
        for c in clients:
            c.close()
    published = {}
    by_client = {sub: _forwarded(c, published) for sub, c in zip(SUBPROTOCOLS, clients)}
    rtf = min(published.values(), default=0) / dt * BLOCK_S     # what the rig published
    end = time.monotonic() + 20.0
    pattern = r'\((foxglove\.[a-z.0-9]+)\) disconnected: \d+ messages sent, (\d+) dropped'
    while time.monotonic() < end and len(re.findall(pattern, bridge.output())) < 3:
        time.sleep(0.2)                                   # quiet client + the two loaded ones
    dropped = sum(int(n) for _, n in re.findall(pattern, bridge.output())[1:])
    return {'foxglove_bridge_accel_forwarded_fraction':
                min(v for fr in by_client.values() for v in fr.values()),
            'foxglove_bridge_accel_forwarded_fraction_by_client': by_client,
            'foxglove_bridge_loaded_rig_rtf': round(rtf, 2),
            'foxglove_bridge_loaded_stalls': stalls.count,
            'foxglove_bridge_loaded_dropped': dropped}


def run() -> dict:
    seconds = float(os.environ.get('BENCH_FOXGLOVE_S', '30'))
    log_dir = Path(tempfile.mkdtemp(prefix='bench_foxglove_'))
    env = ros_env()
    procs = []

    def start(pkg, exe, *args):
        p = NodeProcess(pkg, exe, ['--ros-args', *args], env, log_dir)
        procs.append(p)
        return p

    try:
        bridge = start('bearing_foxglove', 'foxglove_bridge', '-p', 'address:=127.0.0.1',
                       '-p', 'port:=0')
        if not bridge.wait_for_output('listening on ws://', 30.0):
            raise RuntimeError(f'foxglove_bridge did not start:\n{bridge.output()[-2000:]}')
        port = int(re.search(r'listening on ws://127\.0\.0\.1:(\d+)', bridge.output()).group(1))
        start('bearing_diag', 'diagnostic')
        start('bearing_sim', 'speed_profile', '-p', 'preset:=seed_600rpm')
        start('bearing_sim', 'simulation', '-p', 'condition:=outer_race')
        out = _quiet_phase(bridge, port, seconds)
        out.update(_loaded_phase(bridge, port, seconds))
        return out
    finally:
        for p in reversed(procs):
            p.stop()


if __name__ == '__main__':
    print(json.dumps(run(), indent=2))
