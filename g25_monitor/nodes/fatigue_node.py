"""``fatigue_node``: online fatigue life from ``g25/base_stress``, and the MCAP log (docs/INTERFACE.md).

Feeds the base-stress samples to the :class:`~g25_fatigue.miner.MinerAccumulator` through
its checkpointer, each sample admitted by the contract's input rule
(:func:`g25_dynamics.inputs.admit`, the one the simulator node and the replay apply), publishes
``g25/fatigue/damage`` and ``g25/remaining_life`` (transient local) every ``publish_period_s``
and diagnostics, and checkpoints its state every ``checkpoint_interval_s`` of stamp time, on
shutdown and on ``~/save_state``; a start resumes from the state file. ``~/describe_state``
answers with the state as one JSON object.

Ownership: by default the state file and the log folder are under
``~/.local/state/g25_monitor/<fully qualified name, '/' as '.'>/``, so nodes in different
namespaces never share them, and the node holds an exclusive lock on its state file
(:class:`g25_fatigue.state.StateLock`) for its life: a second node on the same file exits at
start with one fatal line and status 1.

A checkpoint that fails (a full or read-only disk) does not stop the node: it keeps counting,
reports ERROR in ``/diagnostics`` naming the error and the file, and tries again at the next
checkpoint; the last good state file stays as it was (the save is atomic).

The samples are buffered and pushed in chunks (rainflow counts the same cycles in any
chunking): every :data:`BATCH_SAMPLES` samples, at the sample that makes a checkpoint due (so
checkpoints fall on the same samples as pushing one by one), and before damage, remaining life
or diagnostics are published and on shutdown, so what is published covers every sample
received. A chunk with a refused sample is pushed again sample by sample: each refused sample
is counted and the others accumulate, as if pushed one by one.

State file policy: a corrupt or mismatched state file is refused and moved aside by
:func:`g25_fatigue.state.load_state` (never overwritten); the node then logs an ERROR naming
both paths, reports ERROR in ``/diagnostics`` and does not accumulate or publish damage until
an operator acts: put a good state file back at ``state_path`` and restart, or restart with
``start_new_state:=true`` to begin a new state deliberately. The same holds when the state file
is missing but a moved-aside one lies beside it, so a second restart cannot reset the damage
silently either. The MCAP log goes on meanwhile: it holds the base stress to recompute from.

Measured response: with ``g25/measured/base_strain`` present, its strain times E (the gangway
parameter file's ``material.youngs_modulus_pa``) is counted by a second accumulator at the same
hot spots, admitted by the same input rule, and saved in the same state file: its damage is
reported beside the model's in ``/diagnostics`` and ``~/describe_state``, never in the
published damage and remaining life, which stay the model's.

The log: with ``log_enabled``, a :class:`g25_monitor.nodes.recorder.Recorder` records every
contract topic, inputs and outputs, into a rosbag2 MCAP bag under ``log_dir`` (the ``log_*``
parameters below are its settings).
"""
import errno
import json
import os
from pathlib import Path
import socket
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
import numpy as np
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from g25_dynamics import inputs, kernel
from g25_fatigue.miner import HOT_SPOTS, SECONDS_PER_YEAR, MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_fatigue.state import Checkpointer, StateFileError, StateLock, StateLocked, load_states
from g25_io import contract
from g25_io.params_file import load_params
from g25_monitor.nodes.common import (InputStats, LogThrottle, declare_parameters, diagnostics,
                                     qos_overridable, qos_profile, run, stamp_ns)
from g25_monitor.nodes.recorder import Recorder
from g25_monitor.nodes.sample_gaps import SampleGaps

BATCH_SAMPLES = 50
"""Base-stress samples buffered before they are pushed (0.25 s at 200 Hz)."""
STATE_ROOT = Path('~/.local/state/g25_monitor')
"""Parent of each node's default folder (``state_path`` and ``log_dir`` empty)."""
LEGACY_STATE = STATE_ROOT / 'fatigue_state.json'
"""The default ``state_path`` before defaults followed the node's name: its damage must not be
left behind unnoticed by a node that now looks elsewhere."""
LIFE_BASIS = 'damage rate over covered_s (gaps excluded)'

PARAMETERS = {
    'params_file': ('', 'gangway parameter file (schema of config/g25.yaml) whose '
                    'material.youngs_modulus_pa makes the measured base strain stress; empty: '
                    'the bundled config/g25.yaml', None),
    'state_path': ('', "fatigue state file: resumed at start, saved every "
                   "checkpoint_interval_s, on shutdown and on ~/save_state; empty: "
                   "~/.local/state/g25_monitor/<node's fully qualified name, '/' as '.'>/"
                   "fatigue_state.json", None),
    'checkpoint_interval_s': (10.0, 'stamp time between state saves (s); a kill loses at most '
                              'this much accumulation', (0.1, 86400.0)),
    'start_new_state': (False, 'operator acknowledgement: begin a new state when the state file '
                        'is corrupt, mismatched or was moved aside (the old file is kept)', None),
    'sn_curve': ('B1', "S-N curve: 'B1'...'W3' with ':air', ':seawater-cp' or "
                 "':free-corrosion', or 'm=4,log_a=15.117'", None),
    'stress_concentration_factor': (1.0, 'SCF on the nominal stress range', (1.0, 20.0)),
    'design_fatigue_factor': (1.0, 'DFF on the damage (D = 1 is the design limit)',
                              (1.0, 10.0)),
    'thickness_m': (0.025, 'plate thickness for the RP-C203 thickness correction (m)',
                    (0.001, 0.5)),
    'hysteresis_pa': (0.0, 'rainflow reversal gate (Pa): smaller reversals are not counted',
                      (0.0, 1.0e8)),
    'max_future_s': (5.0, 'a base-stress sample stamped more than this after the node clock (ROS '
                     'time, s) is refused as stamp_future', (0.01, 86400.0)),
    'max_gap_s': (5.0, 'a longer interval between base-stress samples (stamp time, s) is a gap, '
                  'not covered time (as the simulator\'s max_gap_s)', (0.01, 3600.0)),
    'damage_per_operational_cycle': (0.0, 'damage of one operational cycle (g25 simulate '
                                     'operational-cycle); 0: remaining operational cycles not '
                                     'reported', (0.0, 1.0)),
    'publish_period_s': (1.0, 'period of damage and remaining life (s, wall time)',
                         (0.01, 1.0)),
    'diagnostics_period_s': (1.0, 'period of /diagnostics (s, wall time)', (0.1, 60.0)),
    'base_stress_stale_s': (2.0, 'base stress older than this (s, wall time) raises a '
                            'diagnostics warning', (0.01, 3600.0)),
    'reject_log_period_s': (5.0, 'at most one log line per this many seconds about refused '
                            'samples', (0.0, 3600.0)),
    'log_enabled': (True, 'write the MCAP log', None),
    'log_dir': ('', "folder of the MCAP log bags, one per start; empty: logs/ beside the "
                "default state file", None),
    'log_max_file_bytes': (512 * 1024 * 1024, 'start a new file of the bag past this size',
                           (1024 * 1024, 64 * 1024 ** 3)),
    'log_max_file_duration_s': (3600.0, 'start a new file of the bag after this much log time '
                                '(s)', (1.0, 7 * 86400.0)),
    'log_chunk_bytes': (64 * 1024, 'MCAP chunk size: a chunk is closed once it passes this',
                        (4096, 16 * 1024 * 1024)),
    'log_flush_period_s': (0.5, 'the open chunk is written out at least this often (s, wall '
                           'time): what a kill can lose', (0.05, 60.0)),
}


RUNTIME_PARAMETERS = frozenset({'publish_period_s', 'diagnostics_period_s', 'base_stress_stale_s',
                                'reject_log_period_s', 'damage_per_operational_cycle'})
"""Parameters that take effect at once when set while the node runs; the others are read-only."""


def warm_up(curve):
    """Admit a sample and count a few on state of their own: the first call of each compiled
    function (the input rule, for each type its clock argument takes; rainflow, Miner sum)
    compiles it or loads it from numba's cache, which on the first start after an install
    takes seconds that no live sample should wait (2.1 s for the rule alone)."""
    for kind in (inputs.STRESS, inputs.MEASURED_STRAIN):
        for latest in (2, None):
            inputs.admit_one(kind, 1, np.zeros(kernel.ROW), inputs.last_stamps(), latest)
    accumulator = MinerAccumulator(curve)
    t = np.arange(8) * 0.005
    accumulator.push(t, 1e7 * np.sin(t * 400), 1e7 * np.cos(t * 400))
    accumulator.residue_damage


class FatiguePipeline:
    """Accumulate admitted base-stress samples, then checkpoint when due.

    Parameters
    ----------
    accumulator : g25_fatigue.miner.MinerAccumulator
        Fresh, or restored with :func:`g25_fatigue.state.load_state`.
    checkpointer : g25_fatigue.state.Checkpointer
        Saves the state every ``interval_s`` of stamp time.
    logger : rclpy logger
        Where a failed save and the first save after it are logged.
    measured : g25_fatigue.miner.MinerAccumulator or None
        The measured response's accumulator (restored, or None until its first sample):
        saved with every checkpoint, never mixed with the model's.
    """

    def __init__(self, accumulator, checkpointer, logger, measured=None):
        self.accumulator = accumulator
        self.measured = measured
        self.checkpointer = checkpointer
        self.logger = logger
        self.save_error = None
        """Why the last save failed (text naming the error and the file), or None."""

    def base_stress(self, stamps_s, sigma_x_pa, sigma_z_pa):
        """Accumulate a chunk of samples (s, Pa; rainflow counts the same cycles in any
        chunking); return True if a checkpoint was saved."""
        self.accumulator.push(np.asarray(stamps_s), np.asarray(sigma_x_pa),
                              np.asarray(sigma_z_pa))
        return self._saved(self.checkpointer.maybe_save)

    def measured_stress(self, stamps_s, sigma_x_pa, sigma_z_pa):
        """Accumulate a chunk of measured stress samples (s, Pa: strain times E) in the
        measured accumulator, made with the model's curve, gate and gap rule at the first."""
        if self.measured is None:
            a = self.accumulator
            self.measured = MinerAccumulator(a.curve, a.hysteresis_pa, a.max_gap_s)
        self.measured.push(np.asarray(stamps_s), np.asarray(sigma_x_pa),
                           np.asarray(sigma_z_pa))

    @property
    def damage(self):
        """Damage D of the governing hot spot, as ``g25/fatigue/damage`` publishes it."""
        return self.accumulator.governing_damage

    @property
    def remaining_life_years(self):
        """``g25/remaining_life``: (1 - D) / rate in years; +inf while no damage has accrued."""
        return self.accumulator.remaining_life_years

    def save(self):
        """Save the state now (shutdown, ~/save_state); return whether it was saved."""
        return self._saved(self.checkpointer.save)

    def _saved(self, save):
        """Run ``save(accumulator)``; an OSError (full, read-only, removed directory) is kept
        in :attr:`save_error` and logged when it starts or changes, never raised: the counting
        must go on, and the next checkpoint tries again."""
        path = self.checkpointer.path
        try:
            saved = save(self.accumulator, self.measured)
        except OSError as exc:
            code = errno.errorcode.get(exc.errno, str(exc.errno))
            error = (f'checkpoint failed, {code} ({exc.strerror}), writing {path}: the last good '
                     'state file is kept, retrying at the next checkpoint')
            if error != self.save_error:
                self.logger.error(error)
            self.save_error = error
            return False
        if saved and self.save_error is not None:
            self.logger.info(f'saved fatigue state to {path} again')
            self.save_error = None
        return saved


def measured_ratios(measured, model):
    """(measured / model governing damage, measured / model damage rate over each one's
    covered time); None where the model's is 0. The rate ratio compares like with like when
    the two cover different stamp time (the gauges came later, or had gaps)."""
    damage = (measured.governing_damage / model.governing_damage
              if model.governing_damage > 0 else None)
    rate = (measured.damage_rate_per_s / model.damage_rate_per_s
            if model.damage_rate_per_s > 0 else None)
    return damage, rate


class FatigueNode(Node):
    """Accumulates fatigue damage from the base stress and writes the MCAP log."""

    def __init__(self, **kwargs):
        super().__init__('fatigue_node', **kwargs)
        p = declare_parameters(self, PARAMETERS, dynamic=RUNTIME_PARAMETERS)
        self.p = p
        self.youngs_modulus_pa = load_params(p['params_file'] or None).material.youngs_modulus_pa
        self.curve = parse_sn_curve(
            p['sn_curve'], thickness_m=p['thickness_m'],
            stress_concentration_factor=p['stress_concentration_factor'],
            design_fatigue_factor=p['design_fatigue_factor'])
        # '/gangway1/fatigue_node' -> 'gangway1.fatigue_node': one folder per node and namespace.
        own_dir = STATE_ROOT / self.get_fully_qualified_name().strip('/').replace('/', '.')
        self.state_path = Path(p['state_path'] or own_dir / 'fatigue_state.json').expanduser()
        self.refusal = None
        """Why the node does not accumulate (a refused state file), or None."""
        self.lock = self._lock()
        self.fatigue = self._restore() if self.lock is not None else None
        self.stats = InputStats()
        self.throttle = LogThrottle(self.get_logger())
        self.errors, self._reported_errors, self.last_error = 0, 0, None
        self.last_ns = inputs.last_stamps()
        if self.fatigue is not None and self.fatigue.accumulator.last_time_s is not None:
            # Resumed: nothing at or before the last sample counted (float seconds carry the
            # stamp to within 0.2 us at today's epoch; 1 us is no 200 Hz sample).
            self.last_ns[inputs.STRESS] = int(round(
                self.fatigue.accumulator.last_time_s * 1e9)) + 1000
        """Last accepted base-stress and measured-strain stamps (int ns), as the input rule
        keeps them."""
        measured = self.fatigue.measured if self.fatigue is not None else None
        if measured is not None and measured.last_time_s is not None:
            self.last_ns[inputs.MEASURED_STRAIN] = int(round(measured.last_time_s * 1e9)) + 1000
        self.pending = []
        """Base-stress samples ``(stamp_s, sigma_x_pa, sigma_z_pa)`` not yet pushed."""
        self.measured_pending = []
        """Measured samples ``(stamp_s, strain_x E, strain_z E)`` not yet pushed."""
        self.measured_stats = InputStats()
        self.measured_gaps = SampleGaps()
        self.ignored = 0
        self.stress_gaps = SampleGaps()
        self._dropped_reported = 0
        self.checkpoints = 0
        self.damage_pub = self.create_publisher(Float64, contract.DAMAGE.name,
                                                qos_profile(contract.DAMAGE.qos))
        self.life_pub = self.create_publisher(Float64, contract.REMAINING_LIFE.name,
                                              qos_profile(contract.REMAINING_LIFE.qos))
        self.diag_pub = self.create_publisher(DiagnosticArray, contract.DIAGNOSTICS.name,
                                              qos_profile(contract.DIAGNOSTICS.qos))
        self.log = Recorder(
            self, p['log_dir'] or str(own_dir / 'logs'), max_file_bytes=p['log_max_file_bytes'],
            max_file_duration_s=p['log_max_file_duration_s'], chunk_bytes=p['log_chunk_bytes'],
            flush_period_s=p['log_flush_period_s']) if p['log_enabled'] else None
        warm_up(self.curve)  # before subscribing: no sample waits for a first compilation
        self.stress_sub = self.create_subscription(
            Vector3Stamped, contract.BASE_STRESS.name, self.on_base_stress,
            qos_profile(contract.BASE_STRESS.qos))
        self.measured_sub = self.create_subscription(
            Vector3Stamped, contract.MEASURED_BASE_STRAIN.name, self.on_measured_strain,
            qos_profile(contract.MEASURED_BASE_STRAIN.qos),
            qos_overriding_options=qos_overridable())
        self.create_service(Trigger, '~/save_state', self.on_save_state)
        self.create_service(Trigger, '~/describe_state', self.on_describe_state)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p['publish_period_s'], self.publish_life, clock=steady)
        self.create_timer(p['diagnostics_period_s'], self.publish_diagnostics, clock=steady)
        self._last_diag = time.monotonic()
        self.publish_life()

    def _lock(self):
        """The lock on the state file, or None (a refusal) if its folder is unusable.

        Another holder ends the process here, before anything is read or moved aside: one
        fatal line and status 1, no traceback (``SystemExit`` also ends ``monitor``).
        """
        holder = f'pid {os.getpid()} on {socket.gethostname()}, {self.get_fully_qualified_name()}'
        try:
            self.state_path.parent.mkdir(parents=True, exist_ok=True)
            return StateLock(self.state_path, holder)
        except StateLocked as exc:
            self.get_logger().fatal(f'{exc}: not starting; give this node its own state_path '
                                    '(or namespace)')
            raise SystemExit(1) from None
        except OSError as exc:
            # Without the folder nothing can be resumed, and counting afresh could later
            # overwrite a state that is only out of reach: refuse, as for a corrupt file.
            self.refusal = (f'fatigue state file {self.state_path}: cannot open its folder '
                            f'({exc}): not accumulating; fix the folder and restart')
            self.get_logger().error(self.refusal)
            return None

    def _restore(self):
        """The fatigue pipeline resumed from the state file, or None if the file is refused."""
        path, log = self.state_path, self.get_logger()
        checkpointer = Checkpointer(path, self.p['checkpoint_interval_s'])
        try:
            accumulator, measured = load_states(path, self.curve, self.p['max_gap_s'])
        except FileNotFoundError:
            aside = sorted(path.parent.glob(path.name + '.corrupt-*')) + \
                sorted(path.parent.glob(path.name + '.mismatch-*'))
            if aside and not self.p['start_new_state']:
                self.refusal = (f'fatigue state file {path} is missing and refused state files '
                                f'lie beside it ({", ".join(map(str, aside))}): not accumulating;'
                                ' restore a good state file or restart with '
                                'start_new_state:=true')
                log.error(self.refusal)
                return None
            legacy = LEGACY_STATE.expanduser()
            if not self.p['state_path'] and legacy.exists() and not self.p['start_new_state']:
                self.refusal = (f'fatigue state file {path} is missing and {legacy}, the default '
                                'state file of earlier versions, exists: not accumulating; move '
                                f'it to {path} if it is this node\'s, or restart with '
                                'start_new_state:=true')
                log.error(self.refusal)
                return None
            if aside:
                log.warning(f'start_new_state: beginning a new fatigue state in {path}; the '
                            f'refused files are kept: {", ".join(map(str, aside))}')
            else:
                log.info(f'no fatigue state file {path}: beginning a new state')
        except StateFileError as exc:
            if not self.p['start_new_state']:
                self.refusal = (f'{exc}: not accumulating; restore a good state file or restart '
                                'with start_new_state:=true')
                log.error(self.refusal)
                return None
            log.error(f'{exc}; start_new_state: beginning a new fatigue state in {path}')
        else:
            log.info(f'resumed fatigue state from {path}: D = {accumulator.governing_damage:.6g}'
                     f' after {accumulator.samples} samples' + (
                         '' if measured is None else f'; measured D = '
                         f'{measured.governing_damage:.6g} after {measured.samples} samples'))
            return FatiguePipeline(accumulator, checkpointer, log, measured)
        return FatiguePipeline(MinerAccumulator(self.curve, self.p['hysteresis_pa'],
                                                self.p['max_gap_s']), checkpointer, log)

    def take_stress_from(self, simulator):
        """Take the base stress of ``simulator`` (a node of this process) as it publishes it,
        not through DDS: at the edge of its cores a process lost 12 % of its own samples on
        that reliable queue of 100, and a lost peak is damage never counted
        (docs/OPERATIONS.md §6). Call before spinning."""
        self.destroy_subscription(self.stress_sub)
        self.stress_sub = None
        simulator.stress_listeners.append(self.on_base_stress)

    def on_base_stress(self, msg):
        try:
            self._base_stress(msg)
        except Exception as exc:  # noqa: BLE001 (no exception ends the node)
            self.errors += 1
            self.last_error = f'{type(exc).__name__}: {exc}'
            self.throttle.log('error', 'error', f'base-stress sample: {self.last_error}', 1.0)

    def _admitted(self, kind, msg, row, stats, gaps, what):
        """The input rule for one sample of ``kind`` (its ``row``): counted in ``stats``,
        refused with a throttled warning naming ``what``, its gap noted in ``gaps``. Returns
        its stamp (int ns) if admitted, else None."""
        stats.received += 1
        stats.window += 1
        stats.last_receipt = time.monotonic()
        if self.fatigue is None:
            self.ignored += 1
            return None
        stamp = stamp_ns(msg.header.stamp)
        # ROS time 0 is no clock yet (sim time before the first /clock): no future check.
        clock = self.get_clock().now().nanoseconds
        latest = clock + int(self.p['max_future_s'] * 1e9) if clock else None
        previous = int(self.last_ns[kind])
        code, column = inputs.admit_one(kind, stamp, row, self.last_ns, latest)
        if code:
            exc = inputs.refusal(kind, row, code, column, stamp, self.last_ns[kind])
            stats.rejected[exc.reason] += 1
            stats.window_rejected += 1
            self.throttle.log(f'refused {what}', 'warning', f'refused a {what} sample '
                              f'({exc.reason}): {exc}', self.p['reject_log_period_s'])
            return None
        stats.last_stamp = msg.header.stamp
        # Lost on the way (a full queue: the node fell behind): their cycles are not counted.
        gaps.add(stamp, not 0 < stamp - previous <= self.p['max_gap_s'] * 1e9)
        return stamp

    def _base_stress(self, msg):
        row = np.zeros(kernel.ROW)
        row[0], row[1] = msg.vector.x, msg.vector.z
        stamp = self._admitted(inputs.STRESS, msg, row, self.stats, self.stress_gaps,
                               'base-stress')
        if stamp is None:
            return
        stamp_s = stamp * 1e-9
        self.pending.append((stamp_s, row[0], row[1]))
        if (len(self.pending) >= BATCH_SAMPLES
                or self.fatigue.checkpointer.due(self.fatigue.accumulator, stamp_s)):
            self.accumulate()

    def on_measured_strain(self, msg):
        try:
            self._measured_strain(msg)
        except Exception as exc:  # noqa: BLE001 (no exception ends the node)
            self.errors += 1
            self.last_error = f'{type(exc).__name__}: {exc}'
            self.throttle.log('error', 'error', f'measured strain sample: {self.last_error}',
                              1.0)

    def _measured_strain(self, msg):
        """A measured base-strain sample: the input rule (its stress, strain times E, within
        the base-stress bound), then buffered as stress for the measured accumulator."""
        row = inputs.strain_row(msg.vector.x, msg.vector.z, self.youngs_modulus_pa)
        stamp = self._admitted(inputs.MEASURED_STRAIN, msg, row, self.measured_stats,
                               self.measured_gaps, 'measured strain')
        if stamp is None:
            return
        E = self.youngs_modulus_pa
        self.measured_pending.append((stamp * 1e-9, row[0] * E, row[1] * E))
        if len(self.measured_pending) >= BATCH_SAMPLES:
            self._accumulate_measured()

    def _accumulate_measured(self):
        if self.fatigue is not None and self.measured_pending:
            pending, self.measured_pending = self.measured_pending, []
            self.fatigue.measured_stress(*zip(*pending))

    def accumulate(self):
        """Push the buffered base-stress samples (see the module docstring), the measured
        ones first: a checkpoint the model's make due saves both."""
        self._accumulate_measured()
        if self.fatigue is None or not self.pending:
            return
        pending, self.pending = self.pending, []
        self.checkpoints += self.fatigue.base_stress(*zip(*pending))

    def on_save_state(self, request, response):
        if self.fatigue is None:
            response.success, response.message = False, self.refusal
            return response
        self.accumulate()
        response.success = self.fatigue.save()
        if response.success:
            self.checkpoints += 1
            response.message = f'saved fatigue state to {self.state_path}'
        else:
            response.message = self.fatigue.save_error
        return response

    def on_describe_state(self, request, response):
        if self.fatigue is None:
            response.success, response.message = False, self.refusal
            return response
        self.accumulate()
        a = self.fatigue.accumulator
        life = a.remaining_life_years
        response.success = True
        response.message = json.dumps({
            'state_path': str(self.state_path),
            'damage': dict(zip(HOT_SPOTS, a.damage.tolist())),
            'residue_damage': dict(zip(HOT_SPOTS, a.residue_damage.tolist())),
            'governing_hot_spot': HOT_SPOTS[a.governing_hot_spot],
            'sn_curve': a.curve.to_dict(),
            'samples': a.samples,
            'first_stamp_s': a.start_time_s,
            'last_stamp_s': a.last_time_s,
            'covered_s': a.covered_s,
            'gap_s': a.gap_s,
            'gap_count': a.gap_count,
            # JSON has no infinity: null while no damage has accrued.
            'remaining_life_years': life if np.isfinite(life) else None,
            'remaining_life_basis': LIFE_BASIS,
            'measured': self._measured_summary(),
        }, allow_nan=False)
        return response

    def _measured_summary(self):
        """The measured response's figures for ``~/describe_state`` (None before its first
        sample), beside the model's: its own accumulator, never mixed."""
        m, a = self.fatigue.measured, self.fatigue.accumulator
        if m is None:
            return None
        life = m.remaining_life_years
        ratio, rate_ratio = measured_ratios(m, a)
        return {'damage': dict(zip(HOT_SPOTS, m.damage.tolist())),
                'residue_damage': dict(zip(HOT_SPOTS, m.residue_damage.tolist())),
                'governing_hot_spot': HOT_SPOTS[m.governing_hot_spot],
                'samples': m.samples, 'first_stamp_s': m.start_time_s,
                'last_stamp_s': m.last_time_s, 'covered_s': m.covered_s, 'gap_s': m.gap_s,
                'gap_count': m.gap_count,
                'remaining_life_years': life if np.isfinite(life) else None,
                'damage_ratio': ratio, 'damage_rate_ratio': rate_ratio,
                'youngs_modulus_pa': self.youngs_modulus_pa}

    def publish_life(self):
        if self.fatigue is None:
            return
        self.accumulate()
        self.damage_pub.publish(Float64(data=self.fatigue.damage))
        self.life_pub.publish(Float64(data=self.fatigue.remaining_life_years))

    def publish_diagnostics(self):
        self.accumulate()
        now = time.monotonic()
        window = max(now - self._last_diag, 1e-9)
        self._last_diag = now
        problems = []
        level = DiagnosticStatus.OK
        if self.refusal:
            problems.append(self.refusal)
            level = DiagnosticStatus.ERROR
        if self.fatigue is not None and self.fatigue.save_error:
            problems.append(self.fatigue.save_error)
            level = DiagnosticStatus.ERROR
        if self.fatigue is not None and self.fatigue.accumulator.life_exhausted:
            problems.append(f'life exhausted: D = {self.fatigue.damage:.6g} >= 1')
            level = DiagnosticStatus.ERROR
        if self.stats.last_receipt is None:
            problems.append('no base stress yet')
        elif now - self.stats.last_receipt > self.p['base_stress_stale_s']:
            problems.append(f'base stress stale ({now - self.stats.last_receipt:.1f} s)')
        if self.stats.window_rejected:
            problems.append(f'{self.stats.window_rejected} samples refused')
        if self.measured_stats.window_rejected:
            problems.append(f'{self.measured_stats.window_rejected} measured strain samples '
                            'refused')
        dropped = self.stress_gaps.dropped
        if dropped > self._dropped_reported:
            where = ('deck samples its simulator did not get' if self.stress_sub is None
                     else 'lost on the way; the node falls behind?')
            problems.append(f'{dropped - self._dropped_reported} base-stress samples missing '
                            f'({where}; inferred from their stamps): the damage of their '
                            'cycles is not counted')
        self._dropped_reported = dropped
        if self.errors > self._reported_errors:
            problems.append(f'{self.errors - self._reported_errors} callback errors, the last: '
                            f'{self.last_error}')
            level = DiagnosticStatus.ERROR
            self._reported_errors = self.errors
        if problems and level == DiagnosticStatus.OK:
            level = DiagnosticStatus.WARN
        values = self.stats.values(contract.BASE_STRESS.name, window, now)
        measured_topic = contract.MEASURED_BASE_STRAIN.name
        values += self.measured_stats.values(measured_topic, window, now)
        values += [(f'{measured_topic} publishers matched',
                    str(self.measured_sub.get_publisher_count())),
                   (f'{measured_topic} inferred dropped', str(self.measured_gaps.dropped))]
        values += [(f'{contract.BASE_STRESS.name} publishers matched',
                    'in process' if self.stress_sub is None
                    else str(self.stress_sub.get_publisher_count())),
                   (f'{contract.BASE_STRESS.name} inferred dropped', str(dropped)),
                   ('ignored (state refused)', str(self.ignored)),
                   ('callback errors', str(self.errors)),
                   ('state_path', str(self.state_path)),
                   ('checkpoints saved', str(self.checkpoints)),
                   ('sn_curve', self.curve.name)]
        if self.fatigue is not None:
            a = self.fatigue.accumulator
            rate = a.damage_rate_per_s
            values += [('damage', repr(a.governing_damage)),
                       ('governing hot spot', HOT_SPOTS[a.governing_hot_spot]),
                       ('damage_rate_per_year', repr(rate * SECONDS_PER_YEAR)),
                       ('remaining_life_years', repr(self.fatigue.remaining_life_years)),
                       ('remaining_life_basis', LIFE_BASIS),
                       ('samples', str(a.samples)),
                       ('monitored_s', repr(a.elapsed_s)),
                       ('covered_s', repr(a.covered_s)),
                       ('gap_s', repr(a.gap_s)),
                       ('gap_count', str(a.gap_count))]
            for name, d, n, r in zip(HOT_SPOTS, a.damage, a.cycles, a.residue_damage):
                values += [(f'hot spot {name} damage', repr(float(d))),
                           (f'hot spot {name} cycles', repr(float(n))),
                           (f'hot spot {name} residue damage', repr(float(r)))]
            per_cycle = self.p['damage_per_operational_cycle']
            values.append(('remaining operational cycles',
                           repr(a.remaining_cycles(per_cycle)) if per_cycle > 0
                           else 'not configured (damage_per_operational_cycle)'))
            m = self.fatigue.measured
            if m is not None:
                ratio, rate_ratio = measured_ratios(m, a)
                values += [('measured_damage', repr(m.governing_damage)),
                           ('measured governing hot spot', HOT_SPOTS[m.governing_hot_spot]),
                           ('measured_damage_rate_per_year',
                            repr(m.damage_rate_per_s * SECONDS_PER_YEAR)),
                           ('measured_remaining_life_years', repr(m.remaining_life_years)),
                           ('measured_samples', str(m.samples)),
                           ('measured_covered_s', repr(m.covered_s)),
                           ('measured_gap_s', repr(m.gap_s)),
                           ('measured_gap_count', str(m.gap_count)),
                           ('measured_damage_ratio', 'n/a (no model damage yet)'
                            if ratio is None else repr(ratio)),
                           ('measured_damage_rate_ratio', 'n/a (no model damage yet)'
                            if rate_ratio is None else repr(rate_ratio)),
                           ('measured youngs_modulus_pa', repr(self.youngs_modulus_pa))]
                values += [(f'measured hot spot {name} damage', repr(float(d)))
                           for name, d in zip(HOT_SPOTS, m.damage)]
        if self.log is not None:
            values += [('log bag', str(self.log.bag_dir)),
                       ('log files', str(len(self.log.files)))]
        self.diag_pub.publish(diagnostics(
            self, level, '; '.join(problems) if problems else 'accumulating', values))

    def shutdown(self):
        """Save the state and close the log (SIGINT, SIGTERM, end of spin)."""
        if self.fatigue is not None:
            self.accumulate()
            if self.fatigue.save():
                self.get_logger().info(f'saved fatigue state to {self.state_path}')
        if self.log is not None:
            self.log.close()
            self.log = None
        if self.lock is not None:
            self.lock.release()
            self.lock = None


def main(args=None):
    run([FatigueNode], args)


if __name__ == '__main__':
    main()
