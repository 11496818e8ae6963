"""Gangway parameters: the typed schema of ``config/g25.yaml`` and its checks.

Every value is SI. :func:`params_from_dict` refuses a missing or unknown key, a non-finite
number, a non-positive stiffness, mass, length or inertia, and lengths that do not make a
telescoping gangway; each message names the source (the file) and the key. Reading the YAML
file is :mod:`g25_io.params_file` (``load_params``, ``default_params_path``): the physics
imports only the standard library, numpy, scipy and numba.
"""
from dataclasses import MISSING, dataclass, fields
import math


class ParameterError(ValueError):
    """A gangway parameter file is missing, malformed or physically inconsistent."""


@dataclass(frozen=True)
class Boom:
    """One boom of the gangway (main boom or T-boom), thesis Appendix A.1."""

    length_m: float
    mass_kg: float
    second_moment_vertical_m4: float
    second_moment_lateral_m4: float
    torsion_constant_m4: float
    warping_constant_m6: float
    torsional_inertia_kg_m2: float
    shear_centre_offset_m: float
    chord_vertical_m: float
    chord_lateral_m: float

    @property
    def mass_per_length(self):
        """Mass per unit length rho*A = m / L (kg/m)."""
        return self.mass_kg / self.length_m

    @property
    def torsional_inertia_per_length(self):
        """Polar mass moment of inertia per unit length about the shear centre (kg*m)."""
        return self.torsional_inertia_kg_m2 / self.length_m


@dataclass(frozen=True)
class Material:
    youngs_modulus_pa: float
    shear_modulus_pa: float


@dataclass(frozen=True)
class Base:
    rotational_stiffness_n_m_rad: float
    luff_inertia_kg_m2: float
    slew_inertia_kg_m2: float


@dataclass(frozen=True)
class Extension:
    retracted_length_m: float
    extended_length_m: float
    telescope_speed_m_s: float


@dataclass(frozen=True)
class Damping:
    kelvin_voigt_eta_s: float


@dataclass(frozen=True)
class Wind:
    drag_coefficient: float
    air_density_kg_m3: float
    exposed_width_m: float


@dataclass(frozen=True)
class Loads:
    person_mass_kg: float
    decay_test_mass_kg: float
    gravity_m_s2: float


@dataclass(frozen=True)
class Joints:
    luff_min_rad: float
    luff_max_rad: float
    luff_rate_rad_s: float
    luff_torque_n_m: float
    slew_rate_rad_s: float
    slew_torque_n_m: float
    telescope_acceleration_m_s2: float
    drive_bandwidth_hz: float = 1.0  # the kinematic drives' servo (joints.drive_step)


@dataclass(frozen=True)
class Mesh:
    elements: int


@dataclass(frozen=True)
class Overlap:
    """Stiffness of the wheel interfaces joining main boom and T-boom (thesis chapter 6).

    One interface sits at each end of the overlap, the T-boom's root (y = L - L_T) and the
    main boom's tip (y = L_M), both following the telescoping length; each couples the two
    booms' deflection (N/m), bending rotation (N*m/rad) in each plane and torsion angle
    (N*m/rad) through a spring. ``inf`` is a rigid tie; all ``inf`` (the default) is the
    thesis's rigid continuity, the overlap one beam of summed sections (eq. 3.1, 3.6, 3.7).
    A rotational stiffness may be zero (wheels carry no moment: the overlap then passes the
    moment as a force couple between its two ends).
    """

    vertical_stiffness_n_m: float
    lateral_stiffness_n_m: float
    vertical_rotational_stiffness_n_m_rad: float
    lateral_rotational_stiffness_n_m_rad: float
    torsional_stiffness_n_m_rad: float

    @property
    def rigid(self):
        """True if every interface is a rigid tie: the summed-section overlap."""
        return all(math.isinf(getattr(self, f.name)) for f in fields(self))


RIGID_OVERLAP = Overlap(*(math.inf,) * len(fields(Overlap)))


@dataclass(frozen=True)
class GangwayParams:
    """The whole gangway: the schema of ``config/g25.yaml``."""

    main_boom: Boom
    t_boom: Boom
    material: Material
    base: Base
    extension: Extension
    damping: Damping
    wind: Wind
    loads: Loads
    joints: Joints
    mesh: Mesh
    overlap: Overlap = RIGID_OVERLAP  # the section may be left out of a file

    def check_length(self, length):
        """Return ``length`` (m) as a float if the gangway can take it, else raise ValueError."""
        lo, hi = self.extension.retracted_length_m, self.extension.extended_length_m
        length = float(length)
        if not (lo <= length <= hi):
            raise ValueError(f'length {length!r} m is outside the extension range [{lo}, {hi}] m')
        return length

    def stress_omissions(self):
        """What the base stress (chord bending stress, eq. 5.3) leaves out with these
        parameters, one line each: with a warping constant the chords also carry the warping
        normal stress E ω β'' (docs/VALIDATION.md §1.6), not in the outputs."""
        return [f'{name}.warping_constant_m6 = {boom.warping_constant_m6:g} m^6: the warping '
                'normal stress at the chords is not in the base stress, so the damage is '
                'understated' for name, boom in (('main_boom', self.main_boom),
                                                 ('t_boom', self.t_boom))
                if boom.warping_constant_m6 > 0]


# Keys whose value may be zero or negative; every other number must be positive.
_SIGNED = {'shear_centre_offset_m', 'luff_min_rad', 'luff_max_rad'}
_NON_NEGATIVE = {'warping_constant_m6', 'kelvin_voigt_eta_s', 'luff_inertia_kg_m2',
                 'slew_inertia_kg_m2', 'person_mass_kg', 'decay_test_mass_kg',
                 'vertical_rotational_stiffness_n_m_rad', 'lateral_rotational_stiffness_n_m_rad'}
# Keys that may be +inf (a rigid tie).
_MAY_BE_INFINITE = {f.name for f in fields(Overlap)}


def _build(cls, data, where, source):
    if not isinstance(data, dict):
        raise ParameterError(f'{source}: {where or "top level"} must be a mapping')
    names = {f.name: f for f in fields(cls)}
    for key in data:
        if key not in names:
            raise ParameterError(f'{source}: unknown key {where}{key}')
    values = {}
    for name, field in names.items():
        key = f'{where}{name}'
        if name not in data:
            if field.default is not MISSING:
                values[name] = field.default
                continue
            raise ParameterError(f'{source}: missing key {key}')
        value = data[name]
        if isinstance(field.type, type) and hasattr(field.type, '__dataclass_fields__'):
            values[name] = _build(field.type, value, key + '.', source)
            continue
        values[name] = _number(value, field.type, key, source)
    return cls(**values)


def _number(value, kind, key, source):
    name = key.rsplit('.', 1)[-1]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f'{source}: {key} must be a number, got {value!r}')
    if not math.isfinite(value) and not (name in _MAY_BE_INFINITE and value == math.inf):
        raise ParameterError(f'{source}: {key} must be finite, got {value!r}')
    if kind is int or kind == 'int':
        if int(value) != value:
            raise ParameterError(f'{source}: {key} must be a whole number, got {value!r}')
        value = int(value)
    else:
        value = float(value)
    if name in _NON_NEGATIVE:
        if value < 0:
            raise ParameterError(f'{source}: {key} must not be negative, got {value!r}')
    elif name not in _SIGNED and value <= 0:
        raise ParameterError(f'{source}: {key} must be positive, got {value!r}')
    return value


def _check_consistency(p, source):
    ext = p.extension
    if ext.retracted_length_m >= ext.extended_length_m:
        raise ParameterError(f'{source}: extension.retracted_length_m must be below '
                             'extension.extended_length_m')
    if ext.extended_length_m >= p.main_boom.length_m + p.t_boom.length_m:
        raise ParameterError(f'{source}: extension.extended_length_m must be below '
                             'main_boom.length_m + t_boom.length_m (the booms must overlap)')
    if ext.retracted_length_m <= max(p.main_boom.length_m, p.t_boom.length_m):
        raise ParameterError(f'{source}: extension.retracted_length_m must exceed both '
                             'main_boom.length_m and t_boom.length_m')
    if p.joints.luff_min_rad >= p.joints.luff_max_rad:
        raise ParameterError(f'{source}: joints.luff_min_rad must be below joints.luff_max_rad')
    if p.joints.drive_bandwidth_hz > 10.0:
        raise ParameterError(f'{source}: joints.drive_bandwidth_hz must be at most 10 Hz (a '
                             'drive servo, resolved by the 2.5 ms steps)')
    if p.mesh.elements < 6:
        raise ParameterError(f'{source}: mesh.elements must be at least 6')
    for boom in ('main_boom', 't_boom'):
        b = getattr(p, boom)
        # The coupled mass matrix is positive definite only if I_s > rho*A*e^2.
        if b.torsional_inertia_per_length <= b.mass_per_length * b.shear_centre_offset_m ** 2:
            raise ParameterError(f'{source}: {boom}.shear_centre_offset_m is too large for '
                                 f'{boom}.torsional_inertia_kg_m2 (I_s must exceed m e^2)')


def params_from_dict(data, source='<dict>'):
    """Build :class:`GangwayParams` from a nested mapping, validating every key."""
    params = _build(GangwayParams, data, '', source)
    _check_consistency(params, source)
    return params

