"""Compiled stepping loop of the :class:`~g25_dynamics.simulator.Simulator`.

One call advances both planes through a run of input rows: per internal step the joint drives
move (:func:`g25_dynamics.joints.drive_step`; the luff and slew drives carry the dead-weight
moment, a kinematic one accelerating by the torque beyond it, a torque-driven angle driven by
its effort less it), the modal basis follows the telescope length
over the precomputed grid (state projected, :mod:`g25_dynamics.reduction`), the deck reading
is interpolated between samples, the loads are formed in the boom axes and the Newmark
transition z <- A z + B s of the current configuration is applied. A configuration (length,
telescope speed, wind damping) met for the first time has no transition yet: the loop then
returns early with its key, the simulator files it and calls again to resume.

Time is the simulator's own clock, seconds since its start; the clock is the count of steps
taken (``KernelState.steps``), never a sum of steps, so a stamp's sub-steps do not depend on
where the record started.

Input rows (:data:`ROW` values, by kind):

* ``DECK``: specific force (3, m/s^2), angular velocity (3, rad/s), orientation quaternion
  x, y, z, w (4), and in column ``DECK_GIVEN`` the bits ``OMEGA_GIVEN``, ``ORIENTATION_GIVEN``
  of what the sample gives (an absent angular velocity holds the last one, an absent
  orientation the last gravity reading);
* ``JOINTS``: target positions (3: luff rad, slew rad, telescope m), velocities (3), efforts
  (3), NaN where not given, and in column ``JOINT_GIVEN`` a bit per given column;
* ``WIND``: wind velocity (3, m/s in ``deck``) and, where column ``WIND_FIELD_GIVEN`` is 1,
  in columns 3 to 3 + ``WIND_POINTS`` the wind along the boom as factors on that velocity at
  ``WIND_POINTS`` points evenly spaced from the hinge (``KernelOptions.wind_point_spacing``),
  linear between them at the nodes (:mod:`g25_dynamics.turbulence`); ``ADVANCE``: only the
  stamp.
"""
from collections import namedtuple
import math

import numba
import numpy as np

from g25_dynamics.joints import drive_step, servo_reference, stream_command

OK, NEEDS_VERTICAL, NEEDS_HORIZONTAL = 0, 1, 2
ADVANCE, DECK, JOINTS, WIND = 0, 1, 2, 3
"""Kinds of input rows: a time to advance to, a deck sample, joint targets/efforts, wind."""
ROW = 12
"""Values per input row (layouts in the module docstring)."""
DECK_GIVEN, JOINT_GIVEN, WIND_FIELD_GIVEN = 10, 9, 11
"""Columns of the given-bits of deck and joint rows and of a wind row's field."""
WIND_POINTS = 8
"""Points along the boom of a wind row's field (columns 3 to 10)."""
OMEGA_GIVEN, ORIENTATION_GIVEN = 1, 2
OUTPUTS = 9
"""Per sample: tip x, tip z, tip twist, stress x at 3 sections, stress z at 3 sections."""
CORIOLIS_V, CORIOLIS_H = 3, 4
"""Load columns of the T-boom's Coriolis load (``reduction.*_LOADS``); a drive torque is the
next column, then the winch-acceleration columns (:class:`~g25_dynamics.transitions.PlaneSystem`)."""

(POSITION, VELOCITY, ACCELERATION, TARGET, RATE, MAX_ACCELERATION, BANDWIDTH, COMMAND_RATE,
 COMMAND_TIME, COMMAND_INTERVAL) = range(10)
"""Rows of ``KernelState.drives`` (10, 3); columns luff, slew, telescope. ``BANDWIDTH``: the
servo's natural frequency (rad/s, :func:`~g25_dynamics.joints.drive_step`); the latest
command ``TARGET`` at ``COMMAND_TIME`` (s, :data:`NEVER` before the first), its stream's
slope ``COMMAND_RATE`` (per s) and interval ``COMMAND_INTERVAL`` (s;
:func:`~g25_dynamics.joints.stream_command`, :func:`~g25_dynamics.joints.servo_reference`)."""
NEVER = -1.0e9
"""``COMMAND_TIME`` of a drive not commanded yet (s): finite, so the state stays finite, and
far enough back that its first command is a target."""
PREVIOUS_FORCE, FORCE, ANGULAR_VELOCITY, ANGULAR_ACCELERATION, GRAVITY, WIND_VELOCITY = range(6)
"""Rows of ``KernelState.deck`` (6, 3): the deck readings in frame ``deck`` (m/s^2, rad/s,
rad/s^2 low-passed, the gravity reading, the wind in m/s)."""

KernelState = namedtuple('KernelState', [
    'steps',          # int64 (1,): internal steps taken since the start; time = steps * dt
    'grid_index',     # int64 (1,): length-grid point whose modal basis is in use
    'awaiting_deck',  # int64 (1,): 1 until the first deck sample
    'deck_time_s',    # (2,): times of the previous and the latest deck sample (s)
    'tip_force_n',    # (1,): vertical point force at the tip (N, negative down)
    'efforts',        # (2,): luff and slew drive efforts (N m) of a torque drive
    'drives',         # (10, 3): rows POSITION ... COMMAND_INTERVAL
    'deck',           # (6, 3): rows PREVIOUS_FORCE ... WIND_VELOCITY
    'z_vertical',     # (3 n_v,): vertical plane state [q, dq/dt, d2q/dt2]
    'z_horizontal',   # (3 n_h,): horizontal plane state
    'last',           # (OUTPUTS,): the latest response
    'wind_field',     # (1 + WIND_POINTS,): 1 if a field is in force, then its factors
])
"""The simulator's whole state: every array is changed in place by :func:`advance_samples`."""

KernelOptions = namedtuple('KernelOptions', [
    'dt', 'cutoff_hz', 'speed_resolution', 'wind_resolution', 'drag_factor', 'grid_origin',
    'grid_spacing', 'gravity', 'quadratic_drag', 'luff_torque_driven', 'slew_torque_driven',
    'dead_weight', 'luff_drive_torque', 'slew_drive_torque', 'wind_point_spacing', 'newmark'])
"""Constants of a configuration: step (s), angular-acceleration cut-off (Hz), speed and wind
resolutions (m/s), 1/2 rho C_D L_eff, first grid length and spacing (m), g (m/s^2), the drive
and drag switches, the luff and slew drive torques (N m: the limits of the drives, which also
carry the dead-weight moment), the spacing of a wind field's points along the boom (m), and
the Newmark constants a0, a2, a3, a6, a7 of the step (thesis App. B.4,
:func:`g25_dynamics.newmark.newmark_constants`)."""

PlaneTables = namedtuple('PlaneTables', [
    'outputs', 'residual', 'up', 'down', 'dead_weight', 'node_velocity', 'node_wind',
    'node_position', 'inertia', 'dead_weight_moment', 'slot', 'A', 'B', 'decoupled'])
"""Tables of one plane indexed by grid point: ``outputs`` (G, m, n), ``residual`` (G, m, k),
transfers ``up``/``down`` (G-1, n, n), ``dead_weight`` (G, m) static output per unit
gravity, ``node_velocity``/``node_wind`` (quadratic drag, horizontal), ``node_position``
(G, nodes) the nodes' distances from the hinge (m), ``inertia`` (G,) about
the drive axis, ``dead_weight_moment`` (G, 1 + n): the boom's weight moment about it per unit
gravity (kg m, :func:`g25_dynamics.beam.dead_weight_moment`), then the mass centre's
displacement normal to the boom per modal coordinate (kg, ∫ ρA w dy = Φᵀ M r); transitions ``A`` (C, 3N, 3N), ``B`` (C, 3N, K) in slots ``slot`` (G, speed
levels, wind levels); ``decoupled`` (C,): whether a transition's displacement rows couple
each coordinate with itself only (:func:`g25_dynamics.transitions.decoupled`)."""


@numba.njit(cache=True)
def boom_axes(luff, slew):
    """Unit vectors x_b, y_b, z_b of the luffed, slewed boom in frame ``deck`` (3, 3)."""
    axes = np.empty((3, 3))
    _fill_boom_axes(axes, luff, slew)
    return axes


@numba.njit(cache=True, inline='always')
def _fill_boom_axes(axes, luff, slew):
    """:func:`boom_axes` into ``axes`` (the step loop allocates nothing)."""
    cs, ss, cl, sl = math.cos(slew), math.sin(slew), math.cos(luff), math.sin(luff)
    axes[0, 0], axes[0, 1], axes[0, 2] = cs, ss, 0.0
    axes[1, 0], axes[1, 1], axes[1, 2] = -cl * ss, cl * cs, sl
    axes[2, 0], axes[2, 1], axes[2, 2] = sl * ss, -sl * cs, cl


@numba.njit(cache=True, inline='always')
def _axes_at(axes, angles, luff, slew):
    """:func:`_fill_boom_axes` unless ``axes`` already hold those of ``angles`` (luff, slew:
    updated; NaN at first): at rest or at a fixed pose a step then takes no trigonometry."""
    if luff != angles[0] or slew != angles[1]:
        _fill_boom_axes(axes, luff, slew)
        angles[0], angles[1] = luff, slew


@numba.njit(cache=True)
def _dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@numba.njit(cache=True)
def _project(z, n_all, offset, P):
    """Apply a modal transfer P to displacement, velocity and acceleration of a plane state."""
    out = z.copy()
    n = P.shape[0]
    for block in range(3):
        base = block * n_all + offset
        out[base:base + n] = P @ z[base:base + n]
    return out


@numba.njit(cache=True, inline='always')
def _plane_outputs(z, n_all, torque, sign, out, res, loads, result):
    """Reported quantities of a plane into ``result``: c Φ q plus the static correction of
    the loads (the rigid acceleration of a torque drive loads the truncated modes as the
    deck's does). Explicit loops: a BLAS call per product costs more at these sizes (at most
    7 x 10), and an array per output sample more than the products."""
    offset = 1 if torque else 0
    for r in range(out.shape[0]):
        total = 0.0
        for c in range(out.shape[1]):
            total += out[r, c] * z[offset + c]
        for c in range(res.shape[1]):
            load = loads[c] + sign * z[2 * n_all] if torque and c == 1 else loads[c]
            total += res[r, c] * load
        result[r] = total


@numba.njit(cache=True, inline='always')
def _add_dead_weight(result, table, length, grid_origin, grid_spacing, gravity_normal):
    """Add the static dead-weight response at ``length`` (m) to ``result``, linear between
    grid lengths.

    ``table`` (G, m) is the static output per unit base acceleration at each grid length;
    ``gravity_normal`` (m/s^2) the component of the gravity reading normal to the boom.
    Gravity is slow beside the gangway's modes, so its response is the static one at the
    exact length: it follows the telescope without the grid's steps.
    """
    i, j, w = _grid_point(table.shape[0], length, grid_origin, grid_spacing)
    for k in range(result.size):
        result[k] += -gravity_normal * ((1.0 - w) * table[i, k] + w * table[j, k])


@numba.njit(cache=True)
def _grid_point(count, length, grid_origin, grid_spacing):
    """Neighbouring grid points i, j and weight w of ``length`` (m) on a grid of ``count``
    lengths: the value there is (1 - w) table[i] + w table[j]."""
    last = count - 1
    if last == 0:
        return 0, 0, 0.0
    u = min(max((length - grid_origin) / grid_spacing, 0.0), float(last))
    i = min(int(math.floor(u)), last - 1)
    return i, i + 1, u - i


@numba.njit(cache=True)
def dead_weight_moment(table, length, grid_origin, grid_spacing, gravity_normal):
    """Moment of the boom's weight about the drive axis at ``length`` (N m), g_n ∫ ρA y dy.

    ``table`` (G,) holds :func:`g25_dynamics.beam.dead_weight_moment` per unit gravity at the
    grid lengths, linear between them as the static dead weight is; ``gravity_normal``
    (m/s^2) the gravity reading's component normal to the boom in the drive's plane.
    """
    i, j, w = _grid_point(table.shape[0], length, grid_origin, grid_spacing)
    return gravity_normal * ((1.0 - w) * table[i] + w * table[j])


@numba.njit(cache=True, inline='always')
def _mass_centre(table, index, z):
    """∫ ρA w dy (kg m) of the elastic modal coordinates z[1:] of a torque-driven plane."""
    total = 0.0
    for c in range(table.shape[1]):
        total += table[index, c] * z[1 + c]
    return total


@numba.njit(cache=True)
def drive_acceleration(torque, moment, inertia):
    """Acceleration limit of a drive (rad/s^2): the torque it has beyond the dead-weight
    moment it carries, in either direction, on the rigid inertia (eq. 4.30, 4.33)."""
    return max(torque - abs(moment), 0.0) / inertia


@numba.njit(cache=True)
def gravity_reading(q, gravity):
    """What an accelerometer at rest reads of gravity in ``deck``: R^T (0, 0, g) (m/s^2), for
    the quaternion ``q`` (x, y, z, w, normalized here) rotating ``deck`` into the world frame
    (REP-103); R^T e_z is the third row of R."""
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    x, y, z, w = q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm
    out = np.empty(3)
    out[0] = gravity * 2.0 * (x * z - y * w)
    out[1] = gravity * 2.0 * (y * z + x * w)
    out[2] = gravity * (1.0 - 2.0 * (x * x + y * y))
    return out


@numba.njit(cache=True)
def field_at(field, positions, spacing):
    """Factors (nodes,) of a wind field (``KernelState.wind_field``) at ``positions`` (m from
    the hinge), linear between its points ``spacing`` (m) apart, constant past the last."""
    last = field.size - 2
    out = np.empty(positions.size)
    for n in range(positions.size):
        u = min(max(positions[n] / spacing, 0.0), float(last))
        k = min(int(u), last - 1)
        w = u - k
        out[n] = (1.0 - w) * field[1 + k] + w * field[2 + k]
    return out


@numba.njit(cache=True)
def field_mean(field, length, spacing):
    """Mean factor of a wind field over its points on a boom of ``length`` (m)."""
    total, count = 0.0, 0
    for k in range(field.size - 1):
        if k * spacing <= length + 1e-9:
            total += field[1 + k]
            count += 1
    return total / count


@numba.njit(cache=True, fastmath={'reassoc', 'contract'})
def _newmark_step(A, B, z, loads, n_loads, newmark, scratch, decoupled):
    """z <- A z + B s, the Newmark step (in place, through ``scratch``) with the first
    ``n_loads`` load columns (the rest zero). Only the displacement rows of the transition
    are dense (:meth:`g25_dynamics.newmark.Newmark.transition`); the acceleration and
    velocity follow from the new displacement as in the step itself (App. B.4:
    ẍ' = a0 (x' - x) - a2 ẋ - a3 ẍ, ẋ' = ẋ + a6 ẍ + a7 ẍ'), a third of the work of the
    whole map. ``decoupled``: each displacement row takes only its own coordinate's x, ẋ, ẍ
    (classical modes at rest: the other entries are exact zeros). Explicit loops: the
    matrices are small (a dozen rows) and a BLAS call per step costs more; the sums may be
    reassociated (vectorized), the one freedom given to the compiler here."""
    a0, a2, a3, a6, a7 = newmark
    n = z.size // 3
    for r in range(n):
        total = 0.0
        if decoupled:
            total = A[r, r] * z[r] + A[r, n + r] * z[n + r] + A[r, 2 * n + r] * z[2 * n + r]
        else:
            for c in range(3 * n):
                total += A[r, c] * z[c]
        for c in range(n_loads):
            total += B[r, c] * loads[c]
        scratch[r] = total
    for r in range(n):
        x, v, acc = z[r], z[n + r], z[2 * n + r]
        acc_next = a0 * (scratch[r] - x) - a2 * v - a3 * acc
        z[r], z[n + r], z[2 * n + r] = scratch[r], v + a6 * acc + a7 * acc_next, acc_next


@numba.njit(cache=True, inline='always')
def _apply_deck(deck, deck_time_s, steps, awaiting_deck, row, stamp, options):
    """Take a deck sample at ``stamp``: the readings and the filtered angular acceleration."""
    given = int(row[DECK_GIVEN])
    first = awaiting_deck[0] == 1
    previous = steps[0] * options.dt if first else deck_time_s[1]
    interval = stamp - previous
    omega = row[3:6] if given & OMEGA_GIVEN else deck[ANGULAR_VELOCITY]  # views: no array
    if not first and interval > 0:
        gain = 1.0 - math.exp(-2.0 * math.pi * options.cutoff_hz * interval)
        for c in range(3):
            deck[ANGULAR_ACCELERATION, c] += gain * (
                (omega[c] - deck[ANGULAR_VELOCITY, c]) / interval - deck[ANGULAR_ACCELERATION, c])
    deck[PREVIOUS_FORCE] = deck[FORCE]
    deck[FORCE] = row[0:3]
    deck[ANGULAR_VELOCITY] = omega
    if given & ORIENTATION_GIVEN:
        deck[GRAVITY] = gravity_reading(row[6:10], options.gravity)
    deck_time_s[0], deck_time_s[1] = previous, stamp
    awaiting_deck[0] = 0


@numba.njit(cache=True, inline='always')
def _apply_joints(drives, efforts, row, options, stamp):
    """Joint targets and efforts from the time reached, of a command stamped ``stamp`` (s;
    a torque-driven angle has no target)."""
    given = int(row[JOINT_GIVEN])
    for j in range(3):
        torque_driven = (j == 0 and options.luff_torque_driven) or \
            (j == 1 and options.slew_torque_driven)
        if given & (1 << j) and not torque_driven:
            drives[COMMAND_RATE, j], drives[COMMAND_INTERVAL, j] = stream_command(
                drives[TARGET, j], drives[COMMAND_TIME, j], drives[COMMAND_INTERVAL, j], row[j],
                stamp)
            drives[TARGET, j], drives[COMMAND_TIME, j] = row[j], stamp
    for j in range(2):
        if given & (1 << (6 + j)):
            efforts[j] = row[6 + j]


@numba.njit(cache=True, inline='always')
def _respond(z_v, z_h, drives, gravity, g, options, out_v, res_v, dead_v, out_h, res_h,
             dead_h, loads_v, loads_h, last, v, h, axes, angles):
    """The response at the time reached into ``last``: both planes at grid point ``g``, dead
    weight added when on (``v``, ``h``, ``axes`` with its ``angles``: buffers)."""
    _plane_outputs(z_v, z_v.size // 3, options.luff_torque_driven, -1.0, out_v[g], res_v[g],
                   loads_v, v)
    _plane_outputs(z_h, z_h.size // 3, options.slew_torque_driven, 1.0, out_h[g], res_h[g],
                   loads_h, h)
    if options.dead_weight:
        _axes_at(axes, angles, drives[POSITION, 0], drives[POSITION, 1])
        _add_dead_weight(v, dead_v, drives[POSITION, 2], options.grid_origin,
                         options.grid_spacing, _dot3(gravity, axes[2]))
        _add_dead_weight(h, dead_h, drives[POSITION, 2], options.grid_origin,
                         options.grid_spacing, _dot3(gravity, axes[0]))
    last[0], last[1], last[2] = h[0], v[0], h[1]
    for c in range(3):
        last[3 + c] = h[2 + c]
        last[6 + c] = v[1 + c]


@numba.njit(cache=True)
def respond(state, options, vertical, horizontal, loads_v, loads_h):
    """The response at the time reached into ``state.last``."""
    _respond(state.z_vertical, state.z_horizontal, state.drives, state.deck[GRAVITY],
             state.grid_index[0], options, vertical.outputs, vertical.residual,
             vertical.dead_weight, horizontal.outputs, horizontal.residual,
             horizontal.dead_weight, loads_v, loads_h, state.last,
             np.empty(vertical.outputs.shape[1]), np.empty(horizontal.outputs.shape[1]),
             np.empty((3, 3)), np.full(2, np.nan))


@numba.njit(cache=True)
def advance_samples(stamps, kinds, rows, options, state, vertical, horizontal, loads_v,
                    loads_h, outputs, start, resumed):
    """Apply input rows ``start:`` in order; returns (status, row, speed level, wind level, index).

    Joint and wind rows apply from the time reached (a joint row's stamp is its command's
    time, which the drives' servo references count from); a deck or ADVANCE row advances to its
    stamp (s since the start) in whole steps of ``options.dt`` (the step count at a stamp is
    floor(stamp / dt)). ``outputs[i]`` receives the response after row i. ``loads_v`` and
    ``loads_h`` hold each plane's load scalars of the last step (see
    :class:`~g25_dynamics.transitions.PlaneSystem`). The dynamics see the deck reading less
    gravity; with dead weight on, the static response to gravity at the exact length and
    angles is added to the outputs. With quadratic drag the wind load is
    1/2 rho C_D L_eff (V - v')|V - v'| per node: its steady part V|V| is the wind load, the
    rest enters as modal forces after the other horizontal loads, and the linear aerodynamic
    damping is off. On a NEEDS_* status the loop stopped before a step whose transition is
    missing (at that row, grid index and levels): call again with ``start`` = that row and
    ``resumed`` = True.
    """
    # The arrays, unpacked once: the step loop then touches no tuple (no reference counts).
    drives, deck, steps, grid_index = state.drives, state.deck, state.steps, state.grid_index
    deck_time, z_v, z_h = state.deck_time_s, state.z_vertical, state.z_horizontal
    A_v, B_v, slot_v, up_v, down_v = (vertical.A, vertical.B, vertical.slot, vertical.up,
                                      vertical.down)
    A_h, B_h, slot_h, up_h, down_h = (horizontal.A, horizontal.B, horizontal.slot,
                                      horizontal.up, horizontal.down)
    decoupled_v, decoupled_h = vertical.decoupled, horizontal.decoupled
    inertia_v, inertia_h = vertical.inertia, horizontal.inertia
    moment_v, moment_h = vertical.dead_weight_moment[:, 0], horizontal.dead_weight_moment[:, 0]
    centre_v, centre_h = vertical.dead_weight_moment[:, 1:], horizontal.dead_weight_moment[:, 1:]
    node_velocity, node_wind = horizontal.node_velocity, horizontal.node_wind
    out_v, res_v, dead_v = vertical.outputs, vertical.residual, vertical.dead_weight
    out_h, res_h, dead_h = horizontal.outputs, horizontal.residual, horizontal.dead_weight
    awaiting, efforts, last = state.awaiting_deck, state.efforts, state.last
    tip_force, wind_field = state.tip_force_n, state.wind_field
    node_position = horizontal.node_position
    f, moved, axes, end_axes = np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    v_out, h_out, out_axes = np.empty(out_v.shape[1]), np.empty(out_h.shape[1]), np.empty((3, 3))
    angles, out_angles = np.full(2, np.nan), np.full(2, np.nan)
    scratch = np.empty(max(z_v.size, z_h.size) // 3)
    dt = options.dt
    torque_v, torque_h = options.luff_torque_driven, options.slew_torque_driven
    n_v_all, n_h_all = z_v.size // 3, z_h.size // 3
    modes_v, modes_h = out_v.shape[2], out_h.shape[2]
    winch_v = CORIOLIS_V + 1 + (1 if torque_v else 0)
    winch_h = CORIOLIS_H + 1 + (1 if torque_h else 0)
    last_index = up_v.shape[0]
    speed_top = (slot_v.shape[1] - 1) // 2
    wind_top = slot_h.shape[2] - 1
    for i in range(start, stamps.size):
        kind = kinds[i]
        if kind == JOINTS:
            _apply_joints(drives, efforts, rows[i], options, stamps[i])
            outputs[i] = last
            resumed = False
            continue
        if kind == WIND:
            deck[WIND_VELOCITY] = rows[i, :3]
            wind_field[0] = rows[i, WIND_FIELD_GIVEN]
            if wind_field[0] != 0.0:
                wind_field[1:] = rows[i, 3:3 + WIND_POINTS]
            outputs[i] = last
            resumed = False
            continue
        if kind == DECK and not (resumed and i == start):
            _apply_deck(deck, deck_time, steps, awaiting, rows[i], stamps[i], options)
        target = int(math.floor(stamps[i] / dt + 1e-9))
        stepped = False
        while steps[0] < target:
            # Drives (kinematic ones: a torque-driven angle is a state of its plane).
            moved[:] = drives[:3]
            for j in range(3):
                if not ((j == 0 and torque_v) or (j == 1 and torque_h)):
                    reference = servo_reference(drives[TARGET, j], drives[COMMAND_RATE, j],
                                                drives[COMMAND_TIME, j],
                                                drives[COMMAND_INTERVAL, j], steps[0] * dt)
                    if drives[POSITION, j] == reference and drives[VELOCITY, j] == 0.0:
                        moved[ACCELERATION, j] = 0.0  # at rest on it: drive_step's own result
                        continue
                    moved[POSITION, j], moved[VELOCITY, j], moved[ACCELERATION, j] = \
                        drive_step(drives[POSITION, j], drives[VELOCITY, j], reference,
                                   drives[RATE, j], drives[MAX_ACCELERATION, j],
                                   drives[BANDWIDTH, j], dt)
            index = min(max(int(round((moved[POSITION, 2] - options.grid_origin)
                                      / options.grid_spacing)), 0), last_index)
            speed_level = min(max(int(round(moved[VELOCITY, 2] / options.speed_resolution)),
                                  -speed_top), speed_top)
            _axes_at(axes, angles, moved[POSITION, 0], moved[POSITION, 1])
            normal = _dot3(deck[WIND_VELOCITY], axes[0])
            wind_level = 0 if options.quadratic_drag else min(
                int(round(abs(normal) / options.wind_resolution)), wind_top)
            slot_vertical = slot_v[index, speed_level + speed_top, 0]
            slot_horizontal = slot_h[index, speed_level + speed_top, wind_level]
            if slot_vertical < 0:
                return NEEDS_VERTICAL, i, speed_level, 0, index
            if slot_horizontal < 0:
                return NEEDS_HORIZONTAL, i, speed_level, wind_level, index
            drives[:3] = moved
            while grid_index[0] != index:
                g = grid_index[0]
                up = index > g
                z_v[:] = _project(z_v, n_v_all, 1 if torque_v else 0,
                                  up_v[g] if up else down_v[g - 1])
                z_h[:] = _project(z_h, n_h_all, 1 if torque_h else 0,
                                  up_h[g] if up else down_h[g - 1])
                grid_index[0] = g + 1 if up else g - 1
            # The drives carry the dead-weight moment (thesis 4.4.1). A torque-driven angle
            # meets it at the angle Newmark predicts for the step's end (second order: the
            # moment of the start angle would lag it by a step, a drift of the rest angle).
            ends = axes
            if torque_v or torque_h:
                luff_end, slew_end = moved[POSITION, 0], moved[POSITION, 1]
                if torque_v:
                    luff_end = z_v[0] + dt * z_v[n_v_all] + 0.5 * dt * dt * z_v[2 * n_v_all]
                if torque_h:
                    slew_end = z_h[0] + dt * z_h[n_h_all] + 0.5 * dt * dt * z_h[2 * n_h_all]
                _fill_boom_axes(end_axes, luff_end, slew_end)
                ends = end_axes
            length = moved[POSITION, 2]
            weight_v = dead_weight_moment(moment_v, length, options.grid_origin,
                                          options.grid_spacing, _dot3(deck[GRAVITY], ends[2]))
            weight_h = dead_weight_moment(moment_h, length, options.grid_origin,
                                          options.grid_spacing, _dot3(deck[GRAVITY], ends[0]))
            drives[MAX_ACCELERATION, 0] = drive_acceleration(options.luff_drive_torque,
                                                             weight_v, inertia_v[index])
            drives[MAX_ACCELERATION, 1] = drive_acceleration(options.slew_drive_torque,
                                                             weight_h, inertia_h[index])
            # On a torque-driven angle the weight acts where the boom is: the elastic
            # displacement of its mass centre ∫ ρA w dy, lever along the boom (first order).
            if torque_v:
                weight_v -= _dot3(deck[GRAVITY], ends[1]) * _mass_centre(centre_v, index, z_v)
            if torque_h:
                weight_h -= _dot3(deck[GRAVITY], ends[1]) * _mass_centre(centre_h, index, z_h)
            # Loads at the end of the step: deck reading interpolated between samples.
            t_next = (steps[0] + 1) * dt
            span = deck_time[1] - deck_time[0]
            frac = 1.0 if span <= 0 else min(1.0, max(0.0, (t_next - deck_time[0]) / span))
            for c in range(3):
                f[c] = deck[PREVIOUS_FORCE, c] + frac * (deck[FORCE, c] - deck[PREVIOUS_FORCE, c]) \
                    - deck[GRAVITY, c]
            pitch = _dot3(deck[ANGULAR_ACCELERATION], axes[0]) + \
                (0.0 if torque_v else drives[ACCELERATION, 0])
            yaw = _dot3(deck[ANGULAR_ACCELERATION], axes[2]) + \
                (0.0 if torque_h else drives[ACCELERATION, 1] * math.cos(drives[POSITION, 0]))
            loads_v[0] = -_dot3(f, axes[2])
            loads_v[1] = -pitch
            loads_v[2] = tip_force[0]
            loads_h[0] = -_dot3(f, axes[0])
            loads_h[1] = yaw
            # A wind field along the boom: its mean over the boom is the uniform drag.
            field_on = wind_field[0] != 0.0
            mean_normal = normal * field_mean(wind_field, length, options.wind_point_spacing) \
                if field_on else normal
            steady = mean_normal * abs(mean_normal)
            loads_h[2] = options.drag_factor * mean_normal * abs(mean_normal)  # as before, bitwise
            if options.quadratic_drag:
                # The steady drag keeps its exact static response (load 2); what the
                # structure's own velocity and the field's variation along the boom change in
                # it enter as modal forces.
                n_h = node_wind.shape[1]
                first = n_h_all + (1 if torque_h else 0)
                relative = -(node_velocity[index] @ z_h[first:first + n_h])
                if field_on:
                    relative += normal * field_at(wind_field, node_position[index],
                                                  options.wind_point_spacing)
                else:
                    relative += normal
                loads_h[loads_h.size - n_h:] = node_wind[index] @ (
                    options.drag_factor * (relative * np.abs(relative) - steady))
            # The weight turns the boom down (-luff) and, pulling along -x_b (a gravity
            # reading along +x_b, a rolled deck), towards +slew.
            if torque_v:
                loads_v[CORIOLIS_V + 1] = efforts[0] - weight_v
            if torque_h:
                loads_h[CORIOLIS_H + 1] = efforts[1] + weight_h
            # The T-boom running out at U along a boom turning at Ω: Coriolis 2 Ω x U (a
            # torque-driven rotation at its rate of the step before), and the winch's
            # acceleration U̇ on the modal state of the step before.
            speed, speed_rate = drives[VELOCITY, 2], drives[ACCELERATION, 2]
            loads_v[CORIOLIS_V] = -2.0 * speed * (
                _dot3(deck[ANGULAR_VELOCITY], axes[0]) + drives[VELOCITY, 0])
            loads_h[CORIOLIS_H] = 2.0 * speed * (
                _dot3(deck[ANGULAR_VELOCITY], axes[2]) + drives[VELOCITY, 1]
                * (1.0 if torque_h else math.cos(drives[POSITION, 0])))
            offset_v, offset_h = 1 if torque_v else 0, 1 if torque_h else 0
            for c in range(modes_v):
                loads_v[winch_v + c] = speed_rate * z_v[offset_v + c]
            for c in range(modes_h):
                loads_h[winch_h + c] = speed_rate * z_h[offset_h + c]
            accelerating = speed_rate != 0.0
            _newmark_step(A_v[slot_vertical], B_v[slot_vertical], z_v, loads_v,
                          loads_v.size if accelerating else winch_v, options.newmark, scratch,
                          decoupled_v[slot_vertical])
            _newmark_step(A_h[slot_horizontal], B_h[slot_horizontal], z_h, loads_h,
                          loads_h.size if accelerating or options.quadratic_drag else winch_h,
                          options.newmark, scratch, decoupled_h[slot_horizontal])
            if torque_v:
                drives[POSITION, 0] = drives[TARGET, 0] = z_v[0]
                drives[VELOCITY, 0], drives[ACCELERATION, 0] = z_v[n_v_all], z_v[2 * n_v_all]
            if torque_h:
                drives[POSITION, 1] = drives[TARGET, 1] = z_h[0]
                drives[VELOCITY, 1], drives[ACCELERATION, 1] = z_h[n_h_all], z_h[2 * n_h_all]
            steps[0] += 1
            stepped = True
        if stepped:
            _respond(z_v, z_h, drives, deck[GRAVITY], grid_index[0], options, out_v, res_v,
                     dead_v, out_h, res_h, dead_h, loads_v, loads_h, last, v_out, h_out,
                     out_axes, out_angles)
        outputs[i] = last
        resumed = False
    return OK, stamps.size, 0, 0, grid_index[0]
