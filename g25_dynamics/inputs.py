"""What an input must be to be applied, and the refusal that says why it is not.

The contract's input rules, one implementation for every path: the simulator node checks one
message at a time, ``g25 replay`` a whole bag at once, and :class:`~g25_dynamics.simulator.
Simulator` its direct callers; all of them call the compiled :func:`value_refusal` (values) and
:func:`admit` (values, then the stamp against the last accepted one of the same input).

Inputs are rows of :data:`g25_dynamics.kernel.ROW` values (the layouts are in that module);
a check returns a reason code (0: accepted, else ``REASONS[code - 1]``) and the column at
fault, from which :func:`refusal` writes the message.
"""
from collections import namedtuple
import math

import numba
import numpy as np

from g25_dynamics import kernel
from g25_dynamics.joints import JOINT_NAMES

REASONS = ('not_finite', 'out_of_range', 'unknown_joint', 'malformed', 'stamp_backwards',
           'stamp_future')
"""Why an input was refused; each has its own counter in ``/diagnostics``."""
NOT_FINITE, OUT_OF_RANGE, UNKNOWN_JOINT, MALFORMED, STAMP_BACKWARDS, STAMP_FUTURE = range(1, 7)

STRESS = 4
"""Kind of a base-stress row (``g25/base_stress``: σ_x, σ_z in Pa), beside the kernel's kinds."""
MEASURED_STRAIN = 5
"""Kind of a measured-strain row (``g25/measured/base_strain``: ε_x, ε_z, dimensionless, and
in column 2 Young's modulus E in Pa, which makes them stress: :func:`strain_row`)."""
KINDS = 6

MAX_SPECIFIC_FORCE_M_S2 = 100.0
"""|specific force| beyond which a deck reading is no vessel motion (contract: 100 m/s^2)."""
MAX_ANGULAR_VELOCITY_RAD_S = 10.0
"""|angular velocity| beyond which a deck reading is no vessel motion (rad/s; ~95 rpm)."""
MAX_WIND_M_S = 100.0
"""|wind| beyond which a wind reading is not air (contract: 100 m/s)."""
MAX_STRESS_PA = 1.0e10
"""|stress| beyond which a base-stress sample is no steel (contract: 10 GPa)."""
QUATERNION_NORM = (0.5, 1.5)
"""An orientation whose norm is outside this is not a rotation (it is normalized inside)."""

INPUT_NAMES = {kernel.DECK: 'deck/imu', kernel.JOINTS: 'gangway/joint_commands',
               kernel.WIND: 'wind', STRESS: 'g25/base_stress',
               MEASURED_STRAIN: 'g25/measured/base_strain'}
COLUMN_NAMES = {
    kernel.DECK: tuple(f'{field}.{axis}' for field, axes in (
        ('linear_acceleration', 'xyz'), ('angular_velocity', 'xyz'), ('orientation', 'xyzw'))
        for axis in axes),
    kernel.JOINTS: tuple(f'{field} of {joint}' for field in ('position', 'velocity', 'effort')
                         for joint in JOINT_NAMES),
    kernel.WIND: ('vector.x', 'vector.y', 'vector.z') +
    tuple(f'field factor {k}' for k in range(kernel.WIND_POINTS)),
    STRESS: ('vector.x', 'vector.z'),
    MEASURED_STRAIN: ('vector.x', 'vector.z'),
}

InputBounds = namedtuple('InputBounds', ['joint_low', 'joint_high'])
"""Per-gangway bounds of :func:`value_refusal`: the joints' ranges (3,) (rad, rad, m)."""


class Refusal(ValueError):
    """An input refused whole; ``reason`` is one of :data:`REASONS`, the text names the field."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason


def joint_ranges(params):
    """``{joint: (lowest, highest)}`` the joints may be commanded to (rad, rad, m)."""
    ext, j = params.extension, params.joints
    return {'luff': (j.luff_min_rad, j.luff_max_rad), 'slew': (-math.inf, math.inf),
            'telescope': (ext.retracted_length_m, ext.extended_length_m)}


def input_bounds(params):
    """The :class:`InputBounds` of a gangway."""
    low, high = np.array([joint_ranges(params)[name] for name in JOINT_NAMES]).T
    return InputBounds(low, high)


@numba.njit(cache=True)
def _norm(row, lo, hi):
    total = 0.0
    for c in range(lo, hi):
        total += row[c] * row[c]
    return math.sqrt(total)


@numba.njit(cache=True)
def _first_not_finite(row, lo, hi):
    for c in range(lo, hi):
        if not math.isfinite(row[c]):
            return c
    return -1


@numba.njit(cache=True)
def value_refusal(kind, row, joint_low, joint_high):
    """(reason code, column) of a row's values: (0, -1) if they may be applied.

    Deck: specific force always given, angular velocity and orientation where their bit of
    column ``DECK_GIVEN`` is set; joints: the columns whose bit of ``JOINT_GIVEN`` is set,
    positions within ``joint_low``..``joint_high``; wind: the velocity; stress: σ_x, σ_z;
    measured strain: ε_x, ε_z, out of range where |ε| E is (the stress bound).
    """
    if kind == kernel.DECK:
        given = int(row[kernel.DECK_GIVEN])
        spans = ((0, 3, True), (3, 6, given & kernel.OMEGA_GIVEN != 0),
                 (6, 10, given & kernel.ORIENTATION_GIVEN != 0))
        for lo, hi, present in spans:
            if present:
                c = _first_not_finite(row, lo, hi)
                if c >= 0:
                    return NOT_FINITE, c
        if _norm(row, 0, 3) > MAX_SPECIFIC_FORCE_M_S2:
            return OUT_OF_RANGE, 0
        if given & kernel.OMEGA_GIVEN and _norm(row, 3, 6) > MAX_ANGULAR_VELOCITY_RAD_S:
            return OUT_OF_RANGE, 3
        if given & kernel.ORIENTATION_GIVEN:
            q = _norm(row, 6, 10)
            if not QUATERNION_NORM[0] < q < QUATERNION_NORM[1]:
                return OUT_OF_RANGE, 6
        return 0, -1
    if kind == kernel.JOINTS:
        given = int(row[kernel.JOINT_GIVEN])
        for c in range(9):
            if given & (1 << c) and not math.isfinite(row[c]):
                return NOT_FINITE, c
        for j in range(3):
            if given & (1 << j) and not joint_low[j] <= row[j] <= joint_high[j]:
                return OUT_OF_RANGE, j
        return 0, -1
    if kind == kernel.WIND:
        c = _first_not_finite(row, 0, 3)
        if c >= 0:
            return NOT_FINITE, c
        speed = _norm(row, 0, 3)
        if speed > MAX_WIND_M_S:
            return OUT_OF_RANGE, 0
        if row[kernel.WIND_FIELD_GIVEN] != 0.0:
            for c in range(3, 3 + kernel.WIND_POINTS):
                if not math.isfinite(row[c]):
                    return NOT_FINITE, c
                if speed * abs(row[c]) > MAX_WIND_M_S:
                    return OUT_OF_RANGE, c
        return 0, -1
    c = _first_not_finite(row, 0, 2)
    if c >= 0:
        return NOT_FINITE, c
    scale = row[2] if kind == MEASURED_STRAIN else 1.0
    for c in range(2):
        if abs(row[c]) * scale > MAX_STRESS_PA:
            return OUT_OF_RANGE, c
    return 0, -1


@numba.njit(cache=True)
def admit(kinds, stamps_ns, rows, last_ns, joint_low, joint_high, codes, columns,
          latest_ns=None):
    """Check rows in arrival order; fill ``codes`` and ``columns`` (see :func:`value_refusal`).

    A row whose values pass is refused as stamp_future when its stamp (int ns) is after
    ``latest_ns[i]`` (the clock then plus ``max_future_s``; None: no clock), else as
    stamp_backwards when it is before ``last_ns[kind]``, the last accepted stamp of its
    input, or equal to it for a deck or stress sample (one sample per instant). An accepted
    row moves ``last_ns[kind]`` to its stamp; a refused one changes nothing.
    """
    for i in range(kinds.size):
        kind = kinds[i]
        code, column = value_refusal(kind, rows[i], joint_low, joint_high)
        if code == 0:
            strict = kind == kernel.DECK or kind == STRESS or kind == MEASURED_STRAIN
            if latest_ns is not None and stamps_ns[i] > latest_ns[i]:
                code = STAMP_FUTURE
            elif stamps_ns[i] < last_ns[kind] or (strict and stamps_ns[i] == last_ns[kind]):
                code = STAMP_BACKWARDS
            else:
                last_ns[kind] = stamps_ns[i]
        codes[i], columns[i] = code, column


def admit_one(kind, stamp_ns, row, last_ns, latest_ns=None):
    """:func:`admit` of one sample of ``kind`` (a stress or measured-strain row; int ns; the
    latest stamp allowed, int ns, or None for no clock): (code, column), ``last_ns`` moved on
    if it is admitted. What the fatigue node applies to each base-stress sample and both
    nodes to each measured-strain sample."""
    codes, columns = np.zeros(1, np.int64), np.zeros(1, np.int64)
    admit(np.array([kind]), np.array([stamp_ns], np.int64), row[None], last_ns, _NO_JOINTS,
          _NO_JOINTS, codes, columns, None if latest_ns is None else np.array([latest_ns]))
    return int(codes[0]), int(columns[0])


_NO_JOINTS = np.zeros(3)


def strain_row(strain_x, strain_z, youngs_modulus_pa):
    """The row of a measured base-strain sample: ε_x, ε_z (dimensionless) and E (Pa), which
    makes them the stress checked against the base-stress bound (10 GPa)."""
    row = np.zeros(kernel.ROW)
    row[0], row[1], row[2] = strain_x, strain_z, youngs_modulus_pa
    return row


def last_stamps():
    """Initial ``last_ns`` of :func:`admit`: nothing accepted yet."""
    return np.full(KINDS, np.iinfo(np.int64).min, dtype=np.int64)


def refusal(kind, row, code, column, stamp_ns=None, last_ns=None):
    """The :class:`Refusal` of a row that :func:`value_refusal` or :func:`admit` refused."""
    name, reason = INPUT_NAMES[kind], REASONS[code - 1]
    if code == STAMP_BACKWARDS:
        last = '' if last_ns is None else f' ({last_ns} ns)'
        return Refusal(reason, f'{name}: stamp {stamp_ns} ns is not after the last accepted '
                               f'one{last}')
    if code == STAMP_FUTURE:
        return Refusal(reason, f'{name}: stamp {stamp_ns} ns is more than max_future_s ahead '
                               'of the clock')
    field = COLUMN_NAMES[kind][column]
    if code == NOT_FINITE:
        return Refusal(reason, f'{name}: {field} is not finite ({row[column]!r})')
    return Refusal(reason, f'{name}: {field} = {row[column]!r} is out of range')


def check_row(kind, row, bounds):
    """Raise the :class:`Refusal` of a row whose values may not be applied."""
    code, column = value_refusal(kind, row, bounds.joint_low, bounds.joint_high)
    if code:
        raise refusal(kind, row, code, column)


def deck_row(linear_acceleration, angular_velocity=None, orientation=None):
    """A deck row: specific force (m/s^2), angular velocity (rad/s) and orientation
    quaternion (x, y, z, w) where given (None, or an all-zero quaternion, is absent)."""
    return deck_rows(linear_acceleration, None if angular_velocity is None else
                     [angular_velocity], None if orientation is None else [orientation])[0]


def joint_columns(names):
    """Row columns of a joint command's names (0 luff, 1 slew, 2 telescope); the
    :class:`Refusal` of unknown, repeated or missing names."""
    names = list(names)
    if not names:
        raise Refusal('malformed', 'gangway/joint_commands: no joint names')
    unknown = [n for n in names if n not in JOINT_NAMES]
    if unknown:
        raise Refusal('unknown_joint', f'gangway/joint_commands: unknown joint {unknown[0]!r} '
                                       f'(expected {", ".join(JOINT_NAMES)})')
    if len(set(names)) != len(names):
        raise Refusal('malformed', f'gangway/joint_commands: joint names repeat: {names}')
    return np.array([JOINT_NAMES.index(n) for n in names], dtype=np.int64)


def joint_command_row(positions, velocities=None, efforts=None):
    """A joint row from ``{joint: value}`` positions (rad, m) and optional velocities and
    efforts; the :class:`Refusal` of an unknown joint."""
    row = np.full(kernel.ROW, np.nan)
    given = 0
    for field, values in enumerate((positions, velocities, efforts)):
        if values:
            columns = 3 * field + joint_columns(list(values))
            row[columns] = [float(v) for v in values.values()]
            given |= int(np.bitwise_or.reduce(1 << columns))
    row[kernel.JOINT_GIVEN] = given
    return row


def joint_row(names, positions, velocities=(), efforts=()):
    """A joint row of one ``sensor_msgs/JointState`` command; the :class:`Refusal` of a
    malformed one (position required for every name, velocity and effort empty or complete)."""
    columns = joint_columns(names)
    row = np.full(kernel.ROW, np.nan)
    given = 0
    for field, values in enumerate((positions, velocities, efforts)):
        values = np.asarray(values, dtype=float).reshape(-1)
        if values.size == 0 and field > 0:
            continue
        if values.size != columns.size:
            name = ('position', 'velocity', 'effort')[field]
            raise Refusal('malformed', f'gangway/joint_commands: {name} has {values.size} '
                                       f'values for {columns.size} joint names')
        row[3 * field + columns] = values
        given |= int(np.bitwise_or.reduce(1 << (3 * field + columns)))
    row[kernel.JOINT_GIVEN] = given
    return row


def deck_rows(linear_accelerations, angular_velocities=None, orientations=None,
              angular_velocity_given=True):
    """Deck rows (n, ROW) of n samples, as :func:`deck_row` of each; where
    ``angular_velocity_given`` (bool or (n,) bools) is false the angular velocity is absent."""
    def columns(values, width):
        return np.zeros((0, width)) if values is None else \
            np.ascontiguousarray(values, dtype=float).reshape(-1, width)
    forces = columns(linear_accelerations, 3)
    rows = np.zeros((forces.shape[0], kernel.ROW))
    _fill_deck_rows(rows, forces, columns(angular_velocities, 3), np.ascontiguousarray(
        np.broadcast_to(np.asarray(angular_velocity_given, dtype=bool), forces.shape[:1])),
        columns(orientations, 4))
    return rows


@numba.njit(cache=True)
def _fill_deck_rows(rows, forces, omegas, omega_given, quaternions):
    """The columns of :func:`deck_rows` into zeroed ``rows``; ``omegas`` and ``quaternions``
    have no rows where none were passed. A loop: the node makes one row per message, where
    a dozen array operations cost more than the row."""
    for i in range(rows.shape[0]):
        rows[i, 0:3] = forces[i]
        if omegas.shape[0] and omega_given[i]:
            rows[i, 3:6] = omegas[i]
            rows[i, kernel.DECK_GIVEN] = kernel.OMEGA_GIVEN
        if quaternions.shape[0] and (quaternions[i] != 0.0).any():  # NaN counts as given
            rows[i, 6:10] = quaternions[i]
            rows[i, kernel.DECK_GIVEN] += kernel.ORIENTATION_GIVEN


def wind_row(velocity):
    """A wind row: the wind velocity (m/s in ``deck``)."""
    row = np.zeros(kernel.ROW)
    row[0:3] = np.asarray(velocity, dtype=float).reshape(3)
    return row


def wind_field_row(velocity, field):
    """A wind row with a field along the boom: the wind velocity (m/s in ``deck``) and the
    factors on it (``kernel.WIND_POINTS``,) at the field's points
    (:attr:`~g25_dynamics.simulator.Simulator.wind_points_m`)."""
    row = wind_row(velocity)
    row[3:3 + kernel.WIND_POINTS] = np.asarray(field, dtype=float).reshape(kernel.WIND_POINTS)
    row[kernel.WIND_FIELD_GIVEN] = 1.0
    return row
