"""``simulator_node``: the gangway simulator on the ROS 2 graph (docs/INTERFACE.md).

Subscribes ``deck/imu``, ``gangway/joint_commands`` and ``wind``; for every deck sample (or at
``output_rate_hz``) publishes ``g25/tip_deflection`` and ``g25/base_stress`` stamped with the
sample's stamp. What happens to each message is the stream rule,
:class:`g25_dynamics.stream.GangwayStream`, the code the offline replay runs; this node only
turns messages into input rows, publishes and reports.

With ``g25/measured/base_strain`` present it also reports, in ``/diagnostics``, the residual
between the model's base strain (its base stress over E) and the measured one, and the first
vertical mode identified from the measured strain every ``mode_tracking_period_s`` in a
process beside the node, with its drift from the model's (:mod:`g25_dynamics.tracking`); a
drift below -``mode_drift_threshold`` is a WARN. The measured strain changes no output.
"""
import bisect
import dataclasses
import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header

from g25_dynamics import envelope, inputs, kernel, tracking
from g25_dynamics.inputs import joint_ranges
from g25_dynamics.simulator import Response, SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_dynamics.transitions import prepare_transitions
from g25_io import contract
from g25_io.params_file import load_params
from g25_monitor.nodes.common import (InputStats, LogThrottle, declare_parameters, diagnostics,
                                     fatal, qos_profile, qos_overridable, run, stamp_ns)
from g25_monitor.nodes.sample_gaps import SampleGaps
from g25_monitor.nodes.worker import Worker

CALLBACK_BINS_MS = np.geomspace(1e-3, 1e4, 281)
"""Edges of the deck callback time histogram since start (ms): 1 us to 10 s, 4 % per bin."""

CONFIG_FIELDS = {('newmark_' if f.name in ('beta', 'gamma') else '') + f.name: f.name
                 for f in dataclasses.fields(SimulatorConfig)}
"""Parameter name -> the :class:`SimulatorConfig` field it sets (and takes its default from)."""

QUIET_S = 0.4
"""Wall time without a deck sample after which the samples still waiting are applied (s)."""

FROM_CONFIG = object()
"""Default of a parameter in CONFIG_FIELDS: the field's default in :class:`SimulatorConfig`."""

# name: (default, description, (min, max), a joint of joint_ranges (its range) or None).
# params_file is declared first; the joint ranges come from the gangway file it names.
PARAMETERS = {
    'params_file': ('', 'gangway parameter file (schema of config/g25.yaml); empty: the '
                    'bundled config/g25.yaml', None),
    'initial_luff_rad': (0.0, 'luff angle held before the first joint command (rad, + raises '
                         'the tip)', 'luff'),
    'initial_slew_rad': (0.0, 'slew angle held before the first joint command (rad)',
                         (-math.pi, math.pi)),
    'initial_telescope_m': (25.0, 'gangway length held before the first joint command (m, '
                            'hinge to tip)', 'telescope'),
    'wind_x_m_s': (0.0, 'constant wind in deck x (m/s) until a wind message arrives',
                   (-60.0, 60.0)),
    'wind_y_m_s': (0.0, 'constant wind in deck y (m/s) until a wind message arrives',
                   (-60.0, 60.0)),
    'wind_z_m_s': (0.0, 'constant wind in deck z (m/s) until a wind message arrives',
                   (-60.0, 60.0)),
    'reorder_window_s': (0.2, 'deck samples wait this much stamp time for late joint commands '
                         'and wind, so that those apply in stamp order (s); outputs come that '
                         'much later', (0.0, 10.0)),
    'max_reorder_window_s': (10.0, 'after an input that arrived behind later deck samples the '
                             'reorder window grows to reorder_window_s plus its lag, up to this '
                             '(s): a node that falls behind gets each topic as late as its queue '
                             'is deep',
                             (0.0, 60.0)),
    'max_future_s': (5.0, 'an input stamped more than this after the node clock (ROS time, s) '
                     'is refused as stamp_future', (0.01, 86400.0)),
    'max_gap_s': (5.0, 'a longer interval between deck samples (stamp time, s) ends a record: '
                  'the dynamics restart at the pose and in the motion commanded', (0.01, 3600.0)),
    'output_rate_hz': (0.0, 'rate of tip deflection and base stress in stamp time (Hz); 0: one '
                       'output per deck sample', (0.0, 1000.0)),
    'time_step_s': (FROM_CONFIG, 'internal Newmark time step (s)', (1e-4, 0.02)),
    'newmark_beta': (FROM_CONFIG, 'Newmark beta (0.25: average acceleration)', (0.0, 0.5)),
    'newmark_gamma': (FROM_CONFIG, 'Newmark gamma', (0.5, 1.0)),
    'vertical_modes': (FROM_CONFIG, 'modes kept in the vertical plane', (1, 40)),
    'horizontal_modes': (FROM_CONFIG, 'modes kept in the horizontal plane (bending and torsion)',
                         (1, 40)),
    'length_spacing_m': (FROM_CONFIG, 'spacing of the precomputed gangway-length grid (m)',
                         (0.01, 1.0)),
    'dead_weight': (FROM_CONFIG, 'include gravity: outputs are total, not only dynamic, values',
                    None),
    'luff_drive': (FROM_CONFIG, "'kinematic' (follow the commanded luff) or 'torque' (driven "
                   'by the luff effort)', None),
    'slew_drive': (FROM_CONFIG, "'kinematic' (follow the commanded slew) or 'torque' (driven "
                   'by the slew effort)', None),
    'speed_resolution_m_s': (FROM_CONFIG, 'telescope speed step at which the system matrices '
                             'are refactorized (m/s)', (0.001, 1.0)),
    'wind_resolution_m_s': (FROM_CONFIG, 'wind speed step at which the aerodynamic damping is '
                            'refactorized (m/s)', (0.01, 10.0)),
    'max_wind_m_s': (FROM_CONFIG, 'wind normal to the boom above this damps as at this speed '
                     '(its drag load stays exact) (m/s)', (1.0, 200.0)),
    'wind_drag': (FROM_CONFIG, "'linear' (eq. 2.9, with aerodynamic damping) or 'quadratic' "
                  '(eq. 2.8, per node)', None),
    'angular_acceleration_cutoff_hz': (FROM_CONFIG, 'low-pass cut-off of the deck angular '
                                       'acceleration differentiated from the gyro (Hz)',
                                       (0.01, 50.0)),
    'wind_spread': (FROM_CONFIG, 'spread the measured wind over the boom as a turbulent field '
                    'conditioned on it (Frøya spectrum, Davenport coherence), acting '
                    'wind_spread_latency_s late; false: uniform, at once', None),
    'wind_sensor_m': (FROM_CONFIG, "distance of the wind sensor from the hinge along the boom, "
                      "where the spread field is the measured wind (m)", (0.0, 100.0)),
    'wind_spread_seed': (FROM_CONFIG, 'seed of the spread field\'s noise', (0, 2 ** 31 - 1)),
    'wind_spread_latency_s': (FROM_CONFIG, 'the spread wind acts this much stamp time late: '
                              'the field conditioned on the measurement that long after (s)',
                              (5.0, 120.0)),
    'residual_window_s': (60.0, 'the residual between the model\'s and the measured base '
                          'strain (g25/measured/base_strain) is taken over this much stamp '
                          'time (s)', (1.0, 3600.0)),
    'mode_tracking_period_s': (60.0, 'the first vertical mode is identified from the measured '
                               'base strain this often (s, wall time)', (1.0, 86400.0)),
    'mode_tracking_window_s': (300.0, 'the first vertical mode is identified from at most the '
                               'last this much stamp time of measured strain at one gangway '
                               'length (s)', (30.0, 3600.0)),
    'mode_tracking_min_s': (120.0, 'the first vertical mode is identified once the gangway '
                            'has stood at one length for this much stamp time (s)',
                            (30.0, 3600.0)),
    'mode_drift_threshold': (0.05, 'a tracked first vertical mode this much below the model\'s '
                             '(relative) is a WARN: a stiffness loss (a loose pin, a crack); it '
                             'clears above 0.8 of it', (0.001, 0.5)),
    'deck_stale_s': (0.5, 'deck motion older than this (s, wall time) raises a diagnostics '
                     'warning', (0.01, 3600.0)),
    'joint_stale_s': (2.0, 'joint commands older than this (s, wall time), or none yet, raise '
                      'a diagnostics warning', (0.01, 86400.0)),
    'diagnostics_period_s': (1.0, 'period of /diagnostics (s, wall time)', (0.1, 60.0)),
    'reject_log_period_s': (5.0, 'at most one log line per this many seconds about refused '
                            'messages (the counters count them all)', (0.0, 3600.0)),
}
RUNTIME_PARAMETERS = frozenset({'deck_stale_s', 'joint_stale_s', 'diagnostics_period_s',
                                'reject_log_period_s'})
"""Parameters that take effect at once when set while the node runs; the others are read-only."""
if not set(CONFIG_FIELDS) <= set(PARAMETERS):
    raise ImportError('SimulatorConfig fields without a parameter: '
                      f'{sorted(set(CONFIG_FIELDS) - set(PARAMETERS))}')
PARAMETERS.update({name: (getattr(SimulatorConfig(), CONFIG_FIELDS[name]), description, bounds)
                   for name, (default, description, bounds) in PARAMETERS.items()
                   if default is FROM_CONFIG})


def declared_table(params):
    """PARAMETERS after ``params_file``, each joint's range taken from the gangway ``params``."""
    ranges = joint_ranges(params)
    return {name: (default, description, ranges[bounds] if isinstance(bounds, str) else bounds)
            for name, (default, description, bounds) in PARAMETERS.items()
            if name != 'params_file'}


def _vector(v):
    return (v.x, v.y, v.z)


def imu_row(msg):
    """The deck row of a ``sensor_msgs/Imu``; a field whose covariance starts with -1 is
    absent (the message's own convention)."""
    q = msg.orientation
    return inputs.deck_row(
        _vector(msg.linear_acceleration),
        None if msg.angular_velocity_covariance[0] == -1 else _vector(msg.angular_velocity),
        None if msg.orientation_covariance[0] == -1 else (q.x, q.y, q.z, q.w))


def joint_row(msg):
    """The joint row of a ``sensor_msgs/JointState`` (raises the Refusal of a malformed one)."""
    return inputs.joint_row(msg.name, msg.position, msg.velocity, msg.effort)


def wind_row(msg):
    """The wind row of a ``geometry_msgs/Vector3Stamped``."""
    return inputs.wind_row(_vector(msg.vector))


def warm_up(params, config):
    """Run each compiled path of the stream rule once on a stream of its own (a joint
    command, wind and deck samples), the envelope checks and the measured strain's input
    rule: the first call of a numba
    function compiles it or loads it from its cache."""
    stream = GangwayStream(params, config, {})
    stream.push([kernel.JOINTS, kernel.WIND], [0, 0],
                [inputs.joint_command_row({'luff': 0.0}), inputs.wind_row([0.0, 0.0, 0.0])])
    row = inputs.deck_row([0.0, 0.0, 9.81], [0.0] * 3)
    for stamp in (0, 5_000_000):
        stream.push([kernel.DECK], [stamp], [row], clock_ns=stamp)
    envelope.inputs_outside(row, 9.81)
    envelope.outputs_outside(np.zeros(kernel.OUTPUTS), 20.0)
    for latest in (2, None):  # the measured strain's input rule, with and without a clock
        inputs.admit_one(inputs.MEASURED_STRAIN, 1, inputs.strain_row(0.0, 0.0, 2e11),
                         inputs.last_stamps(), latest)


class SimulatorNode(Node):
    """Feeds the contract's inputs to the simulator and publishes its outputs."""

    def __init__(self, **kwargs):
        super().__init__('simulator_node', **kwargs)
        p = declare_parameters(self, {'params_file': PARAMETERS['params_file']},
                               check_unknown=False)
        params = load_params(p['params_file'] or None)
        p.update(declare_parameters(self, declared_table(params), dynamic=RUNTIME_PARAMETERS))
        self.p = p
        if p['mode_tracking_min_s'] > p['mode_tracking_window_s']:
            fatal(self, f"parameter 'mode_tracking_min_s' of {self.get_fully_qualified_name()}: "
                  f"{p['mode_tracking_min_s']!r} is longer than mode_tracking_window_s "
                  f"({p['mode_tracking_window_s']!r})")
        self.params = params
        config = SimulatorConfig(**{field: p[name] for name, field in CONFIG_FIELDS.items()})
        rate = p['output_rate_hz']
        self.output_period_ns = int(round(1e9 / rate)) if rate > 0 else 0
        self._last_output_ns = None
        self.stream = GangwayStream(
            params, config,
            {'luff': p['initial_luff_rad'], 'slew': p['initial_slew_rad'],
             'telescope': p['initial_telescope_m']},
            constant_wind=(p['wind_x_m_s'], p['wind_y_m_s'], p['wind_z_m_s']),
            max_gap_s=p['max_gap_s'], max_future_s=p['max_future_s'],
            reorder_window_s=p['reorder_window_s'],
            max_reorder_window_s=p['max_reorder_window_s'])
        # Before any subscription exists, so that no input waits or is lost meanwhile: every
        # telescope-speed transition (from the disk cache after the first start) and the
        # compiled code (numba's cache after the first start after an install).
        started = time.monotonic()
        prepare_transitions(params, config)
        warm_up(params, config)
        self.get_logger().info(f'ready in {time.monotonic() - started:.2f} s: subscribing to '
                               'the inputs')
        for omission in params.stress_omissions():
            self.get_logger().warning(omission)
        self.response = None
        """The latest response (every deck sample, published or not)."""
        self.errors, self.window_errors, self.last_error = 0, 0, None
        self.deck_gaps = SampleGaps()
        self.late = {t.name: 0 for t in contract.INPUTS}
        self._late_reported = 0
        self.gravity = params.loads.gravity_m_s2
        self.outside = np.zeros(len(envelope.INPUT_CHECKS + envelope.OUTPUT_CHECKS), np.int64)
        """Deck samples and outputs outside the model's envelope, per check."""
        self._outside_reported = self.outside.copy()
        """Inputs applied late: after the deck had passed their stamp."""
        self.tip_pub = self.create_publisher(Vector3Stamped, contract.TIP_DEFLECTION.name,
                                             qos_profile(contract.TIP_DEFLECTION.qos))
        self.stress_pub = self.create_publisher(Vector3Stamped, contract.BASE_STRESS.name,
                                                qos_profile(contract.BASE_STRESS.qos))
        self.stress_listeners = []
        """Callables given each base-stress message published (``monitor``'s fatigue node)."""
        self.diag_pub = self.create_publisher(DiagnosticArray, contract.DIAGNOSTICS.name,
                                              qos_profile(contract.DIAGNOSTICS.qos))
        self.stats = {t.name: InputStats() for t in contract.INPUTS}
        self.throttle = LogThrottle(self.get_logger())
        self.callback_times = []
        self.callback_histogram = np.zeros(CALLBACK_BINS_MS.size - 1, dtype=np.int64)
        """Deck callback times since start, counted in the bins of CALLBACK_BINS_MS."""
        self.outputs = 0
        self.first_output_s = None
        """Steady-clock seconds from the first deck sample received to the first output."""
        self._steady = time.monotonic
        self._last_diag = self._steady()
        # The two output messages, filled in place for every deck sample (publish copies).
        self._tip = Vector3Stamped(header=Header(frame_id=contract.BASE_FRAME))
        self._stress = Vector3Stamped(header=Header(frame_id=contract.BASE_FRAME))
        self.inputs = {
            contract.JOINT_COMMANDS.name: self.create_subscription(
                JointState, contract.JOINT_COMMANDS.name, self.on_joints,
                qos_profile(contract.JOINT_COMMANDS.qos),
                qos_overriding_options=qos_overridable()),
            contract.WIND.name: self.create_subscription(
                Vector3Stamped, contract.WIND.name, self.on_wind, qos_profile(contract.WIND.qos),
                qos_overriding_options=qos_overridable()),
            contract.DECK_IMU.name: self.create_subscription(
                Imu, contract.DECK_IMU.name, self.on_imu, qos_profile(contract.DECK_IMU.qos),
                qos_overriding_options=qos_overridable()),
        }
        self._init_measured(params)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p['diagnostics_period_s'], self.publish_diagnostics, clock=steady)
        self.create_timer(0.1, self.flush_if_quiet, clock=steady)
        self.create_timer(p['mode_tracking_period_s'], self.track_mode, clock=steady)

    def _init_measured(self, params):
        """The measured response's input and what is reported of it (nothing is computed
        before its first sample)."""
        p = self.p
        topic = contract.MEASURED_BASE_STRAIN
        self.youngs_modulus_pa = params.material.youngs_modulus_pa
        self.measured_stats = InputStats()
        self.measured_last_ns = inputs.last_stamps()
        self.measured_seen = False
        """A measured sample has been admitted: from then on the model's strain is kept."""
        self.residual = tracking.StrainResidual(p['residual_window_s'], p['max_gap_s'])
        self.steady_run = tracking.SteadyRun(p['mode_tracking_window_s'])
        self.drift_alarm = tracking.DriftAlarm(p['mode_drift_threshold'])
        self.worker = Worker()
        self.tracked = None
        """The last :data:`tracking.TrackedMode` (found or not)."""
        self.tracked_found = None
        """The last one that found the mode."""
        self.identifications = 0
        self.tracking_error = None
        self.tracking_wall_s = None
        """Wall time the last identification took, from its submission (s)."""
        self._submitted = None
        self._tracked_until_ns = None
        self._telescope = ([], [])
        """Stamps (ns) and lengths (m) of the accepted telescope commands (the last 10 s)."""
        self.measured_sub = self.create_subscription(
            Vector3Stamped, topic.name, self.on_measured_strain, qos_profile(topic.qos),
            qos_overriding_options=qos_overridable())

    def _push(self, topic, kind, msg, row_of):
        """Count a message and push it through the stream rule; the push's result, or None
        if it was refused (counted under its reason)."""
        stats = self.stats[topic]
        stats.received += 1
        stats.window += 1
        stats.last_receipt = self._steady()
        if stats.first_receipt is None:
            stats.first_receipt = stats.last_receipt
        stamp = stamp_ns(msg.header.stamp)
        previous = int(self.stream.last_ns[kind])
        # ROS time 0 is no clock yet (sim time before the first /clock): no future check.
        clock = self.get_clock().now().nanoseconds or None
        try:
            row = row_of(msg)
            result = self.stream.push([kind], [stamp], [row], clock_ns=clock)
            if result.codes[0]:
                raise inputs.refusal(kind, row, result.codes[0], result.columns[0], stamp,
                                     self.stream.last_ns[kind])
        except inputs.Refusal as exc:
            stats.rejected[exc.reason] += 1
            stats.window_rejected += 1
            self.throttle.log(topic, 'warning', f'refused a message on {topic} '
                              f'({exc.reason}): {exc}', self.p['reject_log_period_s'])
            return
        stats.last_stamp = msg.header.stamp
        self.late[topic] += int(result.late[0])
        if kind == kernel.JOINTS and int(row[kernel.JOINT_GIVEN]) & 4:  # telescope position
            self._keep_telescope(stamp, float(row[2]))
        if kind == kernel.DECK:
            self.deck_gaps.add(stamp, not 0 < stamp - previous <= self.stream.max_gap_ns)
            self.outside[:2] += envelope.inputs_outside(row, self.gravity)[0]
        self._publish(result)

    def _publish(self, result):
        """Publish the outputs of the deck samples a push applied, each with its stamp."""
        if self.measured_seen and len(result.stamp_ns):
            strain = result.outputs[:, [3, 6]] / self.youngs_modulus_pa
            if np.isfinite(strain).all():  # else withheld below, and never compared
                self.residual.add_model(result.stamp_ns, strain)
        for stamp, row in zip(result.stamp_ns.tolist(), result.outputs):
            if not np.isfinite(row).all():
                raise FloatingPointError(f'outputs at stamp {stamp} ns are not finite: withheld')
            self.response = Response.of(stamp * 1e-9, row)
            self.outside[2:] += envelope.outputs_outside(
                row, self.stream.simulator.joint_positions['telescope'])[0]
            if (self._last_output_ns is not None
                    and stamp - self._last_output_ns < self.output_period_ns):
                continue
            self._last_output_ns = stamp
            tip, stress = self._tip, self._stress
            tip.header.stamp.sec, tip.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
            stress.header.stamp = tip.header.stamp
            tip.vector.x, tip.vector.z = row[0], row[1]
            stress.vector.x, stress.vector.z = row[3], row[6]
            self.tip_pub.publish(tip)
            self.stress_pub.publish(stress)
            for listener in self.stress_listeners:
                listener(stress)
            self.outputs += 1
            if self.outputs == 1:
                self._first_output()

    def _first_output(self):
        """Log how long after the first deck sample the first output came (the start-up
        target is 2 s), and when the first joint command came (the first record waits for
        two, current ones)."""
        now = self._steady()
        deck = self.stats[contract.DECK_IMU.name].first_receipt
        joints = self.stats[contract.JOINT_COMMANDS.name].first_receipt
        self.first_output_s = now - deck
        after = ('no joint command yet' if joints is None else
                 f'the first joint command {joints - deck:+.3f} s from it')
        self.get_logger().info(f'first output {self.first_output_s:.3f} s after the first '
                               f'deck sample ({after})')

    def flush_if_quiet(self):
        """Apply the deck samples still waiting (in the reorder window, or for the first
        record's joint commands) once the deck input has been quiet for QUIET_S or two
        windows of wall time, whichever is longer (the end of a stream: nothing later will
        come)."""
        receipt = self.stats[contract.DECK_IMU.name].last_receipt
        if (self.stream.waiting and receipt is not None and self._steady() - receipt
                > max(QUIET_S, 2e-9 * self.stream.window_ns)):
            try:
                self._publish(self.stream.flush())
            except Exception as exc:  # noqa: BLE001
                self._failed('reorder window flush', exc)

    def _failed(self, what, exc):
        """An exception in a callback: counted and reported as ERROR, never the end of the
        node (the message it came with changed nothing the stream rule had not applied)."""
        self.errors += 1
        self.window_errors += 1
        self.last_error = f'{what}: {type(exc).__name__}: {exc}'
        self.throttle.log('error', 'error', self.last_error, 1.0)

    def on_joints(self, msg):
        try:
            self._push(contract.JOINT_COMMANDS.name, kernel.JOINTS, msg, joint_row)
        except Exception as exc:  # noqa: BLE001 (no exception ends the node)
            self._failed(contract.JOINT_COMMANDS.name, exc)

    def on_wind(self, msg):
        try:
            self._push(contract.WIND.name, kernel.WIND, msg, wind_row)
        except Exception as exc:  # noqa: BLE001
            self._failed(contract.WIND.name, exc)

    def on_measured_strain(self, msg):
        try:
            self._measured(msg)
        except Exception as exc:  # noqa: BLE001
            self._failed(contract.MEASURED_BASE_STRAIN.name, exc)

    def _measured(self, msg):
        """A measured base-strain sample: the contract's input rule (its strain times E
        within the base-stress bound), then kept for the residual and the mode tracking."""
        topic = contract.MEASURED_BASE_STRAIN.name
        stats = self.measured_stats
        stats.received += 1
        stats.window += 1
        stats.last_receipt = self._steady()
        if stats.first_receipt is None:
            stats.first_receipt = stats.last_receipt
        stamp = stamp_ns(msg.header.stamp)
        row = inputs.strain_row(msg.vector.x, msg.vector.z, self.youngs_modulus_pa)
        clock = self.get_clock().now().nanoseconds
        latest = clock + int(self.p['max_future_s'] * 1e9) if clock else None
        kind = inputs.MEASURED_STRAIN
        code, column = inputs.admit_one(kind, stamp, row, self.measured_last_ns, latest)
        if code:
            exc = inputs.refusal(kind, row, code, column, stamp, self.measured_last_ns[kind])
            stats.rejected[exc.reason] += 1
            stats.window_rejected += 1
            self.throttle.log(topic, 'warning', f'refused a message on {topic} '
                              f'({exc.reason}): {exc}', self.p['reject_log_period_s'])
            return
        stats.last_stamp = msg.header.stamp
        self.measured_seen = True
        self.residual.add_measured(stamp, row[0], row[1])
        self.steady_run.add(stamp, row[0], row[1], self._length_at(stamp))

    def _keep_telescope(self, stamp, length_m):
        stamps, lengths = self._telescope
        stamps.append(stamp)
        lengths.append(length_m)
        if len(stamps) > 400 and stamps[-1] - stamps[0] > 10_000_000_000:
            del stamps[:200], lengths[:200]

    def _length_at(self, stamp):
        """The commanded telescope length (m) at a stamp: the last accepted command stamped
        at or before it (the initial length before any)."""
        stamps, lengths = self._telescope
        k = bisect.bisect_right(stamps, stamp)
        return lengths[k - 1] if k else (lengths[0] if lengths else
                                         self.p['initial_telescope_m'])

    def track_mode(self):
        """Every ``mode_tracking_period_s``: take the last identification's outcome and,
        once the gangway has stood at one length for ``mode_tracking_min_s`` with samples
        not yet identified, send the run's last ``mode_tracking_window_s`` to the worker."""
        try:
            self._collect_tracking()
            run = self.steady_run
            if (self.worker.busy or run.duration_s < self.p['mode_tracking_min_s']
                    or run.last_ns == self._tracked_until_ns):
                return
            stamps, strain, length = run.window()
            self._tracked_until_ns = run.last_ns
            self._submitted = self._steady()
            self.worker.submit(tracking.track_first_mode, self.params, stamps, strain, length)
        except Exception as exc:  # noqa: BLE001
            self._failed('mode tracking', exc)

    def _collect_tracking(self):
        outcome = self.worker.poll()
        if outcome is None:
            return
        ok, value = outcome
        self.tracking_wall_s = self._steady() - self._submitted
        if not ok:
            self.tracking_error = value
            self.throttle.log('tracking', 'error', f'first-mode identification failed: '
                              f'{value}', self.p['reject_log_period_s'])
            return
        self.tracking_error = None
        self.identifications += 1
        self.tracked = value
        if value.f_hz is not None:
            self.tracked_found = value
        was = self.drift_alarm.active
        if self.drift_alarm.update(value.drift) != was:
            level = 'warning' if self.drift_alarm.active else 'info'
            getattr(self.get_logger(), level)(self._drift_text(self.tracked_found))

    def _drift_text(self, t):
        """What the last tracked mode says of the drift, as a sentence."""
        threshold = self.drift_alarm.threshold
        where = (f'first vertical mode {t.f_hz:.4g} Hz (std {t.f_std_hz:.2g}) at '
                 f'{t.length_m:.2f} m is {abs(t.drift) * 100:.1f} % '
                 f'{"below" if t.drift < 0 else "above"} the model\'s {t.model_f_hz:.4g} Hz')
        if self.drift_alarm.active:
            return (f'{where}, beyond the {threshold * 100:g} % threshold: a stiffness loss '
                    '(a loose pin, a crack)?')
        return (f'{where}: within {threshold * 100 * self.drift_alarm.clear_fraction:g} %, '
                'the drift warning cleared')

    def _measured_values(self, problems):
        """The residual and the tracked first mode as ``/diagnostics`` values (none before a
        measured sample); the drift warning and a failed identification into ``problems``."""
        if not self.measured_seen:
            return []
        self._collect_tracking()
        self.residual.update()
        r = self.residual.summary()
        values = [('residual samples matched', str(self.residual.matched)),
                  ('residual samples unmatched', str(self.residual.unmatched))]
        if r is not None:
            values += [('residual window samples', str(r.samples)),
                       ('residual window span_s', f'{r.span_s:.3f}')]
            for i, c in enumerate('xz'):
                values += [(f'residual_strain_{c}_rms', f'{r.residual_rms[i]:.6g}'),
                           (f'residual_strain_{c}_mean', f'{r.residual_mean[i]:.6g}'),
                           (f'measured_strain_{c}_rms', f'{r.measured_rms[i]:.6g}'),
                           (f'measured_strain_{c}_mean', f'{r.measured_mean[i]:.6g}'),
                           (f'residual_ratio_{c}', 'n/a (measured strain constant)'
                            if not np.isfinite(r.ratio[i]) else f'{r.ratio[i]:.6g}')]
        run = self.steady_run
        values += [('first mode steady length_m', f'{run.length_m:.3f}'),
                   ('first mode steady s', f'{run.duration_s:.1f}'),
                   ('first mode identifications', str(self.identifications)),
                   ('first mode identifying', str(self.worker.busy).lower()),
                   ('mode_drift_threshold', f'{self.drift_alarm.threshold:g}'),
                   ('first mode drift warning', str(self.drift_alarm.active).lower())]
        t = self.tracked
        if t is not None:
            values += [('first mode last record_s', f'{(t.end_ns - t.start_ns) * 1e-9:.1f}'),
                       ('first mode last stamp_s', f'{t.end_ns * 1e-9:.3f}'),
                       ('first mode last length_m', f'{t.length_m:.3f}'),
                       ('first mode last note', t.note or 'found'),
                       ('first mode last wall_s', f'{self.tracking_wall_s:.2f}')]
        t = self.tracked_found
        if t is not None:
            std = 'n/a' if not np.isfinite(t.f_std_hz) else f'{t.f_std_hz:.4g}'
            values += [('first_mode_f_hz', f'{t.f_hz:.6g}'), ('first_mode_f_std_hz', std),
                       ('first_mode_zeta', f'{t.zeta:.4g}'),
                       ('first_mode_model_f_hz', f'{t.model_f_hz:.6g}'),
                       ('first_mode_drift', f'{t.drift:.6g}'),
                       ('first_mode_length_m', f'{t.length_m:.3f}'),
                       ('first_mode_stamp_s', f'{t.end_ns * 1e-9:.3f}')]
            if self.drift_alarm.active:
                problems.append(self._drift_text(t))
        if self.tracking_error:
            values.append(('first mode last error', self.tracking_error))
            problems.append(f'first-mode identification failed: {self.tracking_error}')
        return values

    def shutdown(self):
        """End the identification worker (at the end of the spin)."""
        self.worker.close()

    def on_imu(self, msg):
        start = time.perf_counter()
        try:
            self._push(contract.DECK_IMU.name, kernel.DECK, msg, imu_row)
        except Exception as exc:  # noqa: BLE001
            self._failed(contract.DECK_IMU.name, exc)
        self.callback_times.append(time.perf_counter() - start)


    def publish_diagnostics(self):
        now = self._steady()
        window = max(now - self._last_diag, 1e-9)
        self._last_diag = now
        deck = self.stats[contract.DECK_IMU.name]
        joints = self.stats[contract.JOINT_COMMANDS.name]
        problems = []
        if deck.last_receipt is None:
            problems.append('no deck motion yet')
        elif now - deck.last_receipt > self.p['deck_stale_s']:
            problems.append(f'deck motion stale ({now - deck.last_receipt:.1f} s)')
        if joints.last_receipt is None:
            problems.append('no joint command yet: holding the initial pose')
        elif now - joints.last_receipt > self.p['joint_stale_s']:
            problems.append(f'joint commands stale ({now - joints.last_receipt:.1f} s): '
                            'holding the last command')
        rejected = sum(s.window_rejected for s in self.stats.values()) + \
            self.measured_stats.window_rejected
        if rejected:
            problems.append(f'{rejected} messages refused')
        if self.window_errors:
            problems.append(f'{self.window_errors} callback errors, the last: {self.last_error}')
        late = sum(self.late.values())
        if late > self._late_reported:
            problems.append(f'{late - self._late_reported} inputs applied late, after later deck '
                            'samples (outputs differ from the replay); reorder window now '
                            f'{self.stream.window_ns * 1e-9:.2f} s')
        self._late_reported = late
        try:
            measured = self._measured_values(problems)
        except Exception as exc:  # noqa: BLE001 (the rest of the status still goes out)
            self._failed('measured response', exc)
            measured = []
        new = self.outside - self._outside_reported
        self._outside_reported = self.outside.copy()
        problems += [f"{n} samples outside the model's envelope ({check})" for check, n in
                     zip(envelope.INPUT_CHECKS + envelope.OUTPUT_CHECKS, new) if n]
        values = []
        for topic, stats in self.stats.items():
            values += stats.values(topic, window, now)
        values += self.measured_stats.values(contract.MEASURED_BASE_STRAIN.name, window, now)
        values.append((f'{contract.MEASURED_BASE_STRAIN.name} publishers matched',
                       str(self.measured_sub.get_publisher_count())))
        # Publishers this node's readers have matched: a source seen in the graph but not yet
        # here has its best-effort samples dropped.
        values += [(f'{topic} publishers matched', str(sub.get_publisher_count()))
                   for topic, sub in self.inputs.items()]
        sim = self.stream.simulator
        values.append(('outputs published', str(self.outputs)))
        if self.first_output_s is not None:
            values.append(('first output after first deck sample s',
                           f'{self.first_output_s:.3f}'))
        values.append(('deck/imu inferred dropped', str(self.deck_gaps.dropped)))
        values.append(('deck/imu waiting (reorder window)', str(self.stream.waiting)))
        values.append(('reorder window s', f'{self.stream.window_ns * 1e-9:.3f}'))
        values.append(('deck/imu before the first joint command (not applied)',
                       str(self.stream.unposed)))
        values += [(f'{topic} late', str(n)) for topic, n in self.late.items()]
        values += [(f'outside envelope {check}', str(n)) for check, n in
                   zip(envelope.INPUT_CHECKS + envelope.OUTPUT_CHECKS, self.outside)]
        values.append(('callback errors', str(self.errors)))
        if self.last_error:
            values.append(('last callback error', self.last_error))
        values.append(('model records', str(self.stream.records)))
        if self.stream.started:
            values.append(('model time_s', f'{sim.time_s:.9f}'))
            for name, value in sim.joint_positions.items():
                values.append((f'model joint {name}', f'{value:.6g}'))
        for name, value in sim.joint_targets.items():
            values.append((f'model joint {name} held', f'{value:.6g}'))
        r = self.response
        if r is not None:
            values += [('tip_deflection_x_m', f'{r.tip_deflection_x_m:.6g}'),
                       ('tip_deflection_z_m', f'{r.tip_deflection_z_m:.6g}'),
                       ('tip_torsion_rad', f'{r.tip_torsion_rad:.6g}'),
                       ('base_stress_x_pa', f'{r.base_stress_x_pa:.6g}'),
                       ('base_stress_z_pa', f'{r.base_stress_z_pa:.6g}')]
        if self.callback_times:
            ms = np.array(self.callback_times) * 1e3
            self.callback_histogram += np.histogram(ms, CALLBACK_BINS_MS)[0]
            values += [('deck/imu callback_ms p50', f'{np.percentile(ms, 50):.4f}'),
                       ('deck/imu callback_ms p99', f'{np.percentile(ms, 99):.4f}'),
                       ('deck/imu callback_ms max', f'{ms.max():.4f}'),
                       ('deck/imu callback_ms samples', str(ms.size))]
            self.callback_times = []
        if self.callback_histogram.any():
            cumulative = np.cumsum(self.callback_histogram)
            for q in (50, 99):
                # The upper edge of the bin holding the quantile: at most 4 % high.
                k = np.searchsorted(cumulative, cumulative[-1] * q / 100)
                values.append((f'deck/imu callback_ms p{q} since start',
                               f'{CALLBACK_BINS_MS[k + 1]:.4f}'))
            slowest = np.flatnonzero(self.callback_histogram)[-1]
            values.append(('deck/imu callback_ms max since start',
                           f'{CALLBACK_BINS_MS[slowest + 1]:.4f}'))
            values.append(('deck/imu callback_ms samples since start', str(cumulative[-1])))
        values += measured
        level = (DiagnosticStatus.ERROR if self.window_errors else
                 DiagnosticStatus.WARN if problems else DiagnosticStatus.OK)
        self.window_errors = 0
        self.diag_pub.publish(diagnostics(
            self, level,
            '; '.join(problems) if problems else 'running', values))


def main(args=None):
    run([SimulatorNode], args)


if __name__ == '__main__':
    main()
