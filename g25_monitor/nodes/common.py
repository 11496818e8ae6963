"""What the nodes share: parameter declaration, QoS, input counters and the spin loop."""
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header
from threadpoolctl import threadpool_limits

from g25_dynamics.inputs import REASONS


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


def declare_parameters(node, table):
    """Declare every parameter of ``table`` with its description and range; return the values."""
    values = {}
    for name, (default, description, bounds) in table.items():
        descriptor = ParameterDescriptor(description=description)
        if bounds is not None and isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(bounds[0]), to_value=float(bounds[1]))]
        elif bounds is not None:
            descriptor.integer_range = [IntegerRange(from_value=bounds[0], to_value=bounds[1],
                                                     step=1)]
        values[name] = node.declare_parameter(name, default, descriptor).value
    return values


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
    of the SingleThreadedExecutor at 200 Hz. Its ``spin()`` of this rclpy does not return on
    SIGINT, so it is spun once at a time while the context is valid. BLAS runs on one thread
    meanwhile: the per-message linear algebra is tiny, and after each of the simulator's
    occasional refactorizations OpenBLAS's idle worker threads would spin (6 % of a core).
    """
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    try:
        with threadpool_limits(limits=1, user_api='blas'):
            while rclpy.ok():
                executor.spin_once(timeout_sec=1.0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
