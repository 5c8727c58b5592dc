"""recorder: record topics (or all topics, also ones that appear later) into a rosbag2 MCAP bag.

Raw subscriptions (serialized CDR, no deserialize/serialize), QoS adapted to the
publishers (reliable when all offer reliable, transient_local when all do: then the
publishers' history, from their first message, is delivered to the bag) with deep
queues; a topic that appears later is subscribed within ``discovery_interval_s``. The
offered QoS profiles and the type hash go into the bag. Writing happens on a separate
thread (zstd chunks), so the executor only queues bytes.

Topics named with their type in ``topic_types`` are subscribed at start, before any
publisher exists, with :func:`start_qos` (reliable, volatile): a publisher that sends
right after it is created loses nothing. A best-effort publisher does not match that
subscription; when one appears, the topic is subscribed again best effort (WARN).

Parameters (``--ros-args -p name:=value`` or ``--params-file``): the :data:`PARAMS` table
below (docs/bags.md, "Recorder", lists them).

Stop with Ctrl-C or SIGTERM: what the subscriptions already hold is still taken (until
nothing came for 0.3 s, at most 5 s; a second signal cuts this short), then the bag is
finalized. After SIGKILL run bag_repair.

No loss needs the Fast DDS profile ``bearing_bag/fastdds_no_loss.xml`` in the publishers
(``FASTRTPS_DEFAULT_PROFILES_FILE``, docs/bags.md); the recorder warns when it is not set.
"""

from __future__ import annotations

import os
import queue
import sys
import threading
import time
from pathlib import Path
from typing import Dict, Optional

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from bearing_bag.errors import BagError
from bearing_bag.qos import make_profile
from bearing_bag.schema import msg_definition
from bearing_bag.writer import BagWriter, default_bag_name, output_problem
from bearing_common.node import (
    MessageTypeError,
    Param,
    ParameterError,
    declare_all,
    import_message_type,
    match_logging,
    match_offered_qos,
    matched_policies,
    run_node,
)

STATUS_PERIOD_S = 10.0      # progress line in the log [s]
DRAIN_IDLE_S = 0.3          # after the stop signal: stop taking
                            # once nothing came for this long [s]
DRAIN_MAX_S = 5.0           # ... or after this long [s]
# rclpy offers no graph event (rcl's graph guard condition is not exposed), so the graph is
# polled; the poll only lists topic names (microseconds) and stays well inside the history
# of a transient_local publisher (depth 100 at 200 Hz = 0.5 s) even with discovery latency.
DISCOVERY_INTERVAL_S = 0.02
PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'
PROFILE_PATH = Path(__file__).resolve().parent / 'fastdds_no_loss.xml'


#: The recorder's parameters (docs/bags.md, "Recorder").
PARAMS = (
    Param('topics', [''],
          'topics to record; empty list = all topics, including ones that appear later'),
    Param('exclude_topics', ['/rosout', '/parameter_events'], 'topics never recorded'),
    Param('output', '', "bag folder to create; '' = bags/rosbag2_<date>-<time>"),
    Param('max_bag_size_mb', 0.0, 'split to a new .mcap file above this size [MB]; 0 = no split',
          0.0, 1e6),
    Param('max_bag_duration_s', 0.0, 'split to a new .mcap file after this span [s]; 0 = no split',
          0.0, 1e6),
    Param('chunk_size_kb', 1024, 'MCAP chunk size [KiB] before zstd compression', 64, 65536),
    Param('flush_interval_s', 1.0,
          'close the open chunk at least this often [s]; bounds what a hard kill loses',
          0.05, 600.0),
    Param('discovery_interval_s', DISCOVERY_INTERVAL_S,
          'period of the search for new topics [s]: a topic is '
          'subscribed at most this long after the graph shows it', 0.005, 60.0),
    Param('queue_depth', 1000, 'subscription queue depth [messages] (reliable, keep_last)', 1,
          100000),
    Param('topic_types', [''],
          "topics subscribed at start, before any publisher exists, as 'topic:pkg/msg/Type' "
          '(reliable, volatile, keep_last queue_depth; again best effort when a best-effort '
          'publisher appears); recorded in addition to topics'),
)

TOPIC_TYPES_FIX = ("give 'topic:pkg/msg/Type', e.g. "
                   "'fault_detection:bearing_msgs/msg/FaultDetection'")


def parse_topic_types(entries, resolve=lambda name: name) -> Dict[str, str]:
    """The ``topic_types`` parameter as ``{topic: 'pkg/msg/Type'}``.

    Parameters
    ----------
    entries : list of str
        ``'topic:pkg/msg/Type'`` each; empty strings are skipped (the parameter's ``['']``).
    resolve : callable
        Topic name -> fully qualified name (the node's ``resolve_topic_name``).

    Raises
    ------
    ParameterError
        Naming the first entry that is malformed, names a message type that is not
        installed, or gives a topic a second type.
    """
    out: Dict[str, str] = {}
    for entry in entries:
        if not entry:
            continue
        name, sep, type_name = (part.strip() for part in entry.partition(':'))
        where = f"parameter 'topic_types' entry {entry!r}"
        if not sep or not name or type_name.count('/') != 2 or \
                type_name.split('/')[1] != 'msg' or '' in type_name.split('/'):
            raise ParameterError(f"{where}: not of the form 'topic:pkg/msg/Type'; "
                                 f'{TOPIC_TYPES_FIX}')
        try:
            topic = resolve(name)
        except Exception as exc:      # rclpy raises its own name-validation exceptions
            raise ParameterError(f'{where}: {name!r} is not a valid topic name ({exc}); '
                                 f'{TOPIC_TYPES_FIX}') from None
        try:
            import_message_type(type_name)
            msg_definition(type_name)
        except (MessageTypeError, BagError) as exc:
            raise ParameterError(f'{where}: {exc}') from None
        if out.get(topic, type_name) != type_name:
            raise ParameterError(f'{where}: {topic} was already given type {out[topic]}; '
                                 'give each topic one type')
        out[topic] = type_name
    return out


def start_qos(depth: int, best_effort: bool = False):
    """The QoS of a subscription made before its publishers exist (``topic_types``).

    Keep last ``depth``, volatile, reliable: it matches every reliable publisher, volatile or
    transient_local (a transient_local publisher's history from before the match is not
    delivered to a volatile subscription). A best-effort publisher is incompatible with it;
    ``best_effort=True`` gives the profile that matches every publisher.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                      reliability=(ReliabilityPolicy.BEST_EFFORT if best_effort
                                   else ReliabilityPolicy.RELIABLE),
                      durability=DurabilityPolicy.VOLATILE)


def qos_to_dict(q) -> dict:
    """An rclpy QoSProfile as a rosbag2 QoS profile dict."""
    return make_profile(history=q.history.name.lower(), depth=q.depth,
                        reliability=q.reliability.name.lower(),
                        durability=q.durability.name.lower(),
                        deadline_ns=q.deadline.nanoseconds, lifespan_ns=q.lifespan.nanoseconds,
                        liveliness=q.liveliness.name.lower(),
                        liveliness_lease_ns=q.liveliness_lease_duration.nanoseconds,
                        avoid_ros_namespace_conventions=q.avoid_ros_namespace_conventions)


def default_bags_dir() -> Path:
    root = os.environ.get('BEARING_RIG_ROOT')
    return Path(root) / 'bags' if root else Path('bags')


class _WriterThread(threading.Thread):
    """Owns the BagWriter: takes ('topic', ...) and ('msg', ...) items from a queue."""

    def __init__(self, writer: BagWriter, flush_interval_s: float, logger):
        super().__init__(name='bag-writer', daemon=True)
        self.writer = writer
        self.queue: 'queue.SimpleQueue' = queue.SimpleQueue()
        self.flush_interval_s = flush_interval_s
        self.logger = logger
        self.error: Optional[str] = None
        self.stopping = threading.Event()
        self.written = 0

    def run(self) -> None:
        last_flush = time.monotonic()
        w = self.writer
        while True:
            try:
                item = self.queue.get(timeout=0.05)
            except queue.Empty:
                item = None
                if self.stopping.is_set():
                    break
            try:
                if item is not None and self.error is None:
                    if item[0] == 'msg':
                        w.write(item[1], item[2], item[3])
                        self.written += 1
                    else:
                        _, name, type_name, profiles, type_hash, definition = item
                        w.add_topic(name, type_name, profiles, type_hash, definition)
                now = time.monotonic()
                if self.error is None and now - last_flush >= self.flush_interval_s:
                    w.flush()
                    last_flush = now
            except BagError as exc:
                self.error = str(exc)
                self.logger.error(f'recording stopped: {exc}')
        if self.error is None:
            try:
                w.close()
            except BagError as exc:
                self.error = str(exc)
                self.logger.error(str(exc))
        else:
            w.close()


class Recorder(Node):
    """Records topics into a rosbag2 MCAP bag (see module doc)."""

    def __init__(self):
        super().__init__('recorder')
        p = declare_all(self, PARAMS)
        wanted = [t for t in p['topics'] if t]
        self._wanted = {self.resolve_topic_name(t) for t in wanted} if wanted else None
        self._exclude = {self.resolve_topic_name(t) for t in p['exclude_topics'] if t}
        self._typed = parse_topic_types(p['topic_types'], self.resolve_topic_name)
        both = sorted(set(self._typed) & self._exclude)
        if both:
            raise ParameterError(f"parameters 'topic_types' and 'exclude_topics' both name "
                                 f"{', '.join(both)}; remove it from one of them")
        if self._wanted is not None:
            self._wanted |= set(self._typed)
        out = p['output'] or str(default_bags_dir() / default_bag_name())
        self.output = Path(out)
        problem = output_problem(self.output)
        if problem:
            raise ParameterError(f"parameter 'output': {problem}")
        self._queue_depth = p['queue_depth']
        self._writer_args = dict(chunk_size=p['chunk_size_kb'] * 1024,
                                 max_file_bytes=int(p['max_bag_size_mb'] * 1e6),
                                 max_file_duration_s=p['max_bag_duration_s'])
        self._flush_interval_s = p['flush_interval_s']
        self._discovery_interval_s = p['discovery_interval_s']
        self._thread: Optional[_WriterThread] = None     # the bag exists once start() ran
        self._subs: Dict[str, object] = {}
        self._skipped: set = set()
        self._registered: set = set()     # topics declared to the bag
        self._settled: set = set()        # typed topics subscribed best effort: nothing to adapt
        self._type_warned: set = set()
        self._typed_pubs: Dict[str, int] = {}   # typed topic -> publishers at the last look
        self.received = 0
        self._last_status = time.monotonic()

    def start(self) -> None:
        """run_node's start hook (after every parameter was accepted): create the bag, subscribe.

        Not in the constructor, so that a refused parameter (also an unknown name, which
        run_node finds only after construction) leaves no bag folder behind.
        """
        writer = BagWriter(self.output, **self._writer_args)
        self._thread = _WriterThread(writer, self._flush_interval_s, self.get_logger())
        self._thread.start()
        for name, type_name in self._typed.items():
            self._subscribe(name, type_name, start_qos(self._queue_depth))
            self.get_logger().info(f'subscribed to {name} [{type_name}] at start '
                                   '(reliable, volatile)')
        self._discover()
        # Steady clock: with use_sim_time the discovery must run before any /clock arrives.
        self._timer = self.create_timer(self._discovery_interval_s, self._discover,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        what = ', '.join(sorted(self._wanted)) if self._wanted else 'all topics'
        self.get_logger().info(f'recording {what} to {self.output}')
        if not os.environ.get(PROFILE_ENV) and \
                os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') == 'rmw_fastrtps_cpp':
            self.get_logger().warning(
                f'{PROFILE_ENV} is not set: with Fast DDS defaults a publisher that sends more '
                'than 512 KiB in a burst loses samples for every subscriber (docs/bags.md). '
                f'Fix: export {PROFILE_ENV}={PROFILE_PATH} in every process of the system')

    # -- discovery -------------------------------------------------------------------
    def _discover(self) -> None:
        if self._thread.error:
            raise BagError(self._thread.error)
        now = time.monotonic()
        if now - self._last_status >= STATUS_PERIOD_S:
            self._last_status = now
            self.get_logger().info(f'{self._thread.written} messages written '
                                   f'({len(self._subs)} topics), {self.received} received')
        for name, _types in self.get_topic_names_and_types():
            if name in self._typed:           # in the graph at least by its own subscription
                n = self.count_publishers(name)     # half the cost of the infos
                if name not in self._settled and n != self._typed_pubs.get(name):
                    self._typed_pubs[name] = n
                    self._adapt_typed(name)
                continue
            if name in self._subs or name in self._skipped or name in self._exclude:
                continue
            if self._wanted is not None and name not in self._wanted:
                continue
            pubs = self.get_publishers_info_by_topic(name)
            if not pubs:
                continue                       # only subscribers so far
            type_name = pubs[0].topic_type
            try:
                definition = msg_definition(type_name)
                import_message_type(type_name)
            except (BagError, MessageTypeError) as exc:
                self.get_logger().warning(f'not recording {name}: {exc}')
                self._skipped.add(name)
                continue
            self._register(name, type_name, [i for i in pubs if i.topic_type == type_name],
                           definition)
            self._subscribe(name, type_name,
                            match_offered_qos([i.qos_profile for i in pubs], self._queue_depth))
            self.get_logger().info(f'subscribed to {name} [{type_name}]')

    def _register(self, name: str, type_name: str, pubs, definition: Optional[str] = None):
        """Declare ``name`` to the bag with the offered profiles and type hash of ``pubs``
        (the publishers of ``type_name``; may be empty: no offered profiles, the type hash
        from the ament index)."""
        type_hash = str(pubs[0].topic_type_hash) if pubs else ''
        self._thread.queue.put(('topic', name, type_name,
                                [qos_to_dict(i.qos_profile) for i in pubs],
                                type_hash if type_hash.startswith('RIHS') else None,
                                definition))
        self._registered.add(name)

    def _subscribe(self, name: str, type_name: str, qos) -> None:
        """(Re-)create the raw subscription of ``name``."""
        old = self._subs.pop(name, None)
        if old is not None:
            self.destroy_subscription(old)
        self._subs[name] = self.create_subscription(
            import_message_type(type_name), name, self._make_callback(name), qos, raw=True,
            event_callbacks=match_logging(self, name))

    def _adapt_typed(self, name: str) -> None:
        """A ``topic_types`` topic in the graph: declare it to the bag with its publishers'
        offers, warn about publishers of another type, re-subscribe best effort when a
        publisher offers best effort (the start subscription is reliable: no match)."""
        type_name = self._typed[name]
        pubs = self.get_publishers_info_by_topic(name)
        other = sorted({i.topic_type for i in pubs} - {type_name})
        if other and name not in self._type_warned:
            self._type_warned.add(name)
            self.get_logger().warning(
                f"{name}: publisher(s) of type {', '.join(other)} not recorded: topic_types "
                f'gives {type_name}. Fix: correct the entry, or drop it to record the topic '
                'with the type its publishers offer')
        pubs = [i for i in pubs if i.topic_type == type_name]
        if not pubs:
            return
        if name not in self._registered:
            self._register(name, type_name, pubs)
        if matched_policies([i.qos_profile for i in pubs])[0] == 'best_effort':
            self._subscribe(name, type_name, start_qos(self._queue_depth, best_effort=True))
            self._settled.add(name)
            self.get_logger().warning(
                f'{name}: a publisher offers best effort, which the reliable subscription made '
                'at start does not match: subscribed again, best effort (volatile); what it '
                'sent before is not recorded. Fix: publish reliable, or accept best effort')

    def _make_callback(self, name: str):
        put = self._thread.queue.put
        clock = self.get_clock()
        registered = self._registered

        def on_message(data: bytes) -> None:
            if name not in registered:   # a topic_types topic whose first message came before
                self._register(name, self._typed[name],   # the graph showed its publisher
                               [i for i in self.get_publishers_info_by_topic(name)
                                if i.topic_type == self._typed[name]])
            self.received += 1
            put(('msg', name, data, clock.now().nanoseconds))
        return on_message

    def drain(self, executor, idle_s: float = DRAIN_IDLE_S, max_s: float = DRAIN_MAX_S) -> int:
        """Take what the subscriptions already hold, until none came for ``idle_s`` [s].

        Called after the stop signal, before :meth:`finish`; at most ``max_s`` [s].
        Returns the number of messages taken.
        """
        before = self.received
        end = time.monotonic() + max_s
        last, seen = time.monotonic(), self.received
        while time.monotonic() < end and rclpy.ok() and self._thread.error is None:
            executor.spin_once(timeout_sec=0.02)
            now = time.monotonic()
            if self.received != seen:
                last, seen = now, self.received
            elif now - last >= idle_s:
                break
        return self.received - before

    def finish(self) -> Optional[str]:
        """Stop the writer thread, finalize the bag; returns the error, if any."""
        if self._thread is None:
            return None
        self._thread.stopping.set()
        self._thread.join()
        return self._thread.error

    def on_stop(self, executor) -> Optional[str]:
        """run_node's stop hook (also after a failure): drain, finalize the bag, report."""
        if self._thread is None:
            return None                       # refused before start(): no bag was created
        drained = self.drain(executor)
        self.get_logger().info(f'stopping: {drained} messages taken after the stop signal')
        error = self.finish()
        print(f'recorder: bag {self.output}: {self._thread.written} of {self.received} '
              'received messages written', file=sys.stderr)
        return error


def main(args=None) -> int:
    return run_node(Recorder, args, name='recorder', fatal_errors=(BagError,), executor='events')


if __name__ == '__main__':
    sys.exit(main())
