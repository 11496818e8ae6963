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

from g25_dynamics import beam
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
    efforts: object = None                              # t -> {joint: N*m}
    deck_heave: object = None                           # t (array) -> heave acceleration m/s^2
    wind: object = None                                 # t (array) -> (n, 3) m/s in deck

    def times(self):
        return np.arange(1, int(round(self.duration_s * SAMPLE_RATE_HZ)) + 1) / SAMPLE_RATE_HZ


def bang_coast_bang_torque(t, torque, inertia, rate, travel, start=0.0):
    """Drive torque (N*m) of a rest-to-rest move of ``travel`` (rad) at most ``rate`` (rad/s).

    Full ``torque`` until the rate is reached, no torque while coasting (no friction, thesis
    5.6), full counter-torque to stop: the thesis's luff and slew input profiles (Fig. 4.14,
    4.17) for a rigid ``inertia`` (kg*m^2). Negative ``travel`` reverses the signs.
    """
    sign = math.copysign(1.0, travel)
    accel_time = inertia * rate / torque
    coast_time = abs(travel) / rate - accel_time
    t = np.asarray(t, dtype=float) - start
    out = np.zeros_like(t)
    out[(t >= 0) & (t < accel_time)] = sign * torque
    stop = accel_time + coast_time
    out[(t >= stop) & (t < stop + accel_time)] = -sign * torque
    return out


def half_sine_pulse(t, peak, duration, start=0.0):
    """Half-sine acceleration pulse (m/s^2) of ``peak`` over ``duration`` from ``start``."""
    t = np.asarray(t, dtype=float) - start
    inside = (t >= 0) & (t <= duration)
    return np.where(inside, peak * np.sin(np.pi * np.clip(t, 0, duration) / duration), 0.0)


def rigid_inertia(params, plane, length):
    """Base inertia plus the boom's ∫ ρA y² dy about the luff (vertical) or slew axis (kg*m^2)."""
    base = params.base.luff_inertia_kg_m2 if plane == 'vertical' else params.base.slew_inertia_kg_m2
    return base + beam.rotation_inertia(beam.stepped_mesh(params, length))


def _torque_move(params, plane, length, start, travel):
    j = params.joints
    torque, rate = ((j.luff_torque_n_m, j.luff_rate_rad_s) if plane == 'vertical'
                    else (j.slew_torque_n_m, j.slew_rate_rad_s))
    inertia = rigid_inertia(params, plane, length)
    joint = 'luff' if plane == 'vertical' else 'slew'
    return lambda t: {joint: float(bang_coast_bang_torque(t, torque, inertia, rate, travel,
                                                          start))}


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
    if name == 'luff':
        start_pose = dict(pose, luff=-deg20)
        return Scenario(name, 20.0, start_pose, config={'luff_drive': 'torque'},
                        efforts=_torque_move(params, 'vertical', length, 0.0, deg20))
    if name == 'slew':
        return Scenario(name, 20.0, pose, config={'slew_drive': 'torque'},
                        efforts=_torque_move(params, 'horizontal', length, 0.0, math.pi / 2))
    if name in ('telescope-extend', 'telescope-retract'):
        lo, hi = ext.retracted_length_m, ext.extended_length_m
        start, end = (lo, hi) if name == 'telescope-extend' else (hi, lo)
        travel_time = (hi - lo) / ext.telescope_speed_m_s
        return Scenario(name, travel_time + 15.0, dict(pose, telescope=start),
                        joint_targets=[(0.0, {'telescope': end})])
    if name == 'drift-away':
        return Scenario(name, 10.0, pose, tip_forces=[(0.0, -params.loads.person_mass_kg * g)])
    raise ValueError(f'unknown case {name!r}; expected one of {", ".join(CASES)}')


def operational_cycle_steps(params, length=None):
    """Thesis chapter 5.1: the four manoeuvres of an operational cycle, each from rest.

    Luff -20 to 0 deg, slew 0 to 90 deg, slew 90 to 0 deg, luff 0 to -20 deg, torque-driven,
    at full extension by default, each followed by 10 s of ring-down.
    """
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
        steps.append(Scenario(name, 20.0, pose, config={f'{joint}_drive': 'torque'},
                              efforts=_torque_move(params, plane, length, 0.0, travel)))
    return steps


def real_transfer(params):
    """A whole transfer with dead weight: luff up, slew out, extend, retract, slew and luff back.

    Starts stowed-retracted at luff -20 deg; luff and slew torque-driven at the retracted
    length, the T-boom run out to full extension and back at U_t = 1 m/s (thesis 4.4.3).
    """
    ext = params.extension
    lo, hi = ext.retracted_length_m, ext.extended_length_m
    deg20, deg90 = math.radians(20.0), math.pi / 2
    luff_up = _torque_move(params, 'vertical', lo, 0.0, deg20)
    slew_out = _torque_move(params, 'horizontal', lo, 12.0, deg90)
    slew_back = _torque_move(params, 'horizontal', lo, 55.0, -deg90)
    luff_down = _torque_move(params, 'vertical', lo, 67.0, -deg20)

    def efforts(t):
        return {'luff': luff_up(t)['luff'] + luff_down(t)['luff'],
                'slew': slew_out(t)['slew'] + slew_back(t)['slew']}

    return Scenario('real transfer', 80.0, {'luff': -deg20, 'slew': 0.0, 'telescope': lo},
                    config={'luff_drive': 'torque', 'slew_drive': 'torque'},
                    joint_targets=[(24.0, {'telescope': hi}), (40.0, {'telescope': lo})],
                    efforts=efforts)


CASES = ('free-decay', 'base-sine', 'base-pulse', 'wind', 'luff', 'slew', 'telescope-extend',
         'telescope-retract', 'drift-away', 'operational-cycle')
"""Every case of ``g25 simulate``; ``operational-cycle`` is assembled from luff and slew."""


def run_scenario(params, case, config=SimulatorConfig()):
    """Run a :class:`Scenario`; returns a dict of arrays keyed like the simulator outputs.

    Inputs are fed in time order at each 200 Hz sample: events (joint targets, tip force)
    due by then, drive torques, wind, then the deck sample, then ``advance``.
    """
    config = replace(config, **case.config)
    sim = Simulator(params, config, case.initial_joints, case.initial_tip_force_n)
    times = case.times()
    g = params.loads.gravity_m_s2
    heave = np.zeros_like(times) if case.deck_heave is None else case.deck_heave(times)
    forces = np.column_stack([np.zeros_like(times), np.zeros_like(times), g + heave])
    wind = None if case.wind is None else case.wind(times)
    targets, tips = list(case.joint_targets), list(case.tip_forces)
    keys = ('tip_deflection_x_m', 'tip_deflection_z_m', 'tip_torsion_rad', 'base_stress_x_pa',
            'base_stress_z_pa')
    out = {key: np.empty(times.size) for key in keys}
    out['telescope_m'] = np.empty(times.size)
    for k, t in enumerate(times):
        while targets and targets[0][0] <= t:
            sim.set_joints(targets.pop(0)[1])
        while tips and tips[0][0] <= t:
            sim.set_tip_force(tips.pop(0)[1])
        if case.efforts is not None:
            sim.set_joints({}, efforts=case.efforts(t))
        if wind is not None:
            sim.set_wind(wind[k])
        sim.set_deck_motion(t, forces[k])
        response = sim.advance(t)
        for key in keys:
            out[key][k] = getattr(response, key)
        out['telescope_m'][k] = sim.joint_positions['telescope']
    out['time_s'] = times
    return out
