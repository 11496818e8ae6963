"""What the nodes share: parameter declaration, QoS, input counters and the spin loop."""
import re
import signal
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.signals import SignalHandlerOptions, uninstall_signal_handlers
from std_msgs.msg import Header
from threadpoolctl import threadpool_limits
import yaml

from g25_dynamics.inputs import REASONS

EXIT_PARAMETER = 2
"""Exit status of a node started with a bad parameter (one fatal log line, no traceback)."""

TIMER_PARAMETERS = {'diagnostics_period_s': 'publish_diagnostics',
                    'publish_period_s': 'publish_life'}
"""A run-time parameter that is a timer's period (s) -> the node method the timer calls."""

RCLPY_PARAMETERS = ('use_sim_time', 'start_type_description_service')
"""Parameters rclpy declares on every node itself."""

QOS_OVERRIDES = 'qos_overrides.'
"""Prefix of the parameters of rclpy's QoS overrides (declared as each subscription is made)."""


def qos_overridable():
    """QoS overriding options of an input subscription: history, depth and reliability can be
    set from parameters (``qos_overrides./TOPIC.subscription.reliability: best_effort``), so a
    best-effort publisher of a reliable contract topic can be matched."""
    return QoSOverridingOptions.with_default_policies()


class LogThrottle:
    """Throttled logging that costs nothing while it holds back: rclpy's
    ``throttle_duration_sec`` looks up the caller's source line (``inspect``, about 0.7 ms)
    on every call, also one it suppresses, so a flood of refused messages cost most of a
    core. ``log(key, ...)`` logs at most once per ``period_s`` (steady time) per key and says
    how many it held back since the last."""

    def __init__(self, logger):
        self.logger, self._last, self._held = logger, {}, {}

    def log(self, key, level, message, period_s):
        """``level``: the name of the logger's method ('warning', 'error')."""
        now = time.monotonic()
        if key in self._last and now - self._last[key] < period_s:
            self._held[key] = self._held.get(key, 0) + 1
            return
        held, self._last[key], self._held[key] = self._held.get(key, 0), now, 0
        getattr(self.logger, level)(
            message + (f' ({held} more since the last such message)' if held else ''))


def diagnostics(node, level, message, values):
    """A ``/diagnostics`` array of ``node``'s one status, stamped with its clock (sim time on
    a bag replay): ``values`` are ``(key, text)`` pairs."""
    status = DiagnosticStatus(level=level, name=node.get_fully_qualified_name(),
                              hardware_id='g25', message=message,
                              values=[KeyValue(key=k, value=v) for k, v in values])
    return DiagnosticArray(header=Header(stamp=node.get_clock().now().to_msg()),
                           status=[status])


def stamp_ns(stamp):
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class ParameterError(SystemExit):
    """A start-up parameter is out of range, of the wrong type or unknown to the node.

    Logged as one FATAL line naming the parameter before it is raised; as a SystemExit
    (status :data:`EXIT_PARAMETER`) it ends an executable without a traceback."""

    def __init__(self, message):
        super().__init__(EXIT_PARAMETER)
        self.message = message


def fatal(node, message):
    """Log ``message`` as FATAL and raise :class:`ParameterError`."""
    node.get_logger().fatal(message)
    raise ParameterError(message)


def _type_name(value):
    return {bool: 'a bool', int: 'an integer', float: 'a double', str: 'a string'}[type(value)]


def declare_parameters(node, table, dynamic=(), check_unknown=True):
    """Declare every parameter of ``table`` with its description and range; return the values.

    A parameter named in ``dynamic`` can be set while the node runs and takes effect at once
    (``node.p``, which the node reads at each use, is updated, and a timer's period in
    :data:`TIMER_PARAMETERS` changed); every other one is read-only, so ``ros2 param set``
    is refused. A start-up value out of range or of the wrong type, or (with
    ``check_unknown``, on the node's last declaration) a parameter given for this node that
    it does not declare, is one FATAL log line and :class:`ParameterError`.
    """
    values = {}
    for name, (default, description, bounds) in table.items():
        writable = name in dynamic
        descriptor = ParameterDescriptor(
            description=description + ('' if writable else ' (read-only: set at start)'),
            read_only=not writable)
        if bounds is not None and isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(bounds[0]), to_value=float(bounds[1]))]
        elif bounds is not None:
            descriptor.integer_range = [IntegerRange(from_value=bounds[0], to_value=bounds[1],
                                                     step=1)]
        given = node._parameter_overrides.get(name)
        try:
            values[name] = node.declare_parameter(name, default, descriptor).value
        except ParameterException as exc:
            shown = given.value if given is not None else '?'
            if given is not None and type(given.value) is not type(default):
                why = f'must be {_type_name(default)}, got {shown!r}'
                if isinstance(default, float) and isinstance(given.value, int):
                    why += f' (write {float(given.value)!r})'
            elif bounds is not None:
                why = f'{shown!r} is outside its range {bounds[0]} to {bounds[1]}'
            else:
                why = f'{shown!r} refused: {exc}'
            fatal(node, f"parameter '{name}' of {node.get_fully_qualified_name()}: {why}")
    if dynamic and not hasattr(node, '_g25_runtime'):
        node._g25_runtime = set()
        node.add_post_set_parameters_callback(lambda params: _apply(node, params))
    if dynamic:
        node._g25_runtime |= set(dynamic) & set(table)
    if check_unknown:
        unknown = sorted(n for n in node_specific_overrides(node)
                         if not node.has_parameter(n) and not n.startswith(QOS_OVERRIDES))
        if unknown:
            fatal(node, f"parameter '{unknown[0]}' given for {node.get_fully_qualified_name()} "
                  'is not one of its parameters' + (f' (nor {", ".join(unknown[1:])})'
                                                    if unknown[1:] else ''))
    return values


def _apply(node, parameters):
    """Post-set callback: a run-time parameter takes effect at once (rclpy has already checked
    its type and range against the descriptor, and refused read-only ones)."""
    for parameter in parameters:
        if parameter.name not in getattr(node, '_g25_runtime', ()):
            continue
        node.p[parameter.name] = parameter.value
        method = TIMER_PARAMETERS.get(parameter.name)
        if method is None:
            continue
        target = getattr(node, method, None)
        for timer in node.timers:
            if target is not None and timer.callback == target:
                timer.timer_period_ns = int(round(parameter.value * 1e9))
                timer.reset()


# -- which parameters were given for one node ---------------------------------------------------

def _ros_args(argv):
    """``(params files, [(node or None, name)])`` of the ``--ros-args`` parts of ``argv``."""
    files, params, inside, i = [], [], False, 0
    while i < len(argv):
        arg = argv[i]
        if arg == '--ros-args':
            inside = True
        elif arg == '--' and inside:
            inside = False
        elif inside and arg == '--params-file' and i + 1 < len(argv):
            files.append(argv[i + 1])
            i += 1
        elif inside and arg in ('-p', '--param') and i + 1 < len(argv):
            target, _, _ = argv[i + 1].partition(':=')
            node, sep, name = target.rpartition(':')
            params.append((node if sep else None, name))
            i += 1
        i += 1
    return files, params


def _flatten(prefix, value):
    if isinstance(value, dict):
        for key, sub in value.items():
            yield from _flatten(f'{prefix}.{key}' if prefix else str(key), sub)
    else:
        yield prefix


def _node_keys(prefix, value):
    """``(node key, parameter names)`` of a params file's (possibly nested) node keys."""
    if not isinstance(value, dict):
        return
    for key, sub in value.items():
        path = f'{prefix}/{key}'.replace('//', '/') if prefix else str(key)
        if key == 'ros__parameters':
            yield prefix, list(_flatten('', sub))
        else:
            yield from _node_keys(path, sub)


def _matches(pattern, fqn):
    """Whether a params-file node key (``/**/name``, ``/ns/*``, ``name``) names ``fqn``."""
    pattern = pattern if pattern.startswith('/') else '/' + pattern
    regex = ''
    for part in pattern.strip('/').split('/'):
        regex += '(/[^/]+)*' if part == '**' else '/[^/]+' if part == '*' else '/' + \
            re.escape(part)
    return re.fullmatch(regex, fqn) is not None


def node_specific_overrides(node, argv=None):
    """Names of the parameters given for ``node`` by name (a params-file key naming it, such as
    ``/**/simulator_node:``, or ``-p simulator_node:name:=value``), not to every node."""
    files, params = _ros_args(sys.argv if argv is None else argv)
    fqn, name = node.get_fully_qualified_name(), node.get_name()
    names = {n for target, n in params if target is not None
             and (target == name or _matches(target, fqn))}
    for path in files:
        try:
            with open(path) as f:
                content = yaml.safe_load(f) or {}
        except (OSError, yaml.YAMLError):
            continue  # rcl itself has refused such a file before any node exists
        for key, listed in _node_keys('', content):
            last = key.rstrip('/').rsplit('/', 1)[-1]
            if last not in ('*', '**') and _matches(key, fqn):
                names.update(listed)
    return names


def global_overrides(argv=None):
    """Names of the parameters given to every node (``-p name:=value``, ``/**:`` keys)."""
    files, params = _ros_args(sys.argv if argv is None else argv)
    names = {n for target, n in params if target is None}
    for path in files:
        try:
            with open(path) as f:
                content = yaml.safe_load(f) or {}
        except (OSError, yaml.YAMLError):
            continue
        for key, listed in _node_keys('', content):
            if key.strip('/') in ('*', '**'):
                names.update(listed)
    return names


def check_unknown_parameters(*nodes):
    """Once every node of the process exists: a QoS override given for a node that it did not
    declare (no such input), or a parameter given to every node that none declares, is one
    FATAL log line and :class:`ParameterError`."""
    for node in nodes:
        for name in sorted(node_specific_overrides(node)):
            if name.startswith(QOS_OVERRIDES) and not node.has_parameter(name):
                fatal(node, f"parameter '{name}' given for {node.get_fully_qualified_name()} "
                      'is not one of its parameters (QoS overrides: history, depth and '
                      'reliability of its input subscriptions)')
    for name in sorted(global_overrides()):
        if not any(node.has_parameter(name) for node in nodes):
            fatal(nodes[0], f"parameter '{name}' given to every node is a parameter of none of "
                  f'{", ".join(n.get_fully_qualified_name() for n in nodes)}')


def qos_profile(spec):
    """The rclpy QoS profile of a :class:`g25_io.contract.QosSpec`."""
    return QoSProfile(
        depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local
                    else DurabilityPolicy.VOLATILE))


class InputStats:
    """Counters of one input topic for ``/diagnostics``."""

    def __init__(self):
        self.received = 0
        self.rejected = dict.fromkeys(REASONS, 0)
        self.window = 0
        self.window_rejected = 0
        self.first_receipt = None
        self.last_receipt = None
        self.last_stamp = None
        """Stamp (``builtin_interfaces/Time``) of the last accepted message, or None."""

    def values(self, prefix, window_s, now):
        rejected = sum(self.rejected.values())
        pairs = [(f'{prefix} rate_hz', f'{self.window / window_s:.1f}'),
                 (f'{prefix} received', str(self.received)),
                 (f'{prefix} rejected', str(rejected))]
        pairs += [(f'{prefix} rejected {reason}', str(n)) for reason, n in self.rejected.items()]
        age = 'never' if self.last_receipt is None else f'{now - self.last_receipt:.3f}'
        pairs.append((f'{prefix} age_s', age))
        pairs.append((f'{prefix} last_stamp_s', 'none' if self.last_stamp is None
                      else f'{stamp_ns(self.last_stamp) * 1e-9:.9f}'))
        self.window = self.window_rejected = 0
        return pairs


def spin(*nodes):
    """Run ``nodes`` on one rclpy EventsExecutor until SIGINT, SIGTERM or shutdown.

    The EventsExecutor takes each message as DDS delivers it, in arrival order, instead of
    rebuilding a wait set of every subscription, timer and service per message: half the CPU
    of the SingleThreadedExecutor at 200 Hz. It is spun once at a time (its ``spin()`` of this
    rclpy does not return on SIGINT). While it spins, SIGINT and SIGTERM only ask the loop
    to end after the callback in progress: rclpy's own handlers would shut the context down
    under that callback, and its publish would fail (a FATAL line on a clean stop). The
    caller then saves and destroys its nodes on a valid context. BLAS runs on one thread
    meanwhile: the per-message linear algebra is tiny, and after each of the simulator's
    occasional refactorizations OpenBLAS's idle worker threads would spin (6 % of a core).

    First, with every node of the process declared, the parameters given that none of them
    takes are refused (:func:`check_unknown_parameters`).
    """
    check_unknown_parameters(*nodes)
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    stop = []
    uninstall_signal_handlers()
    for sig in (signal.SIGINT, signal.SIGTERM):  # and so while the caller saves, too
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    try:
        with threadpool_limits(limits=1, user_api='blas'):
            while rclpy.ok() and not stop:
                try:
                    executor.spin_once(timeout_sec=0.1)
                except RuntimeError:  # the context shut down by another thread
                    if rclpy.ok():
                        raise
    except ExternalShutdownException:
        pass
    finally:
        executor.shutdown()


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def run(factories, args=None, connect=None):
    """The executables' ``main``: rclpy.init, make the nodes (``factories``, in order),
    ``connect(*nodes)`` if given, spin them together, then shut each down (its
    ``shutdown()``, if any: the fatigue node saves) and destroy it. rclpy's own signal handlers are not installed: they would shut the
    context down under whatever runs (:func:`spin`). SIGINT or SIGTERM before the spin (a
    first start compiles) ends the process quietly, status 0; a bad start-up parameter is
    :class:`ParameterError` (exit 2)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _interrupt)
    nodes = []
    try:
        try:
            for make in factories:
                nodes.append(make())
        except KeyboardInterrupt:
            return
        if connect is not None:
            connect(*nodes)
        try:
            spin(*nodes)
        except KeyboardInterrupt:
            pass  # a signal before the spin took them over
        finally:
            for node in nodes:
                if hasattr(node, 'shutdown'):
                    node.shutdown()
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
