"""The real-time gangway simulator: the one stepping object behind the nodes, replay and CLI.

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
* both: Kelvin-Voigt damping (eq. 4.17) and, while telescoping at U = dL/dt, the Coriolis and
  centrifugal terms of the moving T-boom (eq. 4.34 to 4.36); the modal basis follows L over a
  precomputed length grid, the state projected from one grid length to the next.

With ``drive='torque'`` the luff or slew angle is a degree of freedom driven by the joint
effort (the rotating-beam formulation of App. B.2, eq. 4.30, 4.33) instead of following the
commanded position.
"""
from dataclasses import dataclass
import functools
import math

import numpy as np

from g25_dynamics import kernel, reduction
from g25_dynamics.joints import JOINT_NAMES, LUFF, SLEW, TELESCOPE
from g25_dynamics.newmark import Newmark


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
    vessel motion lies well below it.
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


@dataclass(frozen=True)
class Response:
    """Simulator outputs at one stamp (SI units, frame ``g25_base``).

    Tip deflection x (lateral) and z (normal to the boom in the vertical plane), tip twist,
    and the outer-fibre normal stresses (Pa) from lateral (x) and vertical (z) bending at the
    base; ``section_stresses_pa`` holds (x, z) at the base, the overlap start (main boom) and
    the overlap end (T-boom).
    """

    stamp_s: float
    tip_deflection_x_m: float
    tip_deflection_z_m: float
    tip_torsion_rad: float
    base_stress_x_pa: float
    base_stress_z_pa: float
    section_stresses_pa: tuple


@functools.lru_cache(maxsize=8)
def length_grid(params, spacing, n_vertical, n_horizontal):
    """Cached :func:`reduction.build_length_grid` (parameters are immutable)."""
    return reduction.build_length_grid(params, spacing, n_vertical, n_horizontal)


@functools.lru_cache(maxsize=8)
def _grid_tables(params, spacing, n_vertical, n_horizontal):
    """Per-plane tables of :func:`length_grid` as stacked arrays for the compiled loop."""
    grid = length_grid(params, spacing, n_vertical, n_horizontal)
    def stack(planes, up, down):
        empty = np.zeros((0,) + planes[0].outputs.shape[1:] * 2)
        nodes = max(p.node_velocity.shape[0] for p in planes)
        velocity = np.zeros((len(planes), nodes, planes[0].omega.size))
        wind = np.zeros((len(planes), planes[0].omega.size, nodes))
        for i, p in enumerate(planes):
            velocity[i, :p.node_velocity.shape[0]] = p.node_velocity
            wind[i, :, :p.node_wind.shape[1]] = p.node_wind
        return (np.stack([p.outputs for p in planes]), np.stack([p.residual for p in planes]),
                np.stack(up) if up else empty, np.stack(down) if down else empty,
                np.stack([p.static_outputs[:, 0] for p in planes]), velocity, wind)
    return (stack(grid.vertical, grid.vertical_up, grid.vertical_down),
            stack(grid.horizontal, grid.horizontal_up, grid.horizontal_down))


def _finite(name, value, size):
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.size != size:
        raise ValueError(f'{name} must have {size} components, got {array.size}')
    if not np.all(np.isfinite(array)):
        raise ValueError(f'{name} is not finite: {array.tolist()}')
    return array


def joint_ranges(params):
    """``{joint: (lowest, highest)}`` the joints may be commanded to (rad, rad, m)."""
    ext, j = params.extension, params.joints
    return {'luff': (j.luff_min_rad, j.luff_max_rad), 'slew': (-math.inf, math.inf),
            'telescope': (ext.retracted_length_m, ext.extended_length_m)}


def check_joints(params, name, values):
    """Raise ValueError naming ``name`` and the joint if a pose ``{joint: value}`` is unknown,
    not finite or outside the joint's range."""
    ranges = joint_ranges(params)
    for joint, value in values.items():
        if joint not in ranges:
            raise ValueError(f'{name}: unknown joint {joint!r} (expected luff, slew, '
                             'telescope)')
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f'{name}: {joint} is not finite: {value!r}')
        lo, hi = ranges[joint]
        if not lo <= value <= hi:
            raise ValueError(f'{name}: {joint} = {value} is outside [{lo}, {hi}]')


def check_joint_command(params, positions, velocities=None, efforts=None):
    """Raise ValueError naming the field where :meth:`Simulator.set_joints` refuses a joint
    command, its stamp aside; changes nothing (so a command can be checked before it is
    applied)."""
    check_joints(params, 'joint_commands.position', positions)
    for field_name, values in (('velocity', velocities), ('effort', efforts)):
        for joint, value in (values or {}).items():
            if joint not in JOINT_NAMES:
                raise ValueError(f'joint_commands.{field_name}: unknown joint {joint!r}')
            if not math.isfinite(float(value)):
                raise ValueError(f'joint_commands.{field_name}: {joint} is not finite')


def check_wind(velocity):
    """A wind velocity as :meth:`Simulator.set_wind` takes it, (3,) float; ValueError if it is
    not three finite numbers."""
    return _finite('wind.vector', velocity, 3)


def gravity_readings(quaternions, gravity):
    """What an accelerometer at rest reads of gravity in ``deck``: Rᵀ (0, 0, g) (m/s^2).

    ``quaternions`` (n, 4) x, y, z, w rotate ``deck`` into the world frame (REP-103); they
    are normalized here. Rᵀ e_z is the third row of R.
    """
    q = np.asarray(quaternions, dtype=float)
    x, y, z, w = (q / np.linalg.norm(q, axis=-1, keepdims=True)).T
    return gravity * np.stack([2 * (x * z - y * w), 2 * (y * z + x * w),
                               1 - 2 * (x * x + y * y)], axis=-1)


boom_axes = kernel.boom_axes


def output_arrays(stamps, outputs):
    """Outputs (n, 9) of :meth:`Simulator.advance_stream` as named arrays."""
    return {'stamp_s': stamps, 'tip_deflection_x_m': outputs[:, 0],
            'tip_deflection_z_m': outputs[:, 1], 'tip_torsion_rad': outputs[:, 2],
            'base_stress_x_pa': outputs[:, 3], 'base_stress_z_pa': outputs[:, 6],
            'section_stresses_pa': np.stack([outputs[:, 3:6], outputs[:, 6:9]], axis=-1)}


class _PlaneSystem:
    """Modal system of one plane: its matrices per configuration and the transition slots.

    Kinematic drive: q̈ + (η Ω² + U G + c_a D) q̇ + (Ω² + U² H) q = Φᵀ f s. Torque drive: the
    rigid rotation is one more coordinate, coupled to the modes through the rotation load
    (App. B.2, eq. B.3, 4.30, 4.33); the drive torque acts on it.
    """

    def __init__(self, planes, config, eta, base_inertia, sign, torque_driven, speed_levels,
                 wind_levels, modal_forces=False):
        self.planes, self.config = planes, config
        self.eta, self.base_inertia, self.sign = eta, base_inertia, sign
        self.torque_driven, self.modal_forces = torque_driven, modal_forces
        n = planes[0].omega.size + (1 if torque_driven else 0)
        k = planes[0].modal_loads.shape[1] + (1 if torque_driven else 0) + \
            (planes[0].omega.size if modal_forces else 0)
        self.size = n
        self.slot = np.full((len(planes), speed_levels, wind_levels), -1, dtype=np.int64)
        self.A = np.zeros((16, 3 * n, 3 * n))
        self.B = np.zeros((16, 3 * n, k))
        self.count = 0

    def matrices(self, index, speed, aero):
        """Modal M, C, K and load map at grid ``index``, telescope speed, wind damping."""
        r = self.planes[index]
        n = r.omega.size
        C = np.diag(self.eta * r.omega**2) + speed * r.transport_damping + aero * r.aero_damping
        K = np.diag(r.omega**2) + speed**2 * r.transport_stiffness
        if not self.torque_driven:
            return np.eye(n), C, K, r.modal_loads
        M = np.eye(n + 1)
        M[0, 0] = self.base_inertia + r.rotation_inertia
        M[0, 1:] = M[1:, 0] = -self.sign * r.modal_loads[:, 1]
        C_aug, K_aug = np.zeros((n + 1, n + 1)), np.zeros((n + 1, n + 1))
        C_aug[1:, 1:], K_aug[1:, 1:] = C, K
        load_map = np.zeros((n + 1, r.modal_loads.shape[1] + 1))
        load_map[1:, :-1] = r.modal_loads
        load_map[0, -1] = 1.0  # the drive torque acts on the rigid rotation
        return M, C_aug, K_aug, load_map

    def add_transition(self, index, speed_level, wind_level, aero_per_level):
        """Factorize the configuration once and file its transition in a new slot."""
        cfg = self.config
        M, C, K, load_map = self.matrices(index, speed_level * cfg.speed_resolution_m_s,
                                          wind_level * aero_per_level)
        if self.modal_forces:  # modal forces on the elastic coordinates, after the loads
            elastic = np.zeros((self.size, self.planes[index].omega.size))
            elastic[self.size - elastic.shape[1]:] = np.eye(elastic.shape[1])
            load_map = np.hstack([load_map, elastic])
        A, B = Newmark(M, C, K, cfg.time_step_s, cfg.beta, cfg.gamma).transition()
        if self.count == self.A.shape[0]:  # grow by doubling: amortized O(1) per slot
            self.A = np.concatenate([self.A, np.zeros_like(self.A)])
            self.B = np.concatenate([self.B, np.zeros_like(self.B)])
        self.A[self.count], self.B[self.count] = A, B @ load_map
        speed_mid = (self.slot.shape[1] - 1) // 2
        self.slot[index, speed_level + speed_mid, wind_level] = self.count
        self.count += 1

    def static_state(self, index, loads, angle):
        """State [x, ẋ, ẍ] of static equilibrium under ``loads`` (rigid angle ``angle``)."""
        M, C, K, load_map = self.matrices(index, 0.0, 0.0)
        x = np.zeros(self.size)
        elastic = slice(1, None) if self.torque_driven else slice(None)
        x[elastic] = np.linalg.solve(K[elastic, elastic], (load_map @ loads)[elastic])
        if self.torque_driven:
            x[0] = angle
        return np.concatenate([x, np.zeros(2 * self.size)])


@functools.lru_cache(maxsize=8)
def _plane_systems(params, config):
    """The two plane systems of a configuration, shared by its Simulators.

    They hold only transitions filed on first use, never a state, so every Simulator of the
    same parameters and configuration can reuse the factorizations of the others.
    """
    grid = length_grid(params, config.length_spacing_m, config.vertical_modes,
                       config.horizontal_modes)
    b = params.base
    eta = params.damping.kelvin_voigt_eta_s
    wind_levels = int(round(config.max_wind_m_s / config.wind_resolution_m_s)) + 1
    speed_levels = 2 * int(math.ceil(params.extension.telescope_speed_m_s
                                     / config.speed_resolution_m_s)) + 1
    return (_PlaneSystem(grid.vertical, config, eta, b.luff_inertia_kg_m2, -1.0,
                         config.luff_drive == 'torque', speed_levels, 1),
            _PlaneSystem(grid.horizontal, config, eta, b.slew_inertia_kg_m2, 1.0,
                         config.slew_drive == 'torque', speed_levels, wind_levels,
                         config.wind_drag == 'quadratic'))


def prepare_transitions(params, config):
    """Factorize every telescope-speed configuration of every grid length, in calm air.

    A live node calls this at start so that no deck-sample callback waits for a first-use
    factorization while the telescope ramps up or down; wind speeds are still met on use.
    """
    vertical, horizontal = _plane_systems(params, config)
    mid = (vertical.slot.shape[1] - 1) // 2
    for plane in (vertical, horizontal):
        for index in range(len(plane.planes)):
            for level in range(-mid, mid + 1):
                if plane.slot[index, level + mid, 0] < 0:
                    plane.add_transition(index, level, 0, 0.0)  # wind level 0: no damping


class Simulator:
    """Both planes of the gangway, stepped in time from deck motion, joints and wind.

    Parameters
    ----------
    params : GangwayParams
    config : SimulatorConfig
    start_time_s : float
        Time (s) of the initial state, the static equilibrium at the initial joints.
    initial_joints : dict, optional
        Initial ``luff`` (rad), ``slew`` (rad), ``telescope`` (m); default 0, 0, extended.
    tip_force_n : float
        Vertical force at the tip in the initial state (N, negative down), e.g. a test mass.

    Joint commands and wind apply from the simulator's current time; deck samples are
    interpolated linearly between their stamps. All inputs are validated first: a bad one
    raises ValueError naming it and leaves the state as it was.
    """

    def __init__(self, params, config=SimulatorConfig(), start_time_s=0.0, initial_joints=None,
                 tip_force_n=0.0):
        if config.luff_drive not in ('kinematic', 'torque') or \
                config.slew_drive not in ('kinematic', 'torque'):
            raise ValueError('luff_drive and slew_drive must be "kinematic" or "torque"')
        if config.wind_drag not in ('linear', 'quadratic'):
            raise ValueError('wind_drag must be "linear" or "quadratic"')
        self.params, self.config = params, config
        self.grid = length_grid(params, config.length_spacing_m, config.vertical_modes,
                                config.horizontal_modes)
        self._tables = _grid_tables(params, config.length_spacing_m, config.vertical_modes,
                                    config.horizontal_modes)
        joints = {'luff': 0.0, 'slew': 0.0, 'telescope': params.extension.extended_length_m}
        if initial_joints:
            self._check_joints('initial_joints', initial_joints)
            joints.update({k: float(v) for k, v in initial_joints.items()})
        j, b, g = params.joints, params.base, params.loads.gravity_m_s2
        self._drives = np.zeros((6, 3))
        self._drives[0] = self._drives[3] = [joints[name] for name in JOINT_NAMES]
        self._drives[4] = [j.luff_rate_rad_s, j.slew_rate_rad_s,
                           params.extension.telescope_speed_m_s]
        self._inertia = np.array([[b.luff_inertia_kg_m2 + p.rotation_inertia
                                   for p in self.grid.vertical],
                                  [b.slew_inertia_kg_m2 + p.rotation_inertia
                                   for p in self.grid.horizontal]])
        self._torques = np.array([j.luff_torque_n_m, j.slew_torque_n_m])
        index = self.grid.index(joints['telescope'])
        self._drives[5] = [self._torques[0] / self._inertia[0, index],
                           self._torques[1] / self._inertia[1, index],
                           j.telescope_acceleration_m_s2]
        self._deck = np.zeros((6, 3))
        self._deck[0] = self._deck[1] = self._deck[4] = [0.0, 0.0, g]
        self._scalars = np.array([start_time_s, start_time_s, start_time_s, tip_force_n, 0.0, 0.0],
                                 dtype=float)
        torque_v, torque_h = config.luff_drive == 'torque', config.slew_drive == 'torque'
        self._flags = np.array([index, torque_v, torque_h, config.dead_weight, 1],
                               dtype=np.int64)
        self._deck_time = self._joint_time = self._wind_time = -math.inf
        wind = params.wind
        self._drag_factor = 0.5 * wind.air_density_kg_m3 * wind.drag_coefficient * \
            wind.exposed_width_m
        self._aero_per_level = 2 * self._drag_factor * config.wind_resolution_m_s
        self.vertical, self.horizontal = _plane_systems(params, config)
        v_loads, h_loads = self._static_loads()
        self._z_v = self.vertical.static_state(index, v_loads, joints['luff'])
        self._z_h = self.horizontal.static_state(index, h_loads, joints['slew'])
        self._last = np.zeros(kernel.OUTPUTS)
        self._last[:] = self._static_outputs(index, v_loads, h_loads)

    # -- state ------------------------------------------------------------------------------

    @property
    def time_s(self):
        """Simulation time reached (s)."""
        return float(self._scalars[0])

    @property
    def joint_positions(self):
        """Current drive positions: luff (rad), slew (rad), telescope (m)."""
        return dict(zip(JOINT_NAMES, self._drives[0].tolist()))

    @property
    def grid_index(self):
        """Index of the length-grid point whose modal basis is in use."""
        return int(self._flags[0])

    @property
    def tip_force_n(self):
        return float(self._scalars[3])

    def _static_loads(self):
        """Dynamic load scalars of the initial state: deck at rest, no wind, joints still.

        Gravity is not among them: its response is added statically (dead weight).
        """
        v = [0.0, 0.0, self._scalars[3]] + ([0.0] if self.vertical.torque_driven else [])
        h = [0.0, 0.0, 0.0, 0.0] + ([0.0] if self.horizontal.torque_driven else [])
        return np.array(v), np.array(h)

    def _static_outputs(self, index, v_loads, h_loads):
        (out_v, res_v, _, _, dw_v, _, _), (out_h, res_h, _, _, dw_h, _, _) = self._tables
        v = kernel._plane_outputs(self._z_v, self.vertical.size, self.vertical.torque_driven,
                                    -1.0, out_v[index], res_v[index], v_loads)
        h = kernel._plane_outputs(self._z_h, self.horizontal.size,
                                    self.horizontal.torque_driven, 1.0, out_h[index],
                                    res_h[index], h_loads)
        if self.config.dead_weight:
            axes = boom_axes(self._drives[0, LUFF], self._drives[0, SLEW])
            origin, spacing = self._grid_geometry()
            length = self._drives[0, TELESCOPE]
            v = v + kernel.dead_weight_outputs(dw_v, length, origin, spacing,
                                                 float(self._deck[4] @ axes[2]))
            h = h + kernel.dead_weight_outputs(dw_h, length, origin, spacing,
                                                 float(self._deck[4] @ axes[0]))
        return [h[0], v[0], h[1], h[2], h[3], h[4], v[1], v[2], v[3]]

    def _grid_geometry(self):
        """First grid length and grid spacing (m)."""
        lengths = self.grid.lengths
        return lengths[0], (lengths[1] - lengths[0] if lengths.size > 1 else 1.0)

    # -- inputs -----------------------------------------------------------------------------

    def _check_stamp(self, name, stamp, last):
        stamp = float(stamp)
        if not math.isfinite(stamp):
            raise ValueError(f'{name} stamp is not finite: {stamp!r}')
        if stamp < last:
            raise ValueError(f'{name} stamp {stamp:.9f} s goes backwards (last {last:.9f} s)')
        return stamp

    def _check_joints(self, name, values):
        check_joints(self.params, name, values)

    def set_joints(self, stamp_s, positions, velocities=None, efforts=None):
        """Joint command: target positions (rad, m), optional efforts (N*m for a torque drive).

        Velocities are accepted and ignored: the drives' own limits shape the motion. An
        effort drives a joint configured as torque-driven and is ignored otherwise.
        """
        stamp = self._check_stamp('joint_commands', stamp_s, self._joint_time)
        check_joint_command(self.params, positions, velocities, efforts)
        self._joint_time = stamp
        for joint, value in positions.items():
            column = JOINT_NAMES.index(joint)
            torque_driven = (self.vertical.torque_driven, self.horizontal.torque_driven,
                             False)[column]
            if not torque_driven:
                self._drives[3, column] = float(value)
        for joint, value in (efforts or {}).items():
            if joint in ('luff', 'slew'):
                self._scalars[4 + JOINT_NAMES.index(joint)] = float(value)

    def _gravity(self, orientation):
        """Gravity as the accelerometer reads it in ``deck`` for an orientation (x, y, z, w)."""
        if orientation is None or not np.any(orientation):
            return self._deck[4].copy()
        quaternion = _finite('deck/imu.orientation', orientation, 4)
        if not 0.5 < np.linalg.norm(quaternion) < 1.5:
            raise ValueError('deck/imu.orientation is not a unit quaternion')
        return gravity_readings(quaternion[None], self.params.loads.gravity_m_s2)[0]

    def set_deck_motion(self, stamp_s, linear_acceleration, angular_velocity=None,
                        orientation=None):
        """Deck IMU sample: specific force (m/s^2, gravity included), rad/s, quaternion xyzw.

        The sample is taken at once and used by the next :meth:`advance`.
        """
        self._flush_pending()
        stamp = self._check_stamp('deck/imu', stamp_s, max(self._deck_time, self.time_s))
        force = _finite('deck/imu.linear_acceleration', linear_acceleration, 3)
        omega = self._deck[2].copy() if angular_velocity is None else \
            _finite('deck/imu.angular_velocity', angular_velocity, 3)
        gravity = self._gravity(orientation)
        self._deck_time = stamp
        self._pending = (stamp, force, omega, gravity)

    def set_wind(self, stamp_s, velocity):
        """Wind velocity (m/s) in frame ``deck``, from now on."""
        stamp = self._check_stamp('wind', stamp_s, self._wind_time)
        self._deck[5] = check_wind(velocity)
        self._wind_time = stamp

    def set_tip_force(self, force_n):
        """Vertical point force at the tip from now on (N, negative down): a person, a test mass."""
        force = float(force_n)
        if not math.isfinite(force):
            raise ValueError(f'tip force is not finite: {force!r}')
        self._scalars[3] = force

    # -- stepping ---------------------------------------------------------------------------

    _pending = None

    def _flush_pending(self):
        """Advance to a deck sample still waiting, so that no sample is skipped."""
        if self._pending is not None:
            self.advance(self._pending[0])

    def _run(self, stamps, kinds, rows):
        """The compiled loop over input rows, filling missing transitions as it meets them."""
        (out_v, res_v, up_v, down_v, dw_v, _, _), (out_h, res_h, up_h, down_h, dw_h, node_v,
                                                   node_w) = self._tables
        cfg = self.config
        outputs = np.empty((stamps.size, kernel.OUTPUTS))
        origin, spacing = self._grid_geometry()
        start, resumed = 0, False
        while True:
            status, start, speed_level, wind_level, index = kernel.advance_samples(
                stamps, kinds, rows, cfg.time_step_s, cfg.angular_acceleration_cutoff_hz,
                cfg.speed_resolution_m_s, cfg.wind_resolution_m_s, self._drag_factor, origin,
                spacing, self._scalars, self._flags, self._drives, self._deck, self._inertia,
                self._torques, self._z_v, self._z_h, out_v, res_v, up_v, down_v, dw_v, out_h,
                res_h, up_h, down_h, dw_h, node_v, node_w, self.config.wind_drag == 'quadratic',
                self.vertical.slot, self.horizontal.slot,
                self.vertical.A, self.vertical.B, self.horizontal.A, self.horizontal.B, outputs,
                self._last, start, resumed)
            if status == kernel.OK:
                return outputs
            plane = self.vertical if status == kernel.NEEDS_VERTICAL else self.horizontal
            plane.add_transition(index, speed_level, wind_level, self._aero_per_level)
            resumed = True

    def advance(self, stamp_s):
        """Integrate up to ``stamp_s`` (s) and return the :class:`Response` there."""
        stamp = self._check_stamp('advance', stamp_s, self.time_s)
        pending, self._pending = self._pending, None
        stamps, kinds, rows = [stamp], [kernel.ADVANCE], [np.zeros(kernel.ROW)]
        if pending is not None and pending[0] <= stamp:
            stamps.insert(0, pending[0])
            kinds.insert(0, kernel.DECK)
            rows.insert(0, np.concatenate(pending[1:]))
        elif pending is not None:
            self._pending = pending
        row = self._run(np.array(stamps), np.array(kinds, dtype=np.int64), np.array(rows))[-1]
        return self._response(stamp, row)

    def deck_rows(self, linear_accelerations, angular_velocities=None, orientations=None):
        """Input rows of deck samples: specific force, angular velocity, gravity reading.

        An absent angular velocity holds the current one; an absent (all-zero) orientation the
        last gravity reading given. Non-finite values are left for :meth:`invalid_rows`.
        """
        forces = np.asarray(linear_accelerations, dtype=float).reshape(-1, 3)
        n = forces.shape[0]
        omegas = (np.tile(self._deck[2], (n, 1)) if angular_velocities is None
                  else np.asarray(angular_velocities, dtype=float).reshape(n, 3))
        gravities = np.tile(self._deck[4], (n, 1))
        if orientations is not None:
            quats = np.asarray(orientations, dtype=float).reshape(n, 4)
            given = np.any(quats != 0.0, axis=1)
            norms = np.linalg.norm(quats, axis=1)
            unit = given & (norms > 0.5) & (norms < 1.5)
            gravities[unit] = gravity_readings(quats[unit], self.params.loads.gravity_m_s2)
            gravities[given & ~unit] = np.nan  # refused by invalid_rows
            last = np.maximum.accumulate(np.where(given, np.arange(n), -1))
            gravities = np.where((last >= 0)[:, None], gravities[np.maximum(last, 0)],
                                 self._deck[4])
        return np.hstack([forces, omegas, gravities])

    def invalid_rows(self, stamps_s, kinds, rows):
        """Rows the simulator refuses, as ``[(index, message)]``; the message names the input.

        Deck rows: non-finite force, angular velocity or orientation (NaN gravity reading);
        joint rows: a target outside the joint's range or not a number where given, an
        effort that is infinite; any row: a stamp going backwards against the input's last.
        """
        stamps, kinds, rows = np.asarray(stamps_s, float), np.asarray(kinds), np.asarray(rows)
        lo, hi = np.array([joint_ranges(self.params)[name] for name in JOINT_NAMES]).T
        names = {kernel.DECK: 'deck/imu', kernel.JOINTS: 'joint_commands',
                 kernel.WIND: 'wind'}
        last = {kernel.DECK: max(self._deck_time, self.time_s),
                kernel.JOINTS: self._joint_time, kernel.WIND: self._wind_time}
        fields = {kernel.DECK: (('linear_acceleration', slice(0, 3)),
                                  ('angular_velocity', slice(3, 6)),
                                  ('orientation', slice(6, 9))),
                  kernel.WIND: (('vector', slice(0, 3)),)}
        bad = []
        for kind, name in names.items():
            mine = np.flatnonzero(kinds == kind)
            if not mine.size:
                continue
            t = stamps[mine]
            previous = np.concatenate([[last[kind]], np.maximum.accumulate(t)[:-1]])
            for i in mine[~np.isfinite(t) | (t < previous)]:
                bad.append((int(i), f'{name} sample {i}: stamp {stamps[i]!r} s goes backwards '
                                    'or is not finite'))
            for field_name, columns in fields.get(kind, ()):
                for i in mine[~np.all(np.isfinite(rows[mine, columns]), axis=1)]:
                    bad.append((int(i), f'{name} sample {i}: {field_name} is not finite'))
            if kind == kernel.JOINTS:
                targets, efforts = rows[mine, :3], rows[mine, 3:5]
                outside = ~np.isnan(targets) & ~((targets >= lo) & (targets <= hi))
                for k, j in zip(*np.nonzero(outside)):
                    bad.append((int(mine[k]), f'{name} sample {mine[k]}: {JOINT_NAMES[j]} = '
                                              f'{targets[k, j]} is outside [{lo[j]}, {hi[j]}]'))
                for k, j in zip(*np.nonzero(np.isinf(efforts))):
                    bad.append((int(mine[k]), f'{name} sample {mine[k]}: effort of '
                                              f'{JOINT_NAMES[j]} is not finite'))
        return sorted(bad)

    def advance_stream(self, stamps_s, kinds, rows):
        """Apply input rows in order in one compiled call; outputs after each row (n, 9).

        ``kinds`` are ``kernel.DECK``, ``JOINTS``, ``WIND`` or ``ADVANCE``, ``rows`` as
        :data:`kernel.ROW` (deck rows from :meth:`deck_rows`). The same as calling
        ``set_deck_motion`` and ``advance``, ``set_joints``, ``set_wind`` row by row. Raises
        ValueError naming the first row :meth:`invalid_rows` refuses, before applying any.
        Output columns: tip x, tip z, tip twist, stress x and stress z at the base, the
        overlap start and the overlap end.
        """
        stamps = np.asarray(stamps_s, dtype=float).reshape(-1)
        kinds = np.asarray(kinds, dtype=np.int64).reshape(-1)
        rows = np.ascontiguousarray(rows, dtype=float).reshape(stamps.size, kernel.ROW)
        bad = self.invalid_rows(stamps, kinds, rows)
        if bad:
            raise ValueError(bad[0][1])
        self._flush_pending()
        outputs = self._run(stamps, kinds, rows)
        for kind, attr in ((kernel.DECK, '_deck_time'), (kernel.JOINTS, '_joint_time'),
                           (kernel.WIND, '_wind_time')):
            mine = stamps[kinds == kind]
            if mine.size:
                setattr(self, attr, float(mine[-1]))
        return outputs

    def advance_deck_samples(self, stamps_s, linear_accelerations, angular_velocities=None,
                             orientations=None):
        """Feed deck samples in order and return the outputs at each stamp, as arrays.

        The same as ``set_deck_motion(t, f, ω, q)`` then ``advance(t)`` per sample, in one
        compiled call. Returns a dict of (n,) arrays: ``stamp_s``, ``tip_deflection_x_m``,
        ``tip_deflection_z_m``, ``tip_torsion_rad``, ``base_stress_x_pa``,
        ``base_stress_z_pa`` and (n, 3, 2) ``section_stresses_pa``. A bad sample raises
        ValueError naming it, before any sample is used.
        """
        stamps = np.asarray(stamps_s, dtype=float).reshape(-1)
        rows = self.deck_rows(linear_accelerations, angular_velocities, orientations)
        outputs = self.advance_stream(stamps, np.full(stamps.size, kernel.DECK), rows)
        return output_arrays(stamps, outputs)

    @staticmethod
    def _response(stamp, row):
        return Response(float(stamp), float(row[0]), float(row[1]), float(row[2]),
                        float(row[3]), float(row[6]),
                        tuple((float(row[3 + i]), float(row[6 + i])) for i in range(3)))
