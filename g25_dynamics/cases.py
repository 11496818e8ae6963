"""The load cases and manoeuvres of the thesis (chapters 3.2.5, 4.3, 4.4, 5 and App. C).

Each case is a :class:`Scenario`: sampled inputs for the :class:`~g25_dynamics.simulator.Simulator`
(deck specific force at 200 Hz, joint targets or drive torques, wind, a tip force) and the
simulator options it needs. :func:`run_scenario` feeds them in time order, as the nodes do,
and returns the time series. Values the thesis leaves open are named constants here and
listed in docs/VALIDATION.md.
"""
from dataclasses import dataclass, field, replace
import math

import numpy as np

from g25_dynamics import beam, inputs, kernel, turbulence
from g25_dynamics.joints import JOINT_NAMES
from g25_dynamics.simulator import Simulator, SimulatorConfig

SAMPLE_RATE_HZ = 200.0
"""Deck IMU rate of the cases (Hz), as on the vessel."""
BASE_SINE_AMPLITUDE_M = 1.0
BASE_SINE_FREQUENCY_HZ = 0.2
"""Thesis 4.3.1: 1 m heave at 0.2 Hz (uncompensated, Hs 2.5 m, Tp 7 s)."""
PULSE_DURATION_S = 0.5
PULSE_PEAK_ACCELERATION_M_S2 = 1.0
"""Thesis 4.3.1 gives the 0.5 s duration, not the height: a 1 m/s^2 half-sine (assumed)."""
WIND_SPEED_M_S = 20.0
WIND_EXPOSURE_S = 1.0
"""Thesis 4.3.2: 20 m/s normal to the boom, exposed for 1 s, then calm."""
TURBULENT_MEAN_SPEED_M_S = WIND_SPEED_M_S
TURBULENT_DURATION_S = 600.0
TURBULENT_SEED = 12
"""``wind-turbulent``: the thesis's functional wind speed (4.3.2, 20 m/s) as the 1-hour mean
at 10 m of the Frøya model, normal to the boom, over the ten minutes the thesis takes as the
reference exposure (4.3.2), the field seeded; its turbulence intensity is the Frøya
spectrum's, √(∫ S df) / U = 12.4 % over the band simulated,
1/600 to 100 Hz (docs/VALIDATION.md §6)."""


@dataclass
class Scenario:
    """Inputs of one case. Times in s from 0; forces in N; angles in rad; lengths in m."""

    name: str
    duration_s: float
    initial_joints: dict
    config: dict = field(default_factory=dict)
    initial_tip_force_n: float = 0.0
    joint_targets: list = field(default_factory=list)   # [(t, {joint: position})]
    tip_forces: list = field(default_factory=list)      # [(t, force)]
    efforts: object = None                              # (t0, t1) -> {joint: mean N*m}
    deck_heave: object = None                           # t (array) -> heave acceleration m/s^2
    wind: object = None                                 # t (array) -> (n, 3) m/s in deck
    wind_field: object = None  # t (array) -> (n, WIND_POINTS) factors on the wind along the boom
    initial_wind: tuple = (0.0, 0.0, 0.0)               # m/s in deck, in the initial state
    initial_rates: dict = field(default_factory=dict)   # {joint: rad/s or m/s} at t = 0
    initial_sag: bool = False  # dead weight off: start from its static deflection all the same

    def times(self):
        """Sample times (s) from 0 to the duration at :data:`SAMPLE_RATE_HZ`."""
        return np.arange(0, int(round(self.duration_s * SAMPLE_RATE_HZ)) + 1) / SAMPLE_RATE_HZ


@dataclass(frozen=True)
class BangCoastBang:
    """Rest-to-rest move of ``travel`` (rad) at most ``rate`` (rad/s) from ``start`` (s).

    ``torque`` (N*m) beyond the dead-weight moment until the rate is reached, none while
    coasting (no friction, thesis 5.6), as much against the motion to stop on the target: the
    thesis's luff and slew input profiles (Fig. 4.14, 4.17) for a rigid ``inertia``
    (kg*m^2). Negative ``travel`` reverses the signs. Every quantity is exact in closed form.
    """

    torque: float
    inertia: float
    rate: float
    travel: float
    start: float = 0.0

    @property
    def accel_time(self):
        """Duration (s) of each torque pulse, I ω / T."""
        return self.inertia * self.rate / self.torque

    @property
    def stop_time(self):
        """Time (s, from ``start``) the counter-torque begins: |travel| / rate."""
        return abs(self.travel) / self.rate

    def _phases(self, t):
        t = np.asarray(t, dtype=float) - self.start
        return (np.clip(t, 0.0, self.accel_time),
                np.clip(t - self.stop_time, 0.0, self.accel_time))

    def excess_torque(self, t):
        """Torque beyond the dead-weight moment (N*m) at ``t`` (s)."""
        t = np.asarray(t, dtype=float) - self.start
        sign = math.copysign(self.torque, self.travel)
        return np.where((t >= 0) & (t < self.accel_time), sign, 0.0) - \
            np.where((t >= self.stop_time) & (t < self.stop_time + self.accel_time), sign, 0.0)

    def impulse(self, t):
        """∫ excess torque dt from ``start`` to ``t`` (N*m*s)."""
        up, down = self._phases(t)
        return math.copysign(self.torque, self.travel) * (up - down)

    def angle(self, t):
        """Rigid-body angle (rad) from the start angle at ``t`` (s): ∫∫ torque / inertia."""
        up, down = self._phases(t)
        t = np.asarray(t, dtype=float) - self.start
        pulse = self.accel_time
        a = math.copysign(self.torque, self.travel) / self.inertia
        return a * (0.5 * up**2 + pulse * np.clip(t - pulse, 0.0, None)
                    - 0.5 * down**2 - pulse * np.clip(t - self.stop_time - pulse, 0.0, None))


def half_sine_pulse(t, peak, duration, start=0.0):
    """Half-sine acceleration pulse (m/s^2) of ``peak`` over ``duration`` from ``start``."""
    t = np.asarray(t, dtype=float) - start
    inside = (t >= 0) & (t <= duration)
    return np.where(inside, peak * np.sin(np.pi * np.clip(t, 0, duration) / duration), 0.0)


def rigid_inertia(params, plane, length):
    """Base inertia plus the boom's ∫ ρA y² dy about the luff (vertical) or slew axis (kg*m^2)."""
    base = params.base.luff_inertia_kg_m2 if plane == 'vertical' else params.base.slew_inertia_kg_m2
    return base + beam.rotation_inertia(beam.stepped_mesh(params, length))


def holding_torque(params, plane, length, luff):
    """Drive torque (N*m) that holds the boom against its weight at a level deck: the luff's
    dead-weight moment at luff angle ``luff`` (rad), g cos φ ∫ ρA y dy; none for the slew,
    whose axis is vertical there."""
    if plane != 'vertical':
        return np.zeros_like(np.asarray(luff, dtype=float))
    weight = beam.dead_weight_moment(beam.stepped_mesh(params, length), params.loads.gravity_m_s2)
    return weight * np.cos(luff)


def torque_move(params, plane, length, angle, travel, start=0.0):
    """The :class:`BangCoastBang` of a torque-driven move of ``travel`` (rad) from ``angle``
    (rad) at ``start`` (s), level deck: the drive's torque limit less the largest dead-weight
    moment on the way is its excess (thesis 4.4.1: 477 kN*m less the dead weight's)."""
    j = params.joints
    limit, rate = ((j.luff_torque_n_m, j.luff_rate_rad_s) if plane == 'vertical'
                   else (j.slew_torque_n_m, j.slew_rate_rad_s))
    lo, hi = sorted((angle, angle + travel))
    widest = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))  # where cos φ is largest
    excess = limit - float(holding_torque(params, plane, length, widest))
    return BangCoastBang(excess, rigid_inertia(params, plane, length), rate, travel, start)


_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(3)


def drive_efforts(params, plane, length, angle, moves):
    """Efforts (t0, t1) -> {joint: N*m} of the torque-driven ``moves`` (:func:`torque_move`,
    one after the other) from ``angle`` (rad): the excess plus the holding torque on the
    rigid-body path, as the mean over the sample interval, the excess's exactly (the pulses'
    switching times fall between samples), the holding torque's by 3-point Gauss."""
    joint = 'luff' if plane == 'vertical' else 'slew'

    def efforts(t0, t1):
        mid, half = 0.5 * (t0 + t1), 0.5 * (t1 - t0)
        path = angle + sum(m.angle(mid + half * _GAUSS_NODES) for m in moves)
        hold = 0.5 * _GAUSS_WEIGHTS @ holding_torque(params, plane, length, path)
        excess = sum(m.impulse(t1) - m.impulse(t0) for m in moves) / (t1 - t0)
        return {joint: float(excess + hold)}
    return efforts


def _torque_move(params, plane, length, angle, travel):
    """:func:`drive_efforts` of one move of ``travel`` (rad) from ``angle`` at t = 0."""
    return drive_efforts(params, plane, length, angle,
                         [torque_move(params, plane, length, angle, travel)])


def scenario(name, params, length=None):
    """The :class:`Scenario` of case ``name`` at total length ``length`` (m, default extended)."""
    ext = params.extension
    length = params.check_length(ext.extended_length_m if length is None else length)
    pose = {'luff': 0.0, 'slew': 0.0, 'telescope': length}
    g = params.loads.gravity_m_s2
    omega_b = 2 * math.pi * BASE_SINE_FREQUENCY_HZ
    deg20 = math.radians(20.0)
    if name == 'free-decay':
        mass = params.loads.decay_test_mass_kg
        return Scenario(name, 10.0, pose, initial_tip_force_n=-mass * g,
                        tip_forces=[(0.0, 0.0)])
    if name == 'base-sine':
        return Scenario(name, 30.0, pose, deck_heave=lambda t: -BASE_SINE_AMPLITUDE_M
                        * omega_b**2 * np.sin(omega_b * t))
    if name == 'base-pulse':
        return Scenario(name, 10.0, pose, deck_heave=lambda t: half_sine_pulse(
            t, PULSE_PEAK_ACCELERATION_M_S2, PULSE_DURATION_S, start=1.0))
    if name == 'wind':
        def wind(t):
            speed = np.where(np.asarray(t) < WIND_EXPOSURE_S, WIND_SPEED_M_S, 0.0)
            return np.column_stack([speed, np.zeros_like(speed), np.zeros_like(speed)])
        return Scenario(name, 50.0, pose, wind=wind)
    if name == 'wind-turbulent':
        return turbulent_wind(params, pose)
    if name == 'luff':
        start_pose = dict(pose, luff=-deg20)
        return Scenario(name, 20.0, start_pose, config={'luff_drive': 'torque'},
                        efforts=_torque_move(params, 'vertical', length, -deg20, deg20))
    if name == 'slew':
        return Scenario(name, 20.0, pose, config={'slew_drive': 'torque'},
                        efforts=_torque_move(params, 'horizontal', length, 0.0, math.pi / 2))
    if name in ('telescope-extend', 'telescope-retract'):
        # Thesis 4.4.3 (Fig. 4.21, 4.22): from the static deflection of the start length,
        # at U_t from t = 0; without dead weight that deflection rings out as it telescopes.
        lo, hi = ext.retracted_length_m, ext.extended_length_m
        start, end = (lo, hi) if name == 'telescope-extend' else (hi, lo)
        speed = math.copysign(ext.telescope_speed_m_s, end - start)
        travel_time = (hi - lo) / ext.telescope_speed_m_s
        return Scenario(name, travel_time + 15.0, dict(pose, telescope=start),
                        joint_targets=[(0.0, {'telescope': end})],
                        initial_rates={'telescope': speed}, initial_sag=True)
    if name == 'drift-away':
        return Scenario(name, 10.0, pose, tip_forces=[(0.0, -params.loads.person_mass_kg * g)])
    raise ValueError(f'unknown case {name!r}; expected one of {", ".join(CASES)}')


def turbulent_wind(params, pose, mean_speed=TURBULENT_MEAN_SPEED_M_S,
                   duration=TURBULENT_DURATION_S, seed=TURBULENT_SEED):
    """The ``wind-turbulent`` :class:`Scenario` at ``pose``: a coherent field
    (:func:`g25_dynamics.turbulence.coherent_field`) of the along-wind speed at the wind
    points along the boom, mean ``mean_speed`` (m/s) normal to it, sampled with the deck; the
    drag per node (quadratic, eq. 2.8), the initial state the static one in the mean wind."""
    points = np.linspace(0.0, params.extension.extended_length_m, kernel.WIND_POINTS)
    samples = int(round(duration * SAMPLE_RATE_HZ)) + 1
    gusts = turbulence.coherent_field(points, samples, 1.0 / SAMPLE_RATE_HZ, mean_speed, seed)
    mean = (mean_speed, 0.0, 0.0)

    def wind(t):
        return np.tile(mean, (np.size(t), 1))

    def field(t):
        return 1.0 + gusts[:np.size(t)] / mean_speed
    return Scenario('wind-turbulent', duration, pose, config={'wind_drag': 'quadratic'},
                    wind=wind, wind_field=field, initial_wind=mean)


def measured_at_hinge(case, spread=True):
    """A turbulent-wind :class:`Scenario` (:func:`turbulent_wind`) with the field's hinge-point
    series as a measured wind, uniform, spread over the boom by the simulator
    (``SimulatorConfig.wind_spread``, sensor at the hinge) or not: the point-wind spread
    beside the field it samples (docs/VALIDATION.md §6.3)."""
    hinge = case.wind_field(case.times())[:, :1] * np.asarray(case.initial_wind)
    return replace(case, name=f"{case.name} {'spread' if spread else 'uniform'}",
                   config=dict(case.config, wind_spread=spread),
                   wind=lambda t: hinge[:np.size(t)], wind_field=None)


DRIVE_MODELS = ('kinematic', 'torque')


def operational_cycle_steps(params, length=None, drive='torque'):
    """Thesis chapter 5.1: the four manoeuvres of an operational cycle, each from rest.

    Luff -20 to 0 deg, slew 0 to 90 deg, slew 90 to 0 deg, luff 0 to -20 deg, at full
    extension by default, each followed by 10 s of ring-down or more. ``drive`` 'torque': the
    thesis's torque profiles (:func:`torque_move`); 'kinematic': the target commanded at
    t = 0, the drive on its own rate and acceleration limits, as the monitor runs it.
    """
    if drive not in DRIVE_MODELS:
        raise ValueError(f'drive must be one of {DRIVE_MODELS}, got {drive!r}')
    length = params.check_length(params.extension.extended_length_m if length is None
                                 else length)
    deg20, deg90 = math.radians(20.0), math.pi / 2
    steps = []
    for name, joint, start, travel in (('luff -20 to 0 deg', 'luff', -deg20, deg20),
                                       ('slew 0 to 90 deg', 'slew', 0.0, deg90),
                                       ('slew 90 to 0 deg', 'slew', deg90, -deg90),
                                       ('luff 0 to -20 deg', 'luff', 0.0, -deg20)):
        plane = 'vertical' if joint == 'luff' else 'horizontal'
        pose = {'luff': 0.0, 'slew': 0.0, 'telescope': length, joint: start}
        if drive == 'torque':
            steps.append(Scenario(name, 20.0, pose, config={f'{joint}_drive': 'torque'},
                                  efforts=_torque_move(params, plane, length, start, travel)))
        else:
            steps.append(Scenario(name, 20.0, pose, config={f'{joint}_drive': 'kinematic'},
                                  joint_targets=[(0.0, {joint: start + travel})]))
    return steps


def real_transfer(params):
    """A whole transfer with dead weight: luff up, slew out, extend, retract, slew and luff back.

    Starts stowed-retracted at luff -20 deg; luff and slew torque-driven at the retracted
    length, the T-boom run out to full extension and back at U_t = 1 m/s (thesis 4.4.3).
    """
    ext = params.extension
    lo, hi = ext.retracted_length_m, ext.extended_length_m
    deg20, deg90 = math.radians(20.0), math.pi / 2
    luff = drive_efforts(params, 'vertical', lo, -deg20, [
        torque_move(params, 'vertical', lo, -deg20, deg20),
        torque_move(params, 'vertical', lo, 0.0, -deg20, start=67.0)])
    slew = drive_efforts(params, 'horizontal', lo, 0.0, [
        torque_move(params, 'horizontal', lo, 0.0, deg90, start=12.0),
        torque_move(params, 'horizontal', lo, deg90, -deg90, start=55.0)])

    def efforts(t0, t1):
        return {**luff(t0, t1), **slew(t0, t1)}

    return Scenario('real transfer', 80.0, {'luff': -deg20, 'slew': 0.0, 'telescope': lo},
                    config={'luff_drive': 'torque', 'slew_drive': 'torque'},
                    joint_targets=[(24.0, {'telescope': hi}), (40.0, {'telescope': lo})],
                    efforts=efforts)


CASES = ('free-decay', 'base-sine', 'base-pulse', 'wind', 'luff', 'slew', 'telescope-extend',
         'telescope-retract', 'drift-away', 'operational-cycle', 'wind-turbulent')
"""Every case of ``g25 simulate``; ``operational-cycle`` is assembled from luff and slew."""


def run_scenario(params, case, config=SimulatorConfig()):
    """Run a :class:`Scenario`; returns a dict of arrays keyed like the simulator outputs, with
    the joint positions ``luff_rad``, ``slew_rad``, ``telescope_m`` and ``time_s``.

    Inputs are fed in time order at each 200 Hz sample from t = 0 (the initial state): events
    (joint targets, tip force) due by then, wind, then the deck sample, then ``advance``, then
    the drive torques' mean over the interval to the next sample. A tip force changed at a sample steps
    there exactly (:meth:`~g25_dynamics.simulator.Simulator.set_tip_force`).
    """
    config = replace(config, **case.config)
    g = params.loads.gravity_m_s2
    # Without dead weight in the outputs the thesis's initial static deflection is the
    # structure's own: that of a deck accelerating upwards at g until t = 0.
    sag = inputs.deck_row([0.0, 0.0, 2.0 * g]) if case.initial_sag and not config.dead_weight \
        else None
    sim = Simulator(params, config, case.initial_joints, case.initial_tip_force_n,
                    wind=case.initial_wind, deck_sample=sag)
    for joint, rate in case.initial_rates.items():
        sim.state.drives[kernel.VELOCITY, JOINT_NAMES.index(joint)] = rate
    times = case.times()
    heave = np.zeros_like(times) if case.deck_heave is None else case.deck_heave(times)
    forces = np.column_stack([np.zeros_like(times), np.zeros_like(times), g + heave])
    wind = None if case.wind is None else case.wind(times)
    fields = None if case.wind_field is None else case.wind_field(times)
    targets, tips = list(case.joint_targets), list(case.tip_forces)
    keys = ('tip_deflection_x_m', 'tip_deflection_z_m', 'tip_torsion_rad', 'base_stress_x_pa',
            'base_stress_z_pa')
    out = {key: np.empty(times.size) for key in keys}
    joints = {joint: np.empty(times.size) for joint in JOINT_NAMES}
    for k, t in enumerate(times):
        while targets and targets[0][0] <= t:
            sim.set_joints(targets.pop(0)[1])
        while tips and tips[0][0] <= t:
            sim.set_tip_force(tips.pop(0)[1])
        if wind is not None:
            sim.set_wind(wind[k], None if fields is None else fields[k])
        sim.set_deck_motion(t, forces[k])
        response = sim.advance(t)
        for key in keys:
            out[key][k] = getattr(response, key)
        for joint, position in sim.joint_positions.items():
            joints[joint][k] = position
        if case.efforts is not None and k + 1 < times.size:
            sim.set_joints({}, efforts=case.efforts(t, times[k + 1]))
    out['time_s'] = times
    out.update(luff_rad=joints['luff'], slew_rad=joints['slew'], telescope_m=joints['telescope'])
    return out
