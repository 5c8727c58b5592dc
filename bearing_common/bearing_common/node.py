"""Node helpers every executable of the suite uses: parameters, start/stop, exit codes.

One way to declare a parameter: each node lists its parameters as a table of :class:`Param`
(name, default, description with unit, range, read-only flag, choices) and declares them
with :func:`declare_all` (:func:`declare` for one), so ``ros2 param describe``, the
validation and the docs tables (held against the declared defaults by
``tests/test_parameter_docs.py``) come from one place. One error type for a bad one
(:class:`~bearing_common.errors.ParameterError`), one text for rclpy's own parameter
exceptions (:func:`parameter_error_text`), one start/spin/stop path (:func:`run_node`)
with the exit codes the README promises:

* 0 -- stopped cleanly (Ctrl-C, SIGTERM, or the node finished its job);
* 2 -- bad parameter or argument (one line naming it and what is allowed);
* 1 -- runtime failure (a message, or a traceback for the unexpected).

:func:`run_node` installs its own SIGINT/SIGTERM handlers instead of rclpy's: rclpy's
handler shuts the context down at once, from inside whatever callback is running, so a
timer that publishes at that moment raises from rcl ("Unable to convert call argument",
``RCLError``) and the process exits 1 with a traceback. Here a signal only sets a flag;
the executor finishes the callback it is in, the loop ends, the node drains and is
destroyed, and only then is the context shut down.
"""

from __future__ import annotations

import difflib
import faulthandler
import importlib
import math
import re
import signal
import sys
import threading
import traceback
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Tuple

from .errors import ParameterError

__all__ = ['ParameterError', 'MessageTypeError', 'Param', 'declare', 'declare_all', 'defaults',
           'parameter_error_text',
           'import_message_type', 'stamp_to_ns', 'ns_to_stamp', 'stamp_to_seconds',
           'seconds_to_stamp', 'refuse_unknown_parameters', 'bearing_parameter', 'matched_text',
           'match_logging', 'matched_policies', 'match_offered_qos', 'run_node']


class MessageTypeError(ValueError):
    """A message type name cannot be resolved to an installed Python class."""


# ---------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class Param:
    """One node parameter, as :func:`declare` takes it.

    Attributes
    ----------
    name : str
    default
        Default value; its type is the parameter's type (``['']`` for a string list that
        is empty by default: ``[]`` has no type in ROS 2 parameters).
    description : str
        What the parameter is, with its unit (``ros2 param describe`` shows it).
    lo, hi : number, optional
        Inclusive range of a number.
    read_only : bool
        False only for parameters the node takes at run time.
    choices : tuple of str, optional
        The allowed values of a string parameter.
    """

    name: str
    default: Any
    description: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    read_only: bool = True
    choices: Optional[Tuple[str, ...]] = None


def declare_all(node, params: Iterable[Param],
                defaults: Optional[Mapping[str, Any]] = None) -> dict:
    """Declare every parameter of the table ``params`` on ``node`` (:func:`declare`).

    Parameters
    ----------
    node : rclpy.node.Node
    params : iterable of Param
    defaults : mapping, optional
        Defaults known only at run time (the player's ``bag``, from its first argument),
        by name; they replace the table's.

    Returns
    -------
    dict
        ``{name: value}`` in the order of the table.

    Raises
    ------
    ParameterError
        For the first refused value, naming it (see :func:`declare`).
    """
    given = dict(defaults or {})
    return {p.name: declare(node, p.name, given.get(p.name, p.default), p.description, p.lo, p.hi,
                            read_only=p.read_only, choices=p.choices) for p in params}


def defaults(params: Iterable[Param]) -> dict:
    """``{name: default}`` of a parameter table (what a node runs with when given nothing)."""
    return {p.name: p.default for p in params}


def declare(node, name: str, default, description: str, lo=None, hi=None, read_only=True,
            choices=None):
    """Declare a parameter with a description and (for numbers) a range; return its value.

    Parameters
    ----------
    node : rclpy.node.Node
    name : str
    default
        Default value; its type is the parameter's type.
    description : str
        What the parameter is, with its unit.
    lo, hi : number, optional
        Allowed range (inclusive), enforced by rclpy and named in the error.
    read_only : bool
        False for parameters that may change at run time.
    choices : sequence of str, optional
        The allowed values of a string parameter.

    Raises
    ------
    ParameterError
        Naming the parameter, the value given and what is allowed.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import (
        InvalidParameterTypeException,
        InvalidParameterValueException,
        ParameterUninitializedException,
    )
    d = ParameterDescriptor(description=description, read_only=read_only)
    rng = ''
    if lo is not None:
        if isinstance(default, bool):
            pass
        elif isinstance(default, int):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        else:
            d.floating_point_range = [
                FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
        rng = f' (allowed: {lo} .. {hi})'
    if choices:
        d.additional_constraints = 'one of: ' + ', '.join(choices)
    try:
        param = node.declare_parameter(name, default, d)
        if param.type_ == param.Type.NOT_SET:     # an empty list override ([]) has no type
            raise ParameterUninitializedException(name)
        value = param.value
    except InvalidParameterValueException:
        given = _override(node, name)
        raise ParameterError(
            f'parameter {name!r} = {given!r} is not valid{rng}: {description}') from None
    except InvalidParameterTypeException as exc:
        text = parameter_error_text(exc)          # "... is of type integer; it
                                                  # must be double (write 2.0)"
        if text == str(exc):
            text = (f'parameter {name!r} has the wrong type ({exc}); expected '
                    f'{type(default).__name__} like {default!r}')
        raise ParameterError(f'{text}: {description}') from None
    except ParameterUninitializedException:
        raise ParameterError(_no_value_text(name, default)) from None
    if isinstance(value, float) and not math.isfinite(value):
        raise ParameterError(f'parameter {name!r} = {value!r}: give a finite number{rng}')
    if isinstance(value, (list, tuple)) and any(
            isinstance(v, float) and not math.isfinite(v) for v in value):
        raise ParameterError(f'parameter {name!r} = {list(value)!r}: every entry must be a '
                             'finite number')
    if choices and value not in choices:
        raise ParameterError(f'parameter {name!r} = {value!r} is not one of {", ".join(choices)}')
    return value


def _override(node, name: str):
    p = node._parameter_overrides.get(name)   # what the user gave (command line / params file)
    return p.value if p is not None else None


def parameter_error_text(exc) -> str:
    """A readable one-line text for one of rclpy's parameter exceptions.

    Names the parameter and says what to give instead: an out-of-range value, a value of
    the wrong type (``-p rate:=2`` for a double needs ``2.0``), and an empty list (``[]``
    has no type in ROS 2 parameters, so rclpy leaves the parameter "not initialized").
    """
    from rclpy.exceptions import InvalidParameterTypeException, ParameterUninitializedException
    text = str(exc)
    if isinstance(exc, ParameterUninitializedException):
        m = re.search(r"parameter '([^']*)'", text)
        return _no_value_text(m.group(1) if m else text.rsplit(': ', 1)[-1], None)
    if isinstance(exc, InvalidParameterTypeException):
        m = re.search(r"parameter '([^']*)' to '(.*)' of type '(\w+)', expecting type "
                      r"'(?:Type\.)?(\w+)'", text)
        if m:
            name, value, given, wanted = m.groups()
            hint = ''
            if wanted == 'DOUBLE' and given == 'INTEGER':
                hint = f' (write {value}.0)'
            elif wanted.endswith('_ARRAY') and not given.endswith('_ARRAY'):
                hint = f' (a list: -p "{name}:=[{value}]")'
            return (f"parameter '{name}' = {value!r} is of type {given.lower()}; it must be "
                    f"{wanted.lower().replace('_', ' ')}{hint}")
    m = re.search(r'Reason: (.*): (\w+)$', text)
    if m:
        return f"parameter '{m.group(2)}': {m.group(1)}; give a value inside the range"
    return text


def _no_value_text(name: str, default) -> str:
    like = f'; leave it out for the default {default!r}' if default is not None else \
        '; leave it out for its default'
    return (f"parameter '{name}' has no value: an empty list ([]) has no type in ROS 2 "
            f"parameters, so it cannot be given on the command line or in a params file. Give at "
            f'least one entry, e.g. -p "{name}:=[a, b]"{like}')


def unknown_parameters(node) -> list:
    """Overrides given to ``node`` (command line, params file) that it never declared,
    each with the nearest declared name (or None)."""
    declared = set(node._parameters)
    out = []
    for name in sorted(set(node._parameter_overrides) - declared):
        near = difflib.get_close_matches(name, sorted(declared), n=1)
        out.append((name, near[0] if near else None))
    return out


def refuse_unknown_parameters(node) -> None:
    """Raise :class:`ParameterError` naming every override ``node`` did not declare, with the
    nearest declared name. :func:`run_node` calls it after construction; a node with a slow
    start (a model warm-up) calls it right after its declarations, so a typo is refused at once."""
    unknown = unknown_parameters(node)
    if unknown:
        raise ParameterError('unknown parameter(s): ' + '; '.join(
            f'{n!r}' + (f' (did you mean {near!r}?)' if near else '') for n, near in unknown)
            + f'; {node.get_name()} declares: {", ".join(sorted(node._parameters))}')


def bearing_parameter(name: str, catalog_file: str = ''):
    """The catalog entry a node's ``bearing`` parameter names, from the shipped catalog and the
    user catalog its ``catalog_file`` parameter gives ('' = none).

    Raises
    ------
    ParameterError
        Naming both parameters and what the catalog has (unknown name, unreadable or bad file).
    """
    from .catalog import CatalogError, load_bearing
    try:
        return load_bearing(name, extra_catalog=catalog_file or None)
    except CatalogError as exc:
        raise ParameterError(f"parameter 'bearing' / 'catalog_file': {exc}") from None


# ---------------------------------------------------------------------------- messages
def import_message_type(type_name: str):
    """The Python class of ``pkg/msg/Type`` (imports ``pkg.msg``, returns attribute ``Type``).

    Raises
    ------
    MessageTypeError
        When the name is malformed or the package is not installed.
    """
    parts = type_name.split('/')
    if len(parts) != 3:
        raise MessageTypeError(f'message type {type_name!r} is not of the form pkg/msg/Type')
    pkg, kind, name = parts
    try:
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ImportError, AttributeError):
        raise MessageTypeError(f'message type {type_name} is not installed (no Python module '
                               f'{pkg}.{kind} with {name}); build/source the package that '
                               'defines it') from None


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(t_ns: int, stamp=None):
    """Integer nanoseconds -> builtin_interfaces/Time (filled in place when ``stamp`` is given)."""
    if stamp is None:
        from builtin_interfaces.msg import Time
        stamp = Time()
    stamp.sec, stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    return stamp


def stamp_to_seconds(stamp) -> float:
    """builtin_interfaces/Time -> seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


def seconds_to_stamp(t_s: float, stamp=None):
    """Seconds -> builtin_interfaces/Time, rounded to the nearest nanosecond.

    The whole seconds are split off first, so an epoch time keeps the nanoseconds its
    float carries (``t_s * 1e9`` would round to 256 ns there).
    """
    sec = math.floor(t_s)
    nsec = int(round((t_s - sec) * 1e9))
    return ns_to_stamp(int(sec) * 1_000_000_000 + nsec, stamp)


# ---------------------------------------------------------------------------- matching
def matched_text(topic: str, count: Optional[int] = None) -> str:
    """The line :func:`match_logging` logs for the fully qualified ``topic``; without ``count``
    the part before the number, which is what a waiting launcher or test looks for."""
    return f'{topic}: matched' + ('' if count is None else f' {count} publisher(s)')


def match_logging(node, topic: str):
    """Event callbacks for a subscription to ``topic`` that log each change of its matched
    publishers (this side of the match), e.g. ``/rig1/accel/uniaxial: matched 1 publisher(s)``.

    A DDS publisher sees a new subscription before the subscription has matched the
    publisher; until it has, a volatile subscription drops what it is sent. A publisher
    that starts its stream on "a subscriber is there" (the simulation's
    ``start_after_subscribers``, the player's ``wait_for_subscribers``) can therefore lose
    its first messages to a subscriber started just before it, under load for hundreds of
    ms. This line is the subscriber's own word that it is ready: start the source after it
    (docs/rig.md, "Starting a lossless consumer").

    Pass the result as ``event_callbacks=`` to ``create_subscription``.
    """
    from rclpy.event_handler import SubscriptionEventCallbacks
    name = node.resolve_topic_name(topic)
    logger = node.get_logger()

    def on_matched(info) -> None:
        logger.info(matched_text(name, info.current_count))
    return SubscriptionEventCallbacks(matched=on_matched)


# ---------------------------------------------------------------------------- QoS
def _policy_name(policy) -> str:
    """'reliable', 'best_effort', 'transient_local', ... of an rclpy policy enum or a rosbag2
    name."""
    return (policy if isinstance(policy, str) else policy.name).lower()


def _policy_of(offer, key: str):
    return offer[key] if isinstance(offer, dict) else getattr(offer, key)


def matched_policies(offers: Iterable) -> Tuple[str, str]:
    """The reliability and durability that match every offered QoS of a topic.

    Parameters
    ----------
    offers : iterable of rclpy.qos.QoSProfile or dict
        The publishers' offered profiles: from the graph
        (``get_publishers_info_by_topic(...)[i].qos_profile``) or as a bag records them
        (rosbag2 ``offered_qos_profiles`` dicts, policy names in lower case).

    Returns
    -------
    (reliability, durability) : (str, str)
        ``'best_effort'`` when any offer is best effort, else ``'reliable'`` (a live
        publisher reports one of the two; a recorded ``system_default`` or ``unknown`` counts
        as reliable); ``'transient_local'`` when every offer is (then a late subscriber gets
        the publishers' history, e.g. a latched ``bearing_health``), else ``'volatile'``
        (also for no offer at all).
    """
    offers = list(offers)
    rel = [_policy_name(_policy_of(o, 'reliability')) for o in offers]
    dur = [_policy_name(_policy_of(o, 'durability')) for o in offers]
    return ('best_effort' if 'best_effort' in rel else 'reliable',
            'transient_local' if dur and all(d == 'transient_local' for d in dur) else 'volatile')


def match_offered_qos(offers: Iterable, depth: int):
    """The keep-last QoS profile of ``depth`` that matches the offered QoS ``offers``.

    Used for a subscription to a topic's publishers (the recorder) and for a publisher that
    stands in for the recorded ones (the player): see :func:`matched_policies`.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    reliability, durability = matched_policies(offers)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                      reliability=ReliabilityPolicy.RELIABLE if reliability == 'reliable'
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL
                                  if durability == 'transient_local'
                                  else DurabilityPolicy.VOLATILE))


# ---------------------------------------------------------------------------- start / stop
def _stop_event() -> threading.Event:
    """SIGINT/SIGTERM set the returned event; a second signal raises KeyboardInterrupt
    (to cut a long drain short). SIGUSR1 writes every thread's Python stack to stderr and
    the node goes on (``kill -USR1 <pid>``: where a node that does not stop is stuck)."""
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    stop = threading.Event()

    def handler(signum, frame):
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    return stop


def _finished(node) -> bool:
    f = getattr(node, 'finished', None)
    if f is None:
        return False
    return f.is_set() if hasattr(f, 'is_set') else bool(f())


def run_node(make_node: Callable, args: Optional[Sequence[str]] = None, *, name: str,
             positional: int = 0, fatal_errors: tuple = (), executor: str = 'single') -> int:
    """Initialise rclpy, build one node, spin it until a stop, shut down; return the exit code.

    Parameters
    ----------
    make_node : callable
        The node class (or a factory). Called with no argument, or, with
        ``positional`` > 0, with the list of non-ROS command-line arguments.
    args : sequence of str, optional
        Command line (default ``sys.argv``).
    name : str
        Executable name for messages.
    positional : int
        How many positional arguments the executable takes (the player: 1, its bag path);
        ``make_node`` is then called with the list of them. More, and any option that is
        not a ROS argument, are refused with exit 2 (a misspelt ``--ros-args`` would
        silently leave every parameter at its default).
    fatal_errors : tuple of exception types
        Domain errors whose message is enough (e.g. ``BagError``): reported as one line,
        exit 1, no traceback.
    executor : {'single', 'events'}
        ``'single'``: rclpy's SingleThreadedExecutor, which rebuilds its wait set in Python
        on every wake-up (~0.7 ms of a core per wake-up on this machine). ``'events'``:
        ``rclpy.experimental.EventsExecutor`` (rclpy >= 7.1, an event queue in C++), about
        half the CPU per wake-up: for nodes woken hundreds of times per second (the rig
        nodes, docs/fleet.md). Both run callbacks one at a time in this thread.

    The node may offer four hooks:

    * ``start()``: called once every parameter was accepted (also the check for unknown
      names, which needs the constructed node), before spinning: work with side effects
      (create a bag, start a playback thread) belongs here, not in the constructor;
    * ``finished``: an Event (or a callable) that ends spinning when set (the player at
      the end of its bag);
    * ``on_stop(executor) -> str or None``: called once after spinning ends and before the
      node is destroyed, with the executor still usable (drain queues, close files);
      returns an error text for exit 1, or None;
    * ``failure_text(exc) -> str``: the message for a runtime failure raised in a
      callback (e.g. the model diverged), instead of a traceback.

    Returns
    -------
    int
        0 clean stop, 2 bad parameter or argument, 1 runtime failure.
    """
    import rclpy
    from rclpy._rclpy_pybind11 import RCLError
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv if args is None else args)
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as exc:
        print(f'[{name}] invalid command-line arguments: {_first_line(exc)}. ROS arguments are '
              "'--ros-args -p name:=value' and '--ros-args --params-file <existing file>'",
              file=sys.stderr, flush=True)
        return 2
    stop = _stop_event()
    logger = rclpy.logging.get_logger(name)
    rest = remove_ros_args(argv)[1:]
    bad = _argument_error(rest, int(positional))
    if bad:
        logger.fatal(bad)
        rclpy.try_shutdown()
        return 2
    kind, executor = executor, None
    node = None
    code = 0
    try:
        node = make_node(rest) if positional else make_node()
        refuse_unknown_parameters(node)
        executor = _make_executor(kind)
        executor.add_node(node)
        start = getattr(node, 'start', None)
        if start is not None:
            start()
        while not stop.is_set() and not _finished(node) and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except ParameterError as exc:
        logger.fatal(str(exc))
        code = 2
    except ParameterException as exc:
        logger.fatal(parameter_error_text(exc))
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except fatal_errors as exc:
        logger.fatal(str(exc))
        code = 1
    except Exception as exc:  # noqa: BLE001 -- any other failure: message, exit 1
        text = getattr(node, 'failure_text', None)
        logger.fatal(text(exc) if text is not None else
                     f'{type(exc).__name__}: {exc}\n{traceback.format_exc()}')
        code = 1
    finally:
        if node is not None:
            code = _on_stop(node, executor, logger, code)
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def _make_executor(kind: str):
    """The executor ``kind`` of :func:`run_node` names."""
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if kind != 'single':
        raise ValueError(f"run_node: executor must be 'single' or 'events', got {kind!r}")
    from rclpy.executors import SingleThreadedExecutor
    return SingleThreadedExecutor()


def _argument_error(rest: Sequence[str], positional: int) -> Optional[str]:
    """Why the non-ROS arguments ``rest`` are refused (None if they are fine).

    Options (``-x``, ``--x``) are never taken: a misspelt ``--ros-args`` (``--ros-arg``,
    ``-ros-args``) would otherwise leave every parameter after it at its default.
    """
    opts = [r for r in rest if r.startswith('-') and r != '-']
    if opts:
        near = difflib.get_close_matches(opts[0], ['--ros-args', '--params-file'], n=1, cutoff=0.6)
        hint = f' (did you mean {near[0]!r}?)' if near else ''
        return (f'unknown option {opts[0]}{hint}; ROS arguments go after --ros-args: '
                '-p name:=value, --params-file FILE, -r from:=to')
    if len(rest) > positional:
        extra = ' '.join(rest[positional:])
        takes = f'takes {positional} argument(s)' if positional else 'takes no argument'
        return (f'unexpected argument(s) {extra}: this executable {takes}; parameters go after '
                '--ros-args as -p name:=value')
    return None


def _on_stop(node, executor, logger, code: int) -> int:
    """The node's ``on_stop`` hook, also after a failure (a recorder must close its bag)."""
    hook = getattr(node, 'on_stop', None)
    if hook is None:
        return code
    try:
        err = hook(executor)
    except KeyboardInterrupt:
        return code
    if err:
        logger.error(str(err))
        return code or 1
    return code


def _first_line(exc) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
