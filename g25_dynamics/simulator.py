"""The real-time gangway simulator: the one stepping object behind the nodes, replay and CLI.

One record of one gangway on its own clock (seconds since its start); the stream rule
(:mod:`g25_dynamics.stream`) turns stamped messages into its input rows and restarts it
after a gap.

Inputs are time-stamped samples: deck motion as an accelerometer at the hinge reads it
(specific force f, gravity included, REP-145, in frame ``deck``, plus angular velocity and
orientation), joint commands (luff, slew, telescope), and wind in ``deck``. Between samples the
simulator sub-steps with a fixed Newmark-β step (thesis App. B.4) in the modal coordinates of
:mod:`g25_dynamics.reduction`, both planes at once:

* vertical plane: base excitation as the load -ρA a_n (eq. 4.22, 4.23; a = f + g, the deck
  reading less the gravity it contains), dead weight as the static response to -ρA g_n
  (thesis 3.1.1: the dead weight only sets the static deflection), the luff and deck pitch
  angular acceleration as -ρA y φ̈ (eq. 4.29), a tip force (App. C);
* horizontal plane: lateral base excitation with its torque about the shear centre, the slew
  and deck yaw acceleration as +ρA y θ̈ (eq. 4.31, 4.32), steady wind normal to the boom with
  its aerodynamic damping (eq. 2.9, 4.24, 4.25);
* both: Kelvin-Voigt damping (eq. 4.17) and, while telescoping at U = dL/dt, the transport
  terms of the moving T-boom in their full Galerkin form, 2 U G q̇ + (U² H + U̇ G) q
  (:func:`g25_dynamics.reduction.transport_matrices`; eq. 4.34 to 4.36 keep only part of it),
  and the Coriolis load 2 Ω × U of the T-boom on a luffing, slewing or rolling boom; the modal
  basis follows L over a precomputed length grid, the state projected from one grid length to
  the next.

With ``drive='torque'`` the luff or slew angle is a degree of freedom driven by the joint
effort (the rotating-beam formulation of App. B.2, eq. 4.30, 4.33) instead of following the
commanded position. Either drive carries the dead-weight moment
(:func:`g25_dynamics.beam.dead_weight_moment`) out of its torque (thesis 4.4.1): a torque drive's
effort is the drive's whole torque, and a kinematic drive accelerates at most by the torque it
has beyond that moment. The slew axis is vertical at a level deck, where the weight has no
moment about it.
"""
from dataclasses import dataclass, fields
import math

import numba
import numpy as np

from g25_dynamics import inputs, kernel, reduction, transitions, turbulence
from g25_dynamics.joints import JOINT_NAMES, tracking_state
from g25_dynamics.newmark import newmark_constants


_KERNEL_ENTRIES = {}
"""The compiled loop's entry point per (parameters, configuration): see Simulator._kernel."""


@dataclass(frozen=True)
class SimulatorConfig:
    """Numerical and modelling options of :class:`Simulator`.

    time_step_s: internal Newmark step (s); beta, gamma: Newmark parameters;
    vertical_modes, horizontal_modes: modes kept per plane (the rest enter statically);
    length_spacing_m: spacing of the precomputed length grid (m);
    dead_weight: include gravity (the stresses are then total stresses), as the static
    response to the gravity reading at the exact length and joint angles, superposed on the
    dynamics; with False only the dynamic part remains, as in the thesis;
    luff_drive, slew_drive: 'kinematic' (follow the commanded position) or 'torque'
    (driven by the joint effort, N*m);
    wind_drag: 'linear', ½ ρ C_D L_eff (V² - 2 V v̇) with its aerodynamic damping (eq. 2.9,
    4.24, 4.25), or 'quadratic', ½ ρ C_D L_eff (V - v̇)|V - v̇| at each node (eq. 2.8), with
    v̇ from the previous step;
    speed_resolution_m_s, wind_resolution_m_s: the telescope speed and the wind speed normal
    to the boom are rounded to these steps where they set the system matrices (transport and
    aerodynamic damping terms), so each configuration is factorized once and reused; a wind
    normal to the boom above max_wind_m_s damps as at that speed (its drag load is exact);
    angular_acceleration_cutoff_hz: the deck angular acceleration, differentiated from the
    gyro, is low-passed (first order) at this cut-off so gyro noise does not become a load;
    vessel motion lies well below it;
    wind_spread: spread each wind measurement over the boom as a turbulent field conditioned
    on it (:class:`~g25_dynamics.turbulence.PointWindSpread`, the Davenport coherency and the
    Frøya spectrum), the measured series at ``wind_sensor_m`` (m from the hinge along the
    boom), the rest from seeded noise (``wind_spread_seed``); off, the measured wind acts
    uniformly along the boom. The field acts per node with ``wind_drag='quadratic'``; with
    'linear' only its mean over the boom does;
    wind_spread_latency_s: the spread wind acts this late (s): the field at a row is the one
    conditioned on the measurement up to this long after it (zero-phase filters, so that the
    co-spectrum is Davenport's; docs/VALIDATION.md §6.3).
    """

    time_step_s: float = 0.0025
    beta: float = 0.25
    gamma: float = 0.5
    vertical_modes: int = 6
    horizontal_modes: int = 10
    length_spacing_m: float = 0.1
    dead_weight: bool = True
    luff_drive: str = 'kinematic'
    slew_drive: str = 'kinematic'
    wind_drag: str = 'linear'
    speed_resolution_m_s: float = 0.05
    wind_resolution_m_s: float = 0.25
    max_wind_m_s: float = 80.0
    angular_acceleration_cutoff_hz: float = 2.0
    wind_spread: bool = False
    wind_sensor_m: float = 0.0
    wind_spread_seed: int = 0
    wind_spread_latency_s: float = 20.0


@dataclass(frozen=True, eq=False)
class Response:
    """Simulator outputs (SI units, frame ``g25_base``) at one stamp, or as arrays at many.

    Tip deflection x (lateral) and z (normal to the boom in the vertical plane), tip twist,
    and the outer-fibre normal stresses (Pa) from lateral (x) and vertical (z) bending at the
    base; ``section_stresses_pa`` (..., 3, 2) holds (x, z) at the base, the overlap start
    (main boom) and the overlap end (T-boom). Fields are also read by name, ``r['stamp_s']``.
    """

    stamp_s: np.ndarray
    tip_deflection_x_m: np.ndarray
    tip_deflection_z_m: np.ndarray
    tip_torsion_rad: np.ndarray
    base_stress_x_pa: np.ndarray
    base_stress_z_pa: np.ndarray
    section_stresses_pa: np.ndarray

    @classmethod
    def of(cls, stamp_s, rows):
        """The response of output rows of :meth:`Simulator.run_rows`, (9,) or (n, 9): tip x,
        tip z, tip twist, stress x at the three sections, stress z at the three sections."""
        rows = np.asarray(rows, dtype=float)
        return cls(np.asarray(stamp_s, dtype=float), rows[..., 0], rows[..., 1], rows[..., 2],
                   rows[..., 3], rows[..., 6], np.stack([rows[..., 3:6], rows[..., 6:9]], -1))

    def __getitem__(self, name):
        return getattr(self, name)

    def __eq__(self, other):
        return isinstance(other, Response) and all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))


class Simulator:
    """Both planes of the gangway, stepped in time from deck motion, joints and wind.

    Parameters
    ----------
    params : GangwayParams
    config : SimulatorConfig
    initial_joints : dict, optional
        Initial ``luff`` (rad), ``slew`` (rad), ``telescope`` (m); default 0, 0, extended.
        The initial state is the static equilibrium there, at time 0.
    tip_force_n : float
        Vertical force at the tip in the initial state (N, negative down), e.g. a test mass.
    wind : sequence of 3 float
        Wind velocity in ``deck`` (m/s) in the initial state; its steady drag is in the
        initial static equilibrium.
    joint_rates : dict, optional
        ``{joint: (rate, interval_s, since_s)}``: the joint commands before the start moved
        the joint at ``rate`` (rad/s, m/s), commands ``interval_s`` (s) apart, the latest
        ``since_s`` (s) before the start. A kinematic drive then starts in the settled motion
        of following them (:func:`g25_dynamics.joints.tracking_state`), behind its initial
        joint, which stays its target; the initial state is the static equilibrium there (a
        constant rate loads the structure no more than rest does). Without it, or for a torque-driven joint, the
        drive starts at rest on its target; a torque drive with the effort that holds it there
        (:meth:`holding_efforts`) until one is given.
    deck_sample : ndarray (ROW,), optional
        The deck sample the record starts with (:func:`g25_dynamics.inputs.deck_row`): the
        initial static equilibrium includes its acceleration (the specific force less its
        gravity reading; vessel motion is slow beside the gangway's modes, so the structure
        follows it quasi-statically) and the dead weight its gravity reading. Without it the
        deck is level and at rest.

    Joint commands and wind apply from the simulator's current time; deck samples are
    interpolated linearly between their times. Every input is checked first
    (:mod:`g25_dynamics.inputs`): a bad one raises :class:`~g25_dynamics.inputs.Refusal`
    naming it and leaves the state as it was.
    """

    def __init__(self, params, config=SimulatorConfig(), initial_joints=None, tip_force_n=0.0,
                 wind=(0.0, 0.0, 0.0), joint_rates=None, deck_sample=None):
        if config.luff_drive not in ('kinematic', 'torque') or \
                config.slew_drive not in ('kinematic', 'torque'):
            raise ValueError('luff_drive and slew_drive must be "kinematic" or "torque"')
        if config.wind_drag not in ('linear', 'quadratic'):
            raise ValueError('wind_drag must be "linear" or "quadratic"')
        self.params, self.config = params, config
        self.bounds = inputs.input_bounds(params)
        self.grid = transitions.length_grid(params, config.length_spacing_m,
                                            config.vertical_modes, config.horizontal_modes)
        self._grid_tables = transitions.grid_tables(params, config.length_spacing_m,
                                                    config.vertical_modes,
                                                    config.horizontal_modes)
        joints = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
        if initial_joints:
            inputs.check_row(kernel.JOINTS, inputs.joint_command_row(initial_joints),
                             self.bounds)
            joints.update({k: float(v) for k, v in initial_joints.items()})
        j, g = params.joints, params.loads.gravity_m_s2
        self.vertical, self.horizontal = transitions.plane_systems(params, config)
        self._inertia, self._weight_moment = transitions.drive_tables(
            params, config.length_spacing_m, config.vertical_modes, config.horizontal_modes)
        deck = self._initial_deck(wind, deck_sample)
        targets = np.array([joints[n] for n in JOINT_NAMES])
        drives = self._drives(targets, joint_rates or {}, deck)
        positions, velocities = drives[kernel.POSITION], drives[kernel.VELOCITY]
        index = self.grid.index(positions[2])
        wind_params = params.wind
        drag_factor = 0.5 * wind_params.air_density_kg_m3 * wind_params.drag_coefficient * \
            wind_params.exposed_width_m
        self._aero_per_level = 2 * drag_factor * config.wind_resolution_m_s
        lengths = self.grid.lengths
        self.options = kernel.KernelOptions(
            dt=config.time_step_s, cutoff_hz=config.angular_acceleration_cutoff_hz,
            speed_resolution=config.speed_resolution_m_s,
            wind_resolution=config.wind_resolution_m_s, drag_factor=drag_factor,
            grid_origin=lengths[0],
            grid_spacing=self._grid_spacing, gravity=g,
            quadratic_drag=config.wind_drag == 'quadratic',
            luff_torque_driven=self.vertical.torque_driven,
            slew_torque_driven=self.horizontal.torque_driven,
            dead_weight=config.dead_weight, luff_drive_torque=j.luff_torque_n_m,
            slew_drive_torque=j.slew_torque_n_m,
            wind_point_spacing=self.wind_points_m[1],
            newmark=tuple(float(a) for a in newmark_constants(
                config.time_step_s, config.beta, config.gamma)[[0, 2, 3, 6, 7]]))
        drives[kernel.MAX_ACCELERATION] = self._drive_accelerations(positions, deck)
        v_loads, h_loads = self._static_loads(tip_force_n, positions, velocities, deck)
        self.state = kernel.KernelState(
            steps=np.zeros(1, dtype=np.int64), grid_index=np.array([index]),
            awaiting_deck=np.ones(1, dtype=np.int64), deck_time_s=np.zeros(2),
            tip_force_n=np.array([float(tip_force_n)]),
            efforts=self.holding_efforts(positions, deck), drives=drives,
            deck=deck,
            z_vertical=self.vertical.static_state(index, v_loads, positions[0]),
            z_horizontal=self.horizontal.static_state(index, h_loads, positions[1]),
            last=np.zeros(kernel.OUTPUTS), wind_field=np.zeros(1 + kernel.WIND_POINTS))
        self._loads = (np.zeros(self.vertical.B.shape[2]), np.zeros(self.horizontal.B.shape[2]))
        self._loads[0][:v_loads.size], self._loads[1][:h_loads.size] = v_loads, h_loads
        self._pending = None
        self._tables_key, self._entry = None, None
        self._spread = turbulence.PointWindSpread(
            self.wind_points_m, config.wind_sensor_m, config.wind_spread_seed,
            config.wind_spread_latency_s) \
            if config.wind_spread else None
        kernel.respond(self.state, self.options, *self._tables(), *self._loads)
        # The compiled loop looked up now (compiled, or loaded from numba's cache, once per
        # process): a record's first input never waits for it, even before any has run.
        self.run_rows(np.zeros(0), np.zeros(0, np.int64), np.zeros((0, kernel.ROW)))

    # -- state ------------------------------------------------------------------------------

    @property
    def _grid_spacing(self):
        """Spacing of the length grid (m; 1 for a grid of one length)."""
        lengths = self.grid.lengths
        return float(lengths[1] - lengths[0]) if lengths.size > 1 else 1.0

    @property
    def time_s(self):
        """Simulation time reached (s since the start): whole steps."""
        return float(self.state.steps[0] * self.config.time_step_s)

    @property
    def joint_positions(self):
        """Current drive positions: luff (rad), slew (rad), telescope (m)."""
        return dict(zip(JOINT_NAMES, self.state.drives[kernel.POSITION].tolist()))

    @property
    def joint_targets(self):
        """The pose the drives hold or move to: luff (rad), slew (rad), telescope (m)."""
        return dict(zip(JOINT_NAMES, self.state.drives[kernel.TARGET].tolist()))

    @property
    def wind(self):
        """Wind velocity in force (m/s in ``deck``)."""
        return self.state.deck[kernel.WIND_VELOCITY].copy()

    @property
    def wind_points_m(self):
        """Distances from the hinge (m) of the points of a wind field along the boom
        (:func:`~g25_dynamics.inputs.wind_field_row`): evenly spaced up to full extension."""
        return np.linspace(0.0, self.params.extension.extended_length_m, kernel.WIND_POINTS)

    @property
    def grid_index(self):
        """Index of the length-grid point whose modal basis is in use."""
        return int(self.state.grid_index[0])

    @property
    def tip_force_n(self):
        return float(self.state.tip_force_n[0])

    @property
    def response(self):
        """The :class:`Response` at the time reached."""
        return Response.of(self.time_s, self.state.last)

    def _initial_deck(self, wind, deck_sample):
        """The deck readings (kernel layout) of the initial state: level and at rest, or those
        the record's first deck sample brings (applying it again at time 0 changes nothing),
        so that the first output is that of the record's deck; the wind in force."""
        g = self.params.loads.gravity_m_s2
        deck = np.zeros((6, 3))
        deck[kernel.PREVIOUS_FORCE] = deck[kernel.FORCE] = deck[kernel.GRAVITY] = [0.0, 0.0, g]
        deck[kernel.WIND_VELOCITY] = inputs.wind_row(wind)[:3]
        inputs.check_row(kernel.WIND, inputs.wind_row(wind), self.bounds)
        if deck_sample is not None:
            row = np.asarray(deck_sample, dtype=float)
            inputs.check_row(kernel.DECK, row, self.bounds)
            given = int(row[kernel.DECK_GIVEN])
            deck[kernel.PREVIOUS_FORCE] = deck[kernel.FORCE] = row[0:3]
            if given & kernel.OMEGA_GIVEN:
                deck[kernel.ANGULAR_VELOCITY] = row[3:6]
            if given & kernel.ORIENTATION_GIVEN:
                deck[kernel.GRAVITY] = kernel.gravity_reading(row[6:10], g)
        return deck

    def holding_efforts(self, positions, deck):
        """Luff and slew torques (N m) that hold the boom at ``positions`` (rad, rad, m)
        against its weight under the ``deck``'s gravity reading (kernel layout), as the
        kernel forms the dead-weight moments."""
        axes = kernel.boom_axes(positions[0], positions[1])
        origin, spacing = self.grid.lengths[0], self._grid_spacing
        weight_v, weight_h = (kernel.dead_weight_moment(table[:, 0], positions[2], origin,
                                                        spacing,
                                                        float(deck[kernel.GRAVITY] @ axes[row]))
                              for table, row in zip(self._weight_moment, (2, 0)))
        return np.array([weight_v, -weight_h])

    def _drive_accelerations(self, positions, deck):
        """Acceleration limits of the luff, slew and telescope drives (rad/s^2, m/s^2) at
        ``positions`` under the ``deck``'s gravity reading, as the kernel forms them."""
        j = self.params.joints
        index = self.grid.index(positions[2])
        hold = self.holding_efforts(positions, deck)
        return [kernel.drive_acceleration(j.luff_torque_n_m, hold[0], self._inertia[0][index]),
                kernel.drive_acceleration(j.slew_torque_n_m, hold[1], self._inertia[1][index]),
                j.telescope_acceleration_m_s2]

    def _drives(self, targets, joint_rates, deck):
        """Initial drive state (``kernel.drives`` rows) for ``targets`` and ``joint_rates``
        (see the class docstring): at rest on the targets or in the settled motion of
        following the commands; positions kept inside the joint ranges."""
        j = self.params.joints
        bandwidth = 2.0 * math.pi * j.drive_bandwidth_hz
        drives = np.zeros((kernel.COMMAND_INTERVAL + 1, 3))  # every row of kernel.drives
        drives[kernel.POSITION] = drives[kernel.TARGET] = targets
        drives[kernel.COMMAND_TIME] = kernel.NEVER
        drives[kernel.RATE] = (j.luff_rate_rad_s, j.slew_rate_rad_s,
                               self.params.extension.telescope_speed_m_s)
        drives[kernel.MAX_ACCELERATION] = self._drive_accelerations(targets, deck)
        drives[kernel.BANDWIDTH] = bandwidth
        torque_driven = (self.config.luff_drive == 'torque', self.config.slew_drive == 'torque',
                         False)
        for k, name in enumerate(JOINT_NAMES):
            if name in joint_rates and not torque_driven[k]:
                rate, interval_s, since_s = (float(v) for v in joint_rates[name])
                position, drives[kernel.VELOCITY, k] = tracking_state(
                    targets[k], rate, interval_s, since_s, drives[kernel.RATE, k],
                    drives[kernel.MAX_ACCELERATION, k], bandwidth, self.config.time_step_s)
                drives[kernel.POSITION, k] = min(max(position, self.bounds.joint_low[k]),
                                                 self.bounds.joint_high[k])
                drives[kernel.COMMAND_RATE, k] = rate
                drives[kernel.COMMAND_TIME, k] = -since_s
                drives[kernel.COMMAND_INTERVAL, k] = interval_s
        return drives

    def _static_loads(self, tip_force_n, positions, velocities, deck):
        """Dynamic load scalars of the initial state at drive ``positions`` (rad, rad, m)
        and ``velocities`` under the ``deck`` readings (kernel layout): the deck's
        acceleration (its specific force less its gravity reading, m/s^2) and the steady wind
        drag, both in the boom axes as the kernel forms them, the tip force and the T-boom's
        Coriolis load; no angular acceleration (the drives at rest or at a steady rate, the
        deck's rate held).

        Gravity is not among them: its response is added statically (dead weight).
        """
        axes = kernel.boom_axes(positions[0], positions[1])
        acceleration = deck[kernel.FORCE] - deck[kernel.GRAVITY]
        normal = float(deck[kernel.WIND_VELOCITY] @ axes[0])
        omega, speed = deck[kernel.ANGULAR_VELOCITY], velocities[2]
        coriolis_v = -2.0 * speed * (float(omega @ axes[0]) + velocities[0])
        coriolis_h = 2.0 * speed * (float(omega @ axes[2])
                                    + velocities[1] * math.cos(positions[0]))
        v = [-float(acceleration @ axes[2]), 0.0, tip_force_n, coriolis_v] + \
            ([0.0] if self.vertical.torque_driven else [])
        h = [-float(acceleration @ axes[0]), 0.0,
             self.options.drag_factor * normal * abs(normal), 0.0, coriolis_h] + \
            ([0.0] if self.horizontal.torque_driven else [])
        return np.array(v), np.array(h)

    def _tables(self):
        """Both planes' kernel tables with the transitions filed so far (by any Simulator of
        this configuration: filing one may replace the arrays, hence the count as key)."""
        key = (self.vertical.count, self.horizontal.count)
        if self._tables_key != key:
            (v, h), (inertia_v, inertia_h) = self._grid_tables, self._inertia
            weight_v, weight_h = self._weight_moment
            self._tables_cache = (
                transitions.plane_tables(self.vertical, v, inertia_v, weight_v),
                transitions.plane_tables(self.horizontal, h, inertia_h, weight_h))
            self._tables_key = key
        return self._tables_cache

    def _kernel(self, args):
        """The compiled stepping loop for these argument types. Numba's dispatcher types a
        tuple argument in Python, about 6 us a call (a fifth of a message's cost on the node
        path), so the entry point of the signature is found once per parameters and
        configuration (their arrays have the same types) and called directly: typing the
        arguments was most of a record start's 1 to 2 ms."""
        if self._entry is None:
            key = (self.params, self.config)
            if key not in _KERNEL_ENTRIES:
                _KERNEL_ENTRIES[key] = kernel.advance_samples.compile(
                    tuple(numba.typeof(a) for a in args))
            self._entry = _KERNEL_ENTRIES[key]
        return self._entry

    def restarted(self, joint_rates=None, deck_sample=None):
        """A new record (:mod:`g25_dynamics.stream`): the static equilibrium at the pose
        commanded (the drives on their targets, or in the steady motion ``joint_rates``
        describes, see the class docstring) with the wind, tip force and efforts in force,
        at time 0; ``deck_sample``: the record's first deck sample (its acceleration in the
        equilibrium, see the class docstring)."""
        sim = Simulator(self.params, self.config, self.joint_targets, self.tip_force_n,
                        self.wind, joint_rates, deck_sample)
        sim.state.efforts[:] = self.state.efforts
        return sim

    # -- inputs -----------------------------------------------------------------------------

    def _check_time(self, name, stamp_s, last):
        stamp = float(stamp_s)
        if not math.isfinite(stamp):
            raise ValueError(f'{name} stamp is not finite: {stamp!r}')
        if stamp < last:
            raise ValueError(f'{name} stamp {stamp:.9f} s goes backwards (last {last:.9f} s)')
        return stamp

    def set_joints(self, positions, velocities=None, efforts=None):
        """Joint command from now on: target positions ``{joint: rad or m}``, optional
        velocities and efforts (N*m for a torque drive).

        Velocities are checked and ignored: the drives' own limits shape the motion. An effort
        drives a joint configured as torque-driven and is ignored otherwise.
        """
        row = inputs.joint_command_row(positions, velocities, efforts)
        self.advance_stream([self.time_s], [kernel.JOINTS], [row])

    def set_wind(self, velocity, field=None):
        """Wind velocity (m/s) in frame ``deck``, from now on; ``field`` (WIND_POINTS,): the
        wind along the boom as factors on it at :attr:`wind_points_m` (uniform without)."""
        row = inputs.wind_row(velocity) if field is None else \
            inputs.wind_field_row(velocity, field)
        self.advance_stream([self.time_s], [kernel.WIND], [row])

    def set_tip_force(self, force_n):
        """Vertical point force at the tip from now on (N, negative down): a person, a test mass."""
        force = float(force_n)
        if not math.isfinite(force):
            raise ValueError(f'tip force is not finite: {force!r}')
        # A step of the load, taken exactly at the time reached: displacement and velocity
        # go on, the acceleration jumps by M⁻¹ f ΔF (Newmark's load at the step's end would
        # ramp the step over one internal step, half a step late).
        M, _, _, load_map = self.vertical.matrices(self.grid_index, 0.0, 0.0)
        n = self.vertical.size
        tip = reduction.VERTICAL_LOADS.index('tip_force')
        self.state.z_vertical[2 * n:] += np.linalg.solve(M, load_map[:, tip]) * (
            force - self.state.tip_force_n[0])
        self.state.tip_force_n[0] = force

    def set_deck_motion(self, stamp_s, linear_acceleration, angular_velocity=None,
                        orientation=None):
        """Deck IMU sample at ``stamp_s`` (s): specific force (m/s^2, gravity included), angular
        velocity (rad/s) and orientation quaternion x, y, z, w, the last two optional.

        The sample is checked at once and taken by the next :meth:`advance`.
        """
        row = inputs.deck_row(linear_acceleration, angular_velocity, orientation)
        inputs.check_row(kernel.DECK, row, self.bounds)
        last = self.state.deck_time_s[1] if self._pending is None else self._pending[0]
        stamp = self._check_time('deck/imu', stamp_s, max(last, self.time_s))
        self._flush_pending()
        self._pending = (stamp, row)

    # -- stepping ---------------------------------------------------------------------------

    def _flush_pending(self):
        """Advance to a deck sample still waiting, so that no sample is skipped."""
        if self._pending is not None:
            self.advance(self._pending[0])

    def run_rows(self, stamps, kinds, rows):
        """The compiled loop over rows the stream rule admitted (no checks here), filing missing
        transitions as it meets them; outputs after each row (n, 9)."""
        outputs = np.empty((stamps.size, kernel.OUTPUTS))
        start, resumed = 0, False
        if self._spread is not None:
            rows = self._spread_rows(stamps, kinds, rows)
        while True:
            args = (stamps, kinds, rows, self.options, self.state, *self._tables(),
                    *self._loads, outputs, start, resumed)
            status, start, speed_level, wind_level, index = self._kernel(args)(*args)
            if status == kernel.OK:
                return outputs
            plane = self.vertical if status == kernel.NEEDS_VERTICAL else self.horizontal
            plane.add_transition(index, speed_level, wind_level, self._aero_per_level)
            resumed = True

    def _spread_rows(self, stamps, kinds, rows):
        """``rows`` with each uniform wind row given the spread field at its stamp, in order
        (the spreader's state follows the rows, so any split of a stream gives the same)."""
        spread = np.flatnonzero((kinds == kernel.WIND) & (rows[:, kernel.WIND_FIELD_GIVEN] == 0))
        if spread.size == 0:
            return rows
        rows = rows.copy()
        for i in spread:
            rows[i] = inputs.wind_field_row(*self._spread.field(float(stamps[i]), rows[i, :3]))
        return rows

    def advance(self, stamp_s):
        """Integrate up to ``stamp_s`` (s) and return the :class:`Response` there."""
        stamp = self._check_time('advance', stamp_s, self.time_s)
        stamps, kinds, rows = [stamp], [kernel.ADVANCE], [np.zeros(kernel.ROW)]
        if self._pending is not None and self._pending[0] <= stamp:
            (deck_stamp, row), self._pending = self._pending, None
            stamps.insert(0, deck_stamp)
            kinds.insert(0, kernel.DECK)
            rows.insert(0, row)
        out = self.run_rows(np.array(stamps), np.array(kinds, dtype=np.int64), np.array(rows))
        return Response.of(stamp, out[-1])

    def advance_stream(self, stamps_s, kinds, rows):
        """Apply input rows in order in one compiled call; outputs after each row (n, 9).

        ``kinds`` are ``kernel.DECK``, ``JOINTS``, ``WIND`` or ``ADVANCE``, ``rows`` as
        :data:`kernel.ROW` (:func:`~g25_dynamics.inputs.deck_row` and its kin); stamps are
        seconds on this simulator's clock, not before the time reached. The same as calling
        ``set_deck_motion`` and ``advance``, ``set_joints``, ``set_wind`` row by row. Raises the
        :class:`~g25_dynamics.inputs.Refusal` of the first row whose values may not be
        applied, before applying any. Output columns: tip x, tip z, tip twist, stress x and
        stress z at the base, the overlap start and the overlap end.
        """
        stamps = np.asarray(stamps_s, dtype=float).reshape(-1)
        kinds = np.asarray(kinds, dtype=np.int64).reshape(-1)
        rows = np.ascontiguousarray(rows, dtype=float).reshape(stamps.size, kernel.ROW)
        codes, columns = np.zeros(stamps.size, np.int64), np.zeros(stamps.size, np.int64)
        last = inputs.last_stamps()
        inputs.admit(kinds, np.zeros(stamps.size, np.int64), rows, last, self.bounds.joint_low,
                     self.bounds.joint_high, codes, columns)
        # Every row at "stamp 0" for admit: only the values are checked here; the order of
        # the times is this simulator's own precondition.
        values_bad = np.flatnonzero((codes != 0) & (codes != inputs.STAMP_BACKWARDS))
        if values_bad.size:
            i = values_bad[0]
            bad = inputs.refusal(kinds[i], rows[i], codes[i], columns[i])
            raise inputs.Refusal(bad.reason, f'sample {i}: {bad}')
        self._check_times(stamps, kinds)
        self._flush_pending()
        return self.run_rows(stamps, kinds, rows)

    def _check_times(self, stamps, kinds):
        """ValueError unless the deck and advance times are finite and never go backwards."""
        timed = stamps[(kinds == kernel.DECK) | (kinds == kernel.ADVANCE)]
        if not np.all(np.isfinite(timed)):
            raise ValueError(f'sample stamp is not finite: {timed[~np.isfinite(timed)][0]!r}')
        previous = np.concatenate([[self.time_s], np.maximum.accumulate(timed)[:-1]])
        back = np.flatnonzero(timed < previous)
        if back.size:
            raise ValueError(f'sample {back[0]}: stamp {timed[back[0]]:.9f} s goes backwards')

    def advance_deck_samples(self, stamps_s, linear_accelerations, angular_velocities=None,
                             orientations=None):
        """Feed deck samples in order and return the outputs at each time, as arrays.

        The same as ``set_deck_motion(t, f, w, q)`` then ``advance(t)`` per sample, in one
        compiled call. Returns the :class:`Response` of (n,) arrays. A bad sample raises the
        :class:`~g25_dynamics.inputs.Refusal` naming it, before any sample is used.
        """
        stamps = np.asarray(stamps_s, dtype=float).reshape(-1)
        rows = inputs.deck_rows(linear_accelerations, angular_velocities, orientations)
        outputs = self.advance_stream(stamps, np.full(stamps.size, kernel.DECK), rows)
        return Response.of(stamps, outputs)
