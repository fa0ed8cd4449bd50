"""rclpy plumbing shared by every node of the graph: parameters, QoS, stamps, the 1 kHz path.

- :class:`NodeParam` / :func:`declare_parameters`: every parameter declared with a descriptor
  (description, range); invalid values stop the node at start-up with a message naming them;
  :func:`node_params` declares a pure core's parameter table the same way.
- :data:`SAMPLE_QOS` / :data:`STATUS_QOS`: the QoS of the 1 kHz streams and of the status topics.
- :class:`SampleLoop` / :class:`SamplePublisher`: the 1 kHz path. Stock executors deliver only
  ~600-700 callbacks/s here (ENVIRONMENT.md), so one thread per process (:class:`_ProcessLoop`)
  blocks on a wait set holding only the sample-driven subscriptions of all its nodes, takes
  messages directly, runs the rig's clock as one-shot timers and hands messages between nodes of
  the same process without DDS. Services, parameters and status timers stay on the executor.
- :func:`run_node`: the common ``main`` (init, spin, clean shutdown on SIGINT/SIGTERM, exit code 2
  with a clear message on a configuration error).
"""
from __future__ import annotations

import collections
import ctypes
import dataclasses
import faulthandler
import gc
import heapq
import math
import os
import re
import signal
import struct
import sys
import threading
import time
from contextlib import ExitStack
from typing import Any, Callable, Mapping, Sequence

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.callback_groups import CallbackGroup
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.signals import SignalHandlerOptions

from .names import prefix_from_namespace
from .params import ParamSpec as CoreParam

NS_PER_S = 1_000_000_000
SWITCH_INTERVAL_S = 0.0005
"""Longest time a thread holding the GIL makes the 1 kHz loop wait (Python's default: 5 ms)."""

SAMPLE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
"""1 kHz sensor/command streams: reliable on loopback (a lost sample is a gap in the loop, and
lockstep must be lossless); KEEP_LAST 1000 (1 s of samples): a reliable KEEP_LAST writer drops
what a starved reader has not acknowledged once its history is full, so the depth must ride out
a scheduling stall of the reader (100 ms was not enough on a busy 2-core machine)."""

STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
"""Status, diagnostics and the slower flow topics."""


class ConfigurationError(RuntimeError):
    """A node cannot start with its configuration (parameter, params file, data file)."""


@dataclasses.dataclass(frozen=True)
class NodeParam:
    """A node parameter: name, default (its type is the parameter's), description, bounds."""

    name: str
    default: Any
    description: str
    min: float | None = None
    max: float | None = None
    choices: Sequence[str] | None = None
    read_only: bool = True
    kind: type | None = None
    """Type of an optional parameter whose default is None (unset unless given)."""

    def descriptor(self) -> ParameterDescriptor:
        text = self.description
        if self.choices:
            text += f' (one of: {", ".join(self.choices)})'
        desc = ParameterDescriptor(description=text, read_only=self.read_only)
        if self.min is not None or self.max is not None:
            lo = -math.inf if self.min is None else self.min
            hi = math.inf if self.max is None else self.max
            kind = type(self.default) if self.default is not None else self.kind
            if kind is int:
                desc.integer_range = [IntegerRange(from_value=int(max(lo, -2**62)),
                                                   to_value=int(min(hi, 2**62)), step=0)]
            elif kind is float:
                desc.floating_point_range = [FloatingPointRange(
                    from_value=float(max(lo, -sys.float_info.max)),
                    to_value=float(min(hi, sys.float_info.max)), step=0.0)]
        return desc

    def check(self, value) -> str | None:
        """Why ``value`` is invalid for this parameter, or None."""
        if isinstance(value, float) and not math.isfinite(value):
            return f'{self.name} = {value} is not finite'
        if isinstance(value, (list, tuple)):
            bad = [v for v in value if isinstance(v, float) and not math.isfinite(v)]
            if bad:
                return f'{self.name} contains non-finite values {bad}'
        if self.min is not None and isinstance(value, (int, float)) and value < self.min:
            return f'{self.name} = {value} is below its minimum {self.min}'
        if self.max is not None and isinstance(value, (int, float)) and value > self.max:
            return f'{self.name} = {value} is above its maximum {self.max}'
        if self.choices is not None and value not in self.choices:
            return f'{self.name} = {value!r} is not one of {list(self.choices)}'
        return None


def node_params(table: Mapping[str, CoreParam], defaults: Mapping[str, Any],
                runtime: Sequence[str] = ()) -> list[NodeParam]:
    """ROS declarations of a core's parameter table (:mod:`fowt_hil_dynamics.params`), with the
    defaults of its shipped params file; only the names in ``runtime`` may change while running."""
    specs = []
    for name, spec in table.items():
        default = defaults.get(name)
        if spec.kind is list and default is not None:
            default = [float(v) for v in default]
        bounded = spec.kind in (float, int)
        specs.append(NodeParam(name, default, spec.description,
                               min=spec.low if bounded else None,
                               max=spec.high if bounded else None,
                               kind=spec.kind if default is None else None,
                               read_only=name not in runtime))
    return specs


_PARAM_TYPES = {float: Parameter.Type.DOUBLE, int: Parameter.Type.INTEGER,
                str: Parameter.Type.STRING, bool: Parameter.Type.BOOL}


def declare_parameters(node, specs: Sequence[NodeParam]) -> dict[str, Any]:
    """Declare ``specs`` on ``node`` and return their values; raise ConfigurationError naming
    every invalid or wrongly typed one (an out-of-range value given on the command line or in a
    params file is rejected here rather than silently clamped)."""
    problems = []
    values: dict[str, Any] = {}
    for spec in specs:
        initial = spec.default if spec.default is not None else _PARAM_TYPES[spec.kind]
        try:
            value = node.declare_parameter(spec.name, initial, spec.descriptor()).value
        except Exception as exc:  # rclpy raises several types for bad overrides
            problems.append(f'{spec.name}: {exc}')
            continue
        if value is None and spec.default is None:
            values[spec.name] = None
            continue
        expected = type(spec.default) if spec.default is not None else spec.kind
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, expected) and not (
                isinstance(spec.default, (list, tuple)) and isinstance(value, (list, tuple))):
            problems.append(f'{spec.name}: expected {expected.__name__}, got {value!r}')
            continue
        reason = spec.check(value)
        if reason:
            problems.append(reason)
        values[spec.name] = value
    if problems:
        raise ConfigurationError(
            f'node {node.get_fully_qualified_name()}: invalid parameters: ' + '; '.join(problems))
    return values


def turbine_prefix(node) -> str:
    """The ``wtN`` prefix of a per-turbine node from its namespace, or a ConfigurationError."""
    try:
        return prefix_from_namespace(node.get_namespace())
    except ValueError as exc:
        raise ConfigurationError(f'node {node.get_name()}: {exc}') from None


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return stamp.sec * NS_PER_S + stamp.nanosec


_STAMP = struct.Struct('<iI')


def cdr_stamp_ns(data: bytes) -> int:
    """Header stamp (ns) of a serialized message whose first field is a std_msgs/Header (it
    follows the 4-byte CDR encapsulation: int32 sec, uint32 nanosec)."""
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return sec * NS_PER_S + nanosec


def cdr_encoder(msg_type) -> Callable[[Any], bytes]:
    """``msg -> bytes``: a message of ``msg_type`` serialized as DDS carries it (CDR with its
    encapsulation). rclpy's ``serialize_message`` pads the end to a multiple of 8 bytes, which
    strict CDR readers (rosbags) refuse; the result is cut to the type's CDR length, computed by
    the project typestore (``ValueError`` for a type it does not know)."""
    from .bagio import project_typestore  # the recorder's module: rosbags only where needed
    store = project_typestore()
    name = f'{msg_type.__module__.split(".")[0]}/msg/{msg_type.__name__}'
    if name not in store.fielddefs:
        raise ValueError(f'{name} is not in the project typestore: no exact CDR length')
    getsize = store.get_msgdef(name).getsize_cdr

    def encode(msg) -> bytes:
        return serialize_message(msg)[:4 + getsize(0, msg, store)]
    return encode


def set_stamp(stamp, t_ns: int) -> None:
    """Write integer nanoseconds into a builtin_interfaces/Time in place."""
    stamp.sec, stamp.nanosec = divmod(int(t_ns), NS_PER_S)


class _DedicatedGroup(CallbackGroup):
    """Callback group whose entities the executor never waits on: SampleLoop serves them."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


DISPATCH_PARAM = NodeParam(
    'dispatch', 'waitset', '1 kHz path: a dedicated wait-set thread (waitset) or stock executor '
    'subscriptions and timers (executor, the benchmark\'s baseline)',
    choices=('waitset', 'executor'))


PRIORITY_PARAM = NodeParam(
    'realtime_priority', 0, 'SCHED_FIFO priority of the process\'s 1 kHz loop thread (1-99; 0: '
    'normal scheduling). Needs CAP_SYS_NICE or an rtprio limit; without them the node warns and '
    'runs with normal scheduling', min=0, max=99)


def _declared(node, spec: NodeParam):
    """The value of a parameter several parts of a node may ask for, declared on first use."""
    if not node.has_parameter(spec.name):
        declare_parameters(node, [spec])
    return node.get_parameter(spec.name).value


def dispatch_mode(node) -> str:
    """The node's ``dispatch`` parameter."""
    return _declared(node, DISPATCH_PARAM)


class _Subscription:
    """One 1 kHz subscription served by the process's loop thread."""

    __slots__ = ('sub', 'handle', 'callback', 'local_callback', 'raw', 'owner', 'copies',
                 'stamped', 'inbox', 'quiet')

    def __init__(self, sub, callback: Callable, raw: bool, owner: 'SampleLoop',
                 polled: bool = False):
        self.sub = sub
        self.handle = sub.handle
        self.callback = callback
        if raw:  # a raw (recording) subscription gets in-process messages as their CDR bytes
            encode = cdr_encoder(sub.msg_type)
            self.local_callback = lambda msg: callback(encode(msg))
        else:
            self.local_callback = callback
        self.raw = raw
        self.owner = owner
        self.inbox: list | None = [] if polled else None
        """Polled subscriptions: in-process messages kept until the next poll."""
        self.copies: collections.OrderedDict[int, None] = collections.OrderedDict()
        """Stamps delivered in-process whose DDS copy has not been taken yet, oldest first (an
        OrderedDict forgets its oldest in O(1); a dict's first key slows down as it is deleted
        from the front: 2.7 against 0.36 us per stamp once full)."""
        fields = list(sub.msg_type.get_fields_and_field_types().items())
        self.stamped = bool(fields) and fields[0] == ('header', 'std_msgs/Header')
        self.quiet = False
        """Every publisher of the topic is served in-process: the DDS queue holds only copies,
        so it is not waited on but taken in batches (see :meth:`_ProcessLoop._recheck_quiet`)."""

    def expect_copy(self, stamp: int) -> None:
        copies = self.copies
        copies[stamp] = None
        if len(copies) > _MAX_PENDING_COPIES:  # a copy that never came: forget the oldest
            copies.popitem(last=False)

    def take_all(self) -> None:
        """Call back with what a polled subscription kept of the in-process messages, then,
        unless quiet, with every queued DDS message (:meth:`take_dds`)."""
        if self.inbox:
            inbox, self.inbox = self.inbox, []
            local_callback = self.local_callback
            for msg in inbox:
                local_callback(msg)
        if not self.quiet:
            self.take_dds()

    def take_dds(self) -> None:
        """Take every queued DDS message and call back, dropping copies of in-process ones."""
        handle, msg_type, callback = self.handle, self.sub.msg_type, self.callback
        while True:
            if self.copies and self.stamped:
                taken = handle.take_message(msg_type, True)
                if taken is None:
                    return
                stamp = cdr_stamp_ns(taken[0])
                if stamp in self.copies:
                    del self.copies[stamp]
                    continue
                callback(taken[0] if self.raw else deserialize_message(taken[0], msg_type))
            else:
                taken = handle.take_message(msg_type, self.raw)
                if taken is None:
                    return
                callback(taken[0])


_MAX_PENDING_COPIES = 4096

QUIET_RECHECK_NS = 100_000_000
"""How often the loop recounts the publishers of each served topic (~10 us per subscription)."""
QUIET_TAKE_NS = 10_000_000
"""How often the loop takes the DDS queues of quiet subscriptions (~30 messages at 1 kHz with
three in-process readers, ~0.1 ms)."""

_IDLE_WAIT_NS = 200_000_000


class _Timer:
    """A one-shot callback at a monotonic time (ns), run by the loop thread."""

    __slots__ = ('deadline', 'callback', 'owner', 'cancelled')

    def __init__(self, deadline: int, callback: Callable, owner: 'SampleLoop'):
        self.deadline = deadline
        self.callback = callback
        self.owner = owner
        self.cancelled = False

    def cancel(self) -> None:
        self.cancelled = True

    def __lt__(self, other: '_Timer') -> bool:
        return self.deadline < other.deadline


class _ProcessLoop:
    """The one thread of a process (per rclpy context) that serves every node's 1 kHz path.

    It blocks on a wait set holding the 1 kHz subscriptions of all nodes of the process and a
    guard condition, runs one-shot timers (the rig's clock) and delivers in-process messages:
    a :class:`SamplePublisher` hands its message to the subscriptions of the same process
    directly, and they run in this thread, one after the other, after the callback that
    published returns. A sample therefore runs down a turbine's whole chain in one thread when
    its nodes share a process, with no DDS hop and no thread switch; DDS still carries every
    message to the rest of the graph, and the DDS copy a local subscription also receives is
    dropped by its stamp; while every publisher of its topic is served in-process, the
    subscription is not waited on and its copies are taken in batches (see
    :meth:`_recheck_quiet`).
    """

    _instances: dict[int, '_ProcessLoop'] = {}
    _instances_lock = threading.Lock()

    @classmethod
    def of(cls, context) -> '_ProcessLoop':
        with cls._instances_lock:
            loop = cls._instances.get(id(context))
            if loop is None:
                loop = cls._instances[id(context)] = cls(context)
            return loop

    def __init__(self, context):
        self._context = context
        with context.handle:
            self._guard = _rclpy.GuardCondition(context.handle)
        self._lock = threading.Condition()
        self._subs: list[_Subscription] = []
        self._polled: list[_Subscription] = []
        self._local: dict[str, tuple[_Subscription, ...]] = {}
        self._local_publishers: dict[str, int] = {}
        self._owners: set = set()
        self._queue: collections.deque = collections.deque()
        self._timers: list[_Timer] = []
        self._changed = True
        self._priority = 0
        self._applied_priority = 0
        self._priority_logger = None
        self._iteration = 0
        self._thread: threading.Thread | None = None
        self._ident: int | None = None
        self.error: BaseException | None = None

    # --- any thread ----------------------------------------------------------------------------
    def attach(self, owner: 'SampleLoop', entries: list[_Subscription],
               polled: list[_Subscription], priority: int = 0) -> None:
        """Serve ``entries`` from the wait set; ``polled`` only receive in-process messages
        here (their owner takes the DDS ones on its own schedule). The loop thread runs at the
        highest ``priority`` any owner asks for."""
        with self._lock:
            if priority > self._priority:
                self._priority = priority
                self._priority_logger = owner._node.get_logger()
                self._changed = True
            self._owners.add(owner)
            self._subs.extend(entries)
            self._polled.extend(polled)
            self._reindex()
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name='sample_loop',
                                                daemon=True)
                self._thread.start()
        self._guard.trigger_guard_condition()

    def detach(self, owner: 'SampleLoop', timeout: float) -> None:
        """Remove ``owner``'s subscriptions, timers and queued messages; on return none of its
        callbacks runs (unless called from one of them). The last owner stops the thread."""
        with self._lock:
            if owner not in self._owners:
                return
            self._owners.discard(owner)
            self._subs = [e for e in self._subs if e.owner is not owner]
            self._polled = [e for e in self._polled if e.owner is not owner]
            self._reindex()
            for timer in self._timers:
                if timer.owner is owner:
                    timer.cancelled = True
            thread, last = self._thread, not self._owners
            if last:
                self._thread = None
            target = self._iteration + 1  # the iteration running now ends its callback
        self._guard.trigger_guard_condition()
        if thread is None or threading.get_ident() == self._ident:
            return
        if last:
            thread.join(timeout)
            with self._instances_lock:
                if self._instances.get(id(self._context)) is self and not self._owners:
                    del self._instances[id(self._context)]
            return
        with self._lock:
            self._lock.wait_for(lambda: self._iteration >= target or self._thread is None,
                                timeout)

    def _reindex(self) -> None:
        """Index the in-process receivers by topic (a recorder's raw subscriptions too) and
        count the in-process publishers of each topic (those of attached owners)."""
        local: dict[str, list[_Subscription]] = {}
        for entry in (*self._subs, *self._polled):
            local.setdefault(entry.sub.topic_name, []).append(entry)
        self._local = {topic: tuple(entries) for topic, entries in local.items()}
        self._local_publishers = dict(collections.Counter(
            topic for owner in self._owners for topic in owner.publisher_topics))
        self._changed = True

    def publishers_changed(self) -> None:
        """A :class:`SamplePublisher` was made by an attached owner: count it."""
        with self._lock:
            self._reindex()

    def local_subscriptions(self, topic: str) -> tuple[_Subscription, ...]:
        """The subscriptions of ``topic`` served directly."""
        return self._local.get(topic, ())

    def deliver(self, entries: tuple[_Subscription, ...], msg) -> None:
        queue = self._queue
        for entry in entries:
            queue.append((entry, msg))
        if threading.get_ident() != self._ident:
            self._guard.trigger_guard_condition()

    def call_at(self, deadline_ns: int, callback: Callable, owner: 'SampleLoop') -> _Timer:
        timer = _Timer(int(deadline_ns), callback, owner)
        with self._lock:
            if owner not in self._owners:  # stopped (e.g. a periodic timer re-arming itself)
                timer.cancelled = True
                return timer
            heapq.heappush(self._timers, timer)
        if threading.get_ident() != self._ident:
            self._guard.trigger_guard_condition()
        return timer

    # --- the loop thread -----------------------------------------------------------------------
    def _apply_priority(self) -> None:
        """SCHED_FIFO for the loop thread and, one below, for the executor (main) thread: the
        loop needs the GIL, and a normal-priority thread holding it while preempted by other
        processes would stall the loop (priority inversion)."""
        self._applied_priority = self._priority
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self._priority))
            os.sched_setscheduler(threading.main_thread().native_id, os.SCHED_FIFO,
                                  os.sched_param(max(self._priority - 1, 1)))
        except (OSError, AttributeError) as exc:
            self._priority_logger.warning(
                f'1 kHz loop thread: cannot use SCHED_FIFO priority {self._priority} ({exc}); '
                f'running with normal scheduling (grant CAP_SYS_NICE or an rtprio limit)')
        else:
            self._priority_logger.info(f'1 kHz loop thread at SCHED_FIFO priority '
                                       f'{self._priority}')

    def _recheck_quiet(self, entries: list[_Subscription]) -> bool:
        """Mark quiet the stamped subscriptions whose topic has no publisher but in-process
        ones, by both the matched-writer and the graph count (either may lag); True when any
        changed. A quiet subscription is left out of the wait set (no wake-up per copy) and
        its DDS queue is taken every ``QUIET_TAKE_NS`` (copies dropped by stamp; a publisher
        not yet counted is heard that late): a reliable reader's full 1000-deep queue would
        make each publish cost ~11 us more per such reader (41 against 12 us with three)."""
        changed = False
        for entry in entries:
            if not entry.owner._attached:
                continue
            local = self._local_publishers.get(entry.sub.topic_name, 0)
            quiet = bool(local) and entry.stamped and local >= max(
                entry.sub.get_publisher_count(),
                entry.owner._node.count_publishers(entry.sub.topic_name))
            if quiet is not entry.quiet:
                entry.quiet = quiet
                changed = True
                entry.owner._node.get_logger().info(
                    f'{entry.sub.topic_name}: {local} in-process publishers and no other, '
                    f'DDS copies taken in batches' if quiet else
                    f'{entry.sub.topic_name}: taking DDS messages (publishers elsewhere)')
        return changed

    def _drain(self) -> None:
        queue = self._queue
        while queue:
            entry, msg = queue.popleft()
            if not entry.owner._attached:
                continue
            if entry.inbox is not None:
                entry.inbox.append(msg)
            else:
                entry.local_callback(msg)

    def _run(self) -> None:
        self._ident = threading.get_ident()
        _name_os_thread(b'sample_loop')
        context = self._context
        held: dict[int, ExitStack] = {}
        subs: list[_Subscription] = []
        entries: list[_Subscription] = []
        waited: list[_Subscription] = []
        rebuild = False
        next_quiet_take = next_recheck = 0
        wait_set = None
        try:
            with ExitStack() as stack:
                stack.enter_context(context.handle)
                stack.enter_context(self._guard)
                while context.ok():
                    with self._lock:
                        if self._thread is None:
                            break
                        if self._changed:
                            self._changed = False
                            if self._priority != self._applied_priority:
                                self._apply_priority()
                            subs = list(self._subs)
                            current = {id(e) for e in subs}
                            for key in [k for k in held if k not in current]:
                                held.pop(key).close()
                            for entry in subs:
                                if id(entry) not in held:
                                    held[id(entry)] = guard = ExitStack()
                                    guard.enter_context(entry.handle)
                            entries = subs + self._polled
                            rebuild = True
                        timers = self._timers
                        while timers and timers[0].cancelled:
                            heapq.heappop(timers)
                        next_deadline = timers[0].deadline if timers else None
                    if rebuild:
                        rebuild = False
                        waited = [entry for entry in subs if not entry.quiet]
                        wait_set = _rclpy.WaitSet(len(waited), 1, 0, 0, 0, 0, context.handle)
                    if self._queue:
                        timeout = 0
                    elif next_deadline is None:
                        timeout = _IDLE_WAIT_NS
                    else:
                        timeout = min(max(next_deadline - time.monotonic_ns(), 0), _IDLE_WAIT_NS)
                    wait_set.clear_entities()
                    for entry in waited:
                        wait_set.add_subscription(entry.handle)
                    wait_set.add_guard_condition(self._guard)
                    wait_set.wait(timeout)
                    ready = wait_set.get_ready_entities('subscription')
                    if ready:
                        for entry in waited:
                            if entry.handle.pointer in ready and entry.owner._attached:
                                entry.take_all()
                                self._drain()
                    now = time.monotonic_ns()
                    due = []
                    with self._lock:  # the timers due now; those they arm wait for the next turn
                        while timers and timers[0].deadline <= now:
                            due.append(heapq.heappop(timers))
                    for timer in due:
                        if not timer.cancelled:
                            timer.callback()
                            self._drain()
                    self._drain()
                    if now >= next_quiet_take:
                        next_quiet_take = now + QUIET_TAKE_NS
                        if now >= next_recheck:
                            next_recheck = now + QUIET_RECHECK_NS
                            rebuild = self._recheck_quiet(entries) or rebuild
                        for entry in entries:
                            if entry.quiet and entry.owner._attached:
                                entry.take_dds()
                        self._drain()
                    with self._lock:
                        self._iteration += 1
                        self._lock.notify_all()
                for guard in held.values():
                    guard.close()
        except Exception as exc:  # surfaced by run_nodes: a dead 1 kHz path must stop the process
            self.error = exc
            rclpy.logging.get_logger('sample_loop').fatal(f'1 kHz path stopped: {exc!r}')
            context.try_shutdown()
        finally:
            with self._lock:
                self._thread = None
                self._lock.notify_all()


def _name_os_thread(name: bytes) -> None:
    """Name the calling thread for ``top -H`` and ``ps -L`` (Linux prctl PR_SET_NAME)."""
    try:
        ctypes.CDLL(None).prctl(15, ctypes.c_char_p(name[:15]), 0, 0, 0)
    except (OSError, AttributeError):
        pass


GRAPH_RECOUNT_PUBLISHES = 100
"""A :class:`SamplePublisher` with subscribers in its process recounts the topic's subscriptions
in the ROS graph (discovery, ~4 us) every this many publishes (0.1 s at 1 kHz)."""


class SamplePublisher:
    """Publisher of a 1 kHz topic: DDS for the rest of the graph and in-process delivery to the
    subscriptions of the same process (see :class:`_ProcessLoop`). ``publish`` hands the message
    over: the caller must not modify it afterwards (make a new one per sample).

    DDS is skipped only while neither the writer's matched readers nor the subscriptions the
    graph knows (recounted every ``GRAPH_RECOUNT_PUBLISHES``) outnumber the in-process
    subscriptions served directly (a recorder's raw subscription among them, which gets each
    message's CDR bytes from :func:`cdr_encoder`): a reader elsewhere whose match is late or
    miscounted still gets every sample. Each change of that decision is logged with the counts
    behind it."""

    def __init__(self, publisher, loop: _ProcessLoop | None, node):
        self.publisher = publisher
        self.topic_name = publisher.topic_name
        self._loop = loop
        self._node = node
        self._discovered = 0
        self._until_recount = 0
        self._to_dds: bool | None = None

    def publish(self, msg) -> None:
        local = self._loop.local_subscriptions(self.topic_name) if self._loop else ()
        if not local:
            self.publisher.publish(msg)
            return
        self._until_recount -= 1
        if self._until_recount < 0:
            self._until_recount = GRAPH_RECOUNT_PUBLISHES - 1
            self._discovered = self._node.count_subscribers(self.topic_name)
        to_dds = max(self.publisher.get_subscription_count(), self._discovered) > len(local)
        if to_dds is not self._to_dds:
            self._log_decision(to_dds, len(local))
        if to_dds:
            stamp = stamp_to_ns(msg.header.stamp)
            for entry in local:
                entry.expect_copy(stamp)
            self.publisher.publish(msg)
        self._loop.deliver(local, msg)

    def _log_decision(self, to_dds: bool, local: int) -> None:
        self._to_dds = to_dds
        self._node.get_logger().info(
            f'{self.topic_name}: DDS publishing {"on" if to_dds else "off"} '
            f'({self.publisher.get_subscription_count()} matched and {self._discovered} '
            f'discovered readers, {local} served in-process)')


class SampleLoop:
    """A node's share of its process's 1 kHz path.

    ``add_subscription`` creates a subscription whose callback runs in the process's loop thread
    (:class:`_ProcessLoop`) as soon as a message arrives, or, with ``poll_period``, in batches
    every that many seconds (a consumer that needs throughput, not latency, then costs no
    wake-up per message); ``create_publisher`` makes a
    :class:`SamplePublisher`; ``call_at`` runs a callback at a monotonic time (ns) in the same
    thread. Callbacks must be short and must not block. With the node parameter
    ``dispatch:=executor`` subscriptions and publishers are the stock ones served by the node's
    executor (the benchmark's baseline) and ``call_at`` is not available.
    """

    def __init__(self, node):
        self._node = node
        self.dedicated = dispatch_mode(node) == 'waitset'
        self._group = _DedicatedGroup() if self.dedicated else None
        self._loop = _ProcessLoop.of(node.context) if self.dedicated else None
        self._priority = _declared(node, PRIORITY_PARAM)
        self._entries: list[_Subscription] = []
        self._polled: list[_Subscription] = []
        self.publisher_topics: list[str] = []
        """Topics of this node's :class:`SamplePublisher` s, served in-process."""
        self._poll_ns: int | None = None
        self._polling = False
        self._attached = False

    @property
    def error(self) -> BaseException | None:
        return self._loop.error if self._loop is not None else None

    def add_subscription(self, msg_type, topic: str, callback: Callable, qos=SAMPLE_QOS,
                         raw: bool = False, poll_period: float | None = None):
        """Subscribe ``callback`` (message, or serialized bytes when ``raw``); also after
        :meth:`start` (e.g. a recorder discovering topics)."""
        sub = self._node.create_subscription(msg_type, topic, callback, qos,
                                             callback_group=self._group, raw=raw)
        if not self.dedicated:
            return sub
        entry = _Subscription(sub, callback, raw, self, polled=poll_period is not None)
        if poll_period is None:
            self._entries.append(entry)
        else:
            self._polled.append(entry)
            self._poll_ns = min(self._poll_ns or 1 << 62, round(poll_period * 1e9))
        if self._attached:
            self._loop.attach(self, [] if poll_period else [entry], [entry] if poll_period else [])
            self._start_polling()
        return sub

    def _start_polling(self) -> None:
        if self._polled and not self._polling:
            self._polling = True
            self.call_every(self._poll_ns, self.take_now)

    def take_now(self) -> None:
        """Take what the polled subscriptions hold (loop thread, or any thread after stop)."""
        for entry in list(self._polled):
            entry.take_all()

    def create_publisher(self, msg_type, topic: str, qos=SAMPLE_QOS) -> SamplePublisher:
        publisher = SamplePublisher(self._node.create_publisher(msg_type, topic, qos),
                                    self._loop, self._node)
        if self.dedicated:
            self.publisher_topics.append(publisher.topic_name)
            if self._attached:
                self._loop.publishers_changed()
        return publisher

    def call_at(self, deadline_ns: int, callback: Callable) -> _Timer:
        if self._loop is None:
            raise RuntimeError('call_at needs dispatch waitset')
        return self._loop.call_at(deadline_ns, callback, self)

    def call_every(self, period_ns: int, callback: Callable, first_ns: int | None = None) -> None:
        """Run ``callback`` in the loop thread every ``period_ns`` (from ``first_ns``, default
        now) until :meth:`stop`; a late run does not make the next ones come in a burst."""
        due = [time.monotonic_ns() if first_ns is None else first_ns]

        def tick() -> None:
            callback()
            due[0] += period_ns
            self.call_at(max(due[0], time.monotonic_ns()), tick)
        self.call_at(due[0], tick)

    def start(self) -> None:
        if self.dedicated and not self._attached:
            self._attached = True
            self._loop.attach(self, self._entries, self._polled, self._priority)
            self._start_polling()

    def stop(self, timeout: float = 2.0) -> None:
        if self._attached:
            self._attached = False
            self._polling = False
            self._loop.detach(self, timeout)


def _one_line(text) -> str:
    """``text`` with its line breaks and runs of blanks folded into single spaces."""
    return ' '.join(str(text).split())


def _ros_arguments_problem(argv: Sequence[str], exc: Exception) -> str:
    """What rclpy.init refused in ``argv``, in one line: a params file that does not exist or is
    not valid YAML by name, else rcl's own message without its source locations."""
    import yaml
    for i, arg in enumerate(argv[:-1]):
        if arg != '--params-file':
            continue
        path = argv[i + 1]
        try:
            with open(path) as handle:
                yaml.safe_load(handle)
        except FileNotFoundError:
            return f'params file {path} does not exist'
        except OSError as err:
            return f'params file {path} cannot be read ({err.strerror or err})'
        except yaml.YAMLError as err:
            mark = getattr(err, 'problem_mark', None)
            where = f'line {mark.line + 1}, column {mark.column + 1}: ' if mark else ''
            problem = getattr(err, 'problem', None) or _one_line(err)
            return f'params file {path} is not valid YAML ({where}{problem})'
    text = re.sub(r',? at /\S+:\d+', '', _one_line(exc))
    return f'invalid ROS arguments: {text}'


EXIT_DEADLINE_S = 4.0
"""s from the end of the spin to the end of the process: within the 5 s a supervisor (the farm
runner, ``ros2 launch``) gives SIGINT before it escalates."""


def run_node(factory: Callable[[], Any], args=None, exit_deadline: float = EXIT_DEADLINE_S) -> int:
    """Standard ``main`` of one node: :func:`run_nodes` with a single factory."""
    return run_nodes([factory], args, exit_deadline)


def run_nodes(factories: Sequence[Callable[[], Any]], args=None,
              exit_deadline: float = EXIT_DEADLINE_S) -> int:
    """Create nodes in one process, spin them on one executor, shut down cleanly.

    SIGINT and SIGTERM end the spin; each node's ``shutdown()`` (if any: stop its own threads)
    and then its ``sample_loop`` (if any) stop while the context is still valid, then the nodes
    and the context go down, so no thread ever publishes into a dead context. A process still
    alive ``exit_deadline`` seconds after the spin ended (a hang in shutdown, e.g. in the DDS
    layer) writes every thread's stack to its log and exits with code 1 (:mod:`faulthandler`). A
    :class:`ConfigurationError` in a factory is logged as one line naming the problem and gives
    exit code 2, as do ROS arguments rclpy refuses (a params file that does not exist or does not
    parse); a dead 1 kHz thread gives exit code 1.
    """
    argv = list(sys.argv if args is None else args)
    faulthandler.enable()  # on SIGABRT (before SIGKILL) or a crash: every thread's stack to the log
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except _rclpy.RCLError as exc:
        sys.stderr.write(f'[FATAL] {os.path.basename(argv[0]) if argv else "node"}: '
                         f'{_ros_arguments_problem(argv, exc)}\n')
        return 2
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    stop = threading.Event()

    def on_signal(signum, frame):
        stop.set()
    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    nodes = []
    code = 0
    try:
        executor = SingleThreadedExecutor()
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
        # The start-up objects (modules, nodes, models) live as long as the process: out of the
        # collector's sight, a full collection no longer walks them all and stalls the 1 kHz
        # loop for tens of milliseconds (measured 70 ms before).
        gc.collect()
        gc.freeze()
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except ConfigurationError as exc:
        sys.stderr.write(f'[FATAL] {_one_line(exc)}\n')
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # armed to the end of the process (interpreter exit included), never cancelled
        faulthandler.dump_traceback_later(exit_deadline, exit=True)
        for node in reversed(nodes):
            shutdown = getattr(node, 'shutdown', None)
            if shutdown is not None:
                shutdown()
            loop = getattr(node, 'sample_loop', None)
            if loop is not None:
                loop.stop()  # idempotent: a node's shutdown() may have stopped it already
                if loop.error is not None:
                    code = 1
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code


class DiagnosticsReporter:
    """Publishes one node's health on ``/diagnostics`` at 1 Hz (diagnostic_msgs/DiagnosticArray).

    ``probe()`` returns ``(level, message, values)`` with a DiagnosticStatus level byte, a short
    text and a mapping of counters; it runs on the executor thread.
    """

    def __init__(self, node, name: str, probe: Callable[[], tuple], period: float = 1.0):
        self._node = node
        self._probe = probe
        self._name = f'{node.get_namespace().rstrip("/")}/{name}'.lstrip('/')
        self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', STATUS_QOS)
        node.create_timer(period, self._publish)

    def _publish(self) -> None:
        level, message, values = self._probe()
        status = DiagnosticStatus(level=level, name=self._name, message=message,
                                  hardware_id=self._node.get_fully_qualified_name())
        status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(array)
