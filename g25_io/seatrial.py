"""Synthetic sea trials: deck motion, gangway joint commands and wind as numpy arrays.

Every sample function is pure: a time array (s) and, where random, a seeded
``numpy.random.Generator`` in; arrays out. `sample_trial` draws a whole trial from a
`TrialSpec`, `write_trial` writes it as a rosbag2 bag (MCAP or sqlite3).

The gangway comes from its parameters (:class:`g25_dynamics.params.GangwayParams`, by default
the bundled ``config/g25.yaml``): gravity, the joint names, their ranges and rate limits, so a
trial asks of the simulator only what it accepts.

Sea state and vessel (thesis 4.3.1 and A.2)
    Waves: a JONSWAP spectrum (DNV-RP-C205 3.5.5) realised as a sum of harmonics with random
    phases. The vessel answers with three single-degree-of-freedom RAOs (see `Vessel`); the
    hinge sits at midships, port side (thesis A.2), so roll moves it vertically too.
    *Uncompensated* operation: the deck moves with the vessel. *Compensated* operation: the
    hexapod leaves a small residual (a few % of the vessel motion) plus 0.5 s heave pulses
    whenever the vessel's motion at the hinge passes the hexapod's workspace limit (thesis
    4.3.1, Fig. 4.8).

Frames
    ``deck`` (docs/INTERFACE.md): x forward along the vessel, y to port (outboard, the boom at
    slew 0), z up: the vessel body frame of REP-103. Roll is about x, pitch about y, yaw is
    not modelled (the vessel keeps heading on DP).
"""
from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np

from g25_dynamics.joints import JOINT_NAMES
from g25_dynamics.inputs import joint_ranges
from g25_io import bags, contract
from g25_io.mcap import TYPESTORE
from g25_io.params_file import load_params


@dataclass(frozen=True)
class SeaState:
    """A short-term sea state.

    Attributes
    ----------
    hs_m : significant wave height Hs (m).
    tp_s : spectral peak period Tp (s).
    gamma : JONSWAP peak enhancement factor (-); 3.3 is the DNV-RP-C205 default.
    heading_deg : wave heading relative to the vessel (deg): 180 head seas, 90 beam seas on
        the port side, 0 following seas. Thesis A.2: 135.
    """

    hs_m: float = 1.5
    tp_s: float = 7.0
    gamma: float = 3.3
    heading_deg: float = 135.0


@dataclass(frozen=True)
class Vessel:
    """Linear vessel model: three uncoupled single-degree-of-freedom RAOs.

    Each motion x answers its excitation F as ``x = gain * F / (1 - r^2 + 2j*zeta*r)`` with
    ``r = omega * T_n / (2*pi)``: 1 at long periods, a resonance at the natural period
    ``T_n``, falling off as ``r^-2`` past it. Excitations per unit wave amplitude: heave 1;
    roll ``i*k*sin(heading)`` and pitch ``i*k*cos(heading)`` (the wave slope, deep water
    ``k = omega^2/g``). The defaults describe a ~90 m DP walk-to-work vessel; they are
    chosen so that at Hs 2.5 m, Tp 7 s the hinge heaves with ~1 m peaks at ~0.2 Hz as
    measured in thesis 4.3.1 (Fig. 4.6). ``pitch_gain`` < 1 stands for the averaging of
    the wave slope over a hull as long as the waves (Froude-Krylov).

    Attributes
    ----------
    heave_period_s, heave_damping : heave natural period (s) and damping ratio (-).
    roll_period_s, roll_damping : roll natural period (s) and damping ratio (-).
    pitch_period_s, pitch_damping, pitch_gain : pitch natural period (s), damping ratio (-)
        and excitation gain (-).
    hinge_m : gangway hinge in the vessel frame relative to the centre of motion (m):
        midships, port side, above the waterline (thesis A.2).
    """

    heave_period_s: float = 12.0
    heave_damping: float = 0.3
    roll_period_s: float = 12.0
    roll_damping: float = 0.1
    pitch_period_s: float = 6.5
    pitch_damping: float = 0.5
    pitch_gain: float = 0.35
    hinge_m: tuple = (0.0, 10.0, 8.0)


@dataclass(frozen=True)
class Compensation:
    """Residual deck motion under active motion compensation (thesis 4.3.1).

    Attributes
    ----------
    residual : fraction of the vessel motion left on the deck (-).
    workspace_m : hinge heave of the vessel (m) beyond which the hexapod cylinders reach
        their stroke; chosen so that at the thesis sea state (Hs 1.5 m) a pulse comes every
        few minutes, as in thesis Fig. 4.8.
    pulse_s : pulse duration (s); the thesis uses 0.5 s.
    """

    residual: float = 0.03
    workspace_m: float = 0.6
    pulse_s: float = 0.5


@dataclass(frozen=True)
class ImuNoise:
    """White sensor noise and stamp jitter of a MEMS IMU at 200 Hz (an Xsens MTi class).

    Attributes
    ----------
    accel_m_s2 : accelerometer noise standard deviation (m/s^2).
    gyro_rad_s : gyroscope noise standard deviation (rad/s).
    attitude_rad : roll/pitch noise of the orientation estimate (rad).
    jitter_s : standard deviation of the sampling-time jitter (s); clipped to 40 % of the
        sample interval so that the stamps keep increasing.
    """

    accel_m_s2: float = 0.006
    gyro_rad_s: float = 0.0012
    attitude_rad: float = 0.001
    jitter_s: float = 0.0005


def jonswap(omega, hs, tp, gamma=3.3):
    """JONSWAP wave spectrum S(omega) (m^2 s/rad), DNV-RP-C205 (2021) 3.5.5.

    ``S = A_gamma * 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (w/wp)^-4) * gamma^exp(-(w-wp)^2 /
    (2 sigma^2 wp^2))`` with ``A_gamma = 1 - 0.287 ln(gamma)``, sigma 0.07 below and 0.09
    above the peak frequency ``wp = 2 pi / Tp``.

    Parameters
    ----------
    omega : array, angular frequency (rad/s), > 0.
    hs, tp : significant wave height (m) and peak period (s).
    gamma : peak enhancement factor (-).
    """
    omega = np.asarray(omega, dtype=float)
    wp = 2.0 * np.pi / tp
    sigma = np.where(omega <= wp, 0.07, 0.09)
    pm = 5.0 / 16.0 * hs**2 * wp**4 * omega**-5.0 * np.exp(-1.25 * (omega / wp) ** -4.0)
    peak = gamma ** np.exp(-0.5 * ((omega - wp) / (sigma * wp)) ** 2)
    return (1.0 - 0.287 * np.log(gamma)) * pm * peak


def froya(f, mean_speed, height_m=10.0):
    """Frøya wind spectrum S(f) of the along-wind gust (m^2/s^2/Hz), DNV-RP-C205 2.3.2.

    ``S = 320 (U0/10)^2 (z/10)^0.45 / (1 + f~^n)^(5/(3n))``, ``f~ = 172 f (z/10)^(2/3)
    (U0/10)^-0.75``, n = 0.468, for the 1-hour mean speed U0 at 10 m.

    Parameters
    ----------
    f : array, frequency (Hz), > 0.
    mean_speed : 1-hour mean wind speed U0 (m/s), > 0.
    height_m : height above the sea surface z (m).
    """
    n = 0.468
    ft = 172.0 * np.asarray(f, dtype=float) * (height_m / 10.0) ** (2.0 / 3.0) \
        * (mean_speed / 10.0) ** -0.75
    return 320.0 * (mean_speed / 10.0) ** 2 * (height_m / 10.0) ** 0.45 \
        / (1.0 + ft**n) ** (5.0 / (3.0 * n))


def random_phase_harmonics(edges, spectrum, rng):
    """Random-phase realisation of a one-sided spectrum: one harmonic per frequency bin.

    Each bin gets a uniformly random frequency inside it (so the record never repeats), the
    amplitude ``sqrt(2 S(w) dw)`` and a uniformly random phase.

    Parameters
    ----------
    edges : array (m+1,), bin edges of the frequency (any unit), increasing.
    spectrum : callable, the one-sided spectral density per unit of that frequency.
    rng : numpy.random.Generator.

    Returns
    -------
    freq, amplitude, phase : arrays (m,): frequency, amplitude (signal unit), phase (rad).
    """
    width = np.diff(edges)
    freq = edges[:-1] + width * rng.uniform(size=width.size)
    amplitude = np.sqrt(2.0 * spectrum(freq) * width)
    return freq, amplitude, rng.uniform(0.0, 2.0 * np.pi, size=width.size)


def wave_harmonics(sea, rng, count=256):
    """Harmonic components of the wave elevation, DNV-RP-C205 3.5.

    Bins span 0.5 to 5 times the peak frequency, which holds all but ~0.2 % of the
    variance of a JONSWAP spectrum.

    Returns
    -------
    omega (rad/s), amplitude (m), phase (rad) : arrays (count,).
    """
    wp = 2.0 * np.pi / sea.tp_s
    edges = np.linspace(0.5 * wp, 5.0 * wp, count + 1)
    return random_phase_harmonics(
        edges, lambda w: jonswap(w, sea.hs_m, sea.tp_s, sea.gamma), rng)


def sdof_rao(omega, period_s, damping):
    """Complex single-degree-of-freedom transfer function ``1 / (1 - r^2 + 2j zeta r)``."""
    r = omega * period_s / (2.0 * np.pi)
    return 1.0 / (1.0 - r**2 + 2j * damping * r)


def vessel_raos(omega, heading_deg, vessel, gravity):
    """Vessel RAOs (see `Vessel`): complex array (3, m) of heave (m/m), roll and pitch (rad/m).

    Roll is positive about x forward (port side up), pitch about y to port (bow down);
    ``gravity`` (m/s^2) gives the deep-water wave number ``k = omega^2 / g``.
    """
    beta = math.radians(heading_deg)
    slope = 1j * omega**2 / gravity
    return np.stack([
        sdof_rao(omega, vessel.heave_period_s, vessel.heave_damping),
        slope * math.sin(beta) * sdof_rao(omega, vessel.roll_period_s, vessel.roll_damping),
        slope * math.cos(beta) * vessel.pitch_gain
        * sdof_rao(omega, vessel.pitch_period_s, vessel.pitch_damping),
    ])


def harmonic_sum(t, omega, coefficients, block=8192):
    """Evaluate ``x(t) = Re(sum_k c_k exp(i omega_k t))`` and its first two time derivatives.

    Parameters
    ----------
    t : array (n,), time (s).
    omega : array (m,), angular frequency (rad/s).
    coefficients : complex array (d, m), one row per signal.
    block : samples evaluated at once (bounds the memory to block * m complex values).

    Returns
    -------
    x, xdot, xddot : arrays (d, n).
    """
    t = np.asarray(t, dtype=float)
    c = np.asarray(coefficients)
    out = np.empty((3, c.shape[0], t.size))
    derived = np.stack([c, 1j * omega * c, -omega**2 * c])
    for start in range(0, t.size, block):
        e = np.exp(1j * np.outer(t[start:start + block], omega))
        out[:, :, start:start + block] = (derived @ e.T).real
    return out[0], out[1], out[2]


def hexapod_pulses(t, z, zdot, comp):
    """Deck heave acceleration pulses where the hexapod reaches its workspace (m/s^2).

    Whenever the vessel's hinge heave ``z`` leaves ``[-workspace, +workspace]``, the deck is
    dragged along: a one-cycle sine of acceleration over ``pulse_s``,
    ``a = pi v / T sin(2 pi tau / T)``, which gives the deck the vessel's heave velocity v
    in its first half and takes it back in the second (thesis 4.3.1, Fig. 4.8).

    Parameters
    ----------
    t, z, zdot : arrays (n,): time (s), vessel hinge heave (m) and heave velocity (m/s).
    comp : `Compensation`.
    """
    outside = np.abs(z) > comp.workspace_m
    starts = np.flatnonzero(outside[1:] & ~outside[:-1]) + 1
    accel = np.zeros_like(t)
    for i in starts:
        tau = t - t[i]
        inside = (tau >= 0.0) & (tau < comp.pulse_s)
        accel[inside] += np.pi * zdot[i] / comp.pulse_s \
            * np.sin(2.0 * np.pi * tau[inside] / comp.pulse_s)
    return accel


def rigid_body_imu(heave_acc, roll, pitch, hinge_m, gravity):
    """Accelerometer, gyroscope and orientation at the hinge from heave, roll and pitch.

    Orientation ``R = Ry(pitch) Rx(roll)`` (yaw 0). Body rates ``W = (roll', pitch' cos roll,
    -pitch' sin roll)``; the specific force in the body frame (what an accelerometer reads,
    gravity included, REP-145: +g on z at rest) is
    ``f = R^T (heave'' + g) e_z + W' x r + W x (W x r)`` at the hinge r.

    Parameters
    ----------
    heave_acc : array (n,), vertical acceleration of the centre of motion (m/s^2).
    roll, pitch : tuples (angle (rad), rate (rad/s), acceleration (rad/s^2)) of arrays (n,).
    hinge_m : hinge position in the body frame (m).
    gravity : gravitational acceleration g (m/s^2).

    Returns
    -------
    linear_acceleration (n,3) (m/s^2), angular_velocity (n,3) (rad/s),
    orientation (n,4) quaternion x, y, z, w.
    """
    phi, dphi, ddphi = roll
    theta, dtheta, ddtheta = pitch
    cphi, sphi, cth, sth = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    w = np.stack([dphi, dtheta * cphi, -dtheta * sphi], axis=1)
    wdot = np.stack([ddphi, ddtheta * cphi - dtheta * dphi * sphi,
                     -ddtheta * sphi - dtheta * dphi * cphi], axis=1)
    up = np.stack([-sth, sphi * cth, cphi * cth], axis=1)
    r = np.broadcast_to(np.asarray(hinge_m, dtype=float), w.shape)
    accel = (heave_acc + gravity)[:, None] * up + np.cross(wdot, r) + np.cross(w, np.cross(w, r))
    return accel, w, roll_pitch_quaternion(phi, theta)


def roll_pitch_quaternion(roll, pitch):
    """Quaternion (n,4), x, y, z, w, of ``R = Ry(pitch) Rx(roll)``; angles in rad."""
    ch, sh = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    return np.stack([sh * cp, ch * sp, -sh * sp, ch * cp], axis=1)


def deck_imu(t, sea, vessel, rng, compensation=None, *, gravity):
    """True deck motion at the hinge as an IMU would see it, at times ``t``.

    Parameters
    ----------
    t : array (n,), sample times (s), increasing.
    sea : `SeaState`; vessel : `Vessel`; rng : numpy.random.Generator.
    compensation : `Compensation`, or None for uncompensated operation.
    gravity : gravitational acceleration g (m/s^2).

    Returns
    -------
    linear_acceleration (n,3), angular_velocity (n,3), orientation (n,4) as `rigid_body_imu`.
    """
    omega, amplitude, phase = wave_harmonics(sea, rng)
    coeff = vessel_raos(omega, sea.heading_deg, vessel, gravity) * (amplitude * np.exp(1j * phase))
    x, xd, xdd = harmonic_sum(t, omega, coeff)
    if compensation is None:
        return rigid_body_imu(xdd[0], (x[1], xd[1], xdd[1]), (x[2], xd[2], xdd[2]),
                              vessel.hinge_m, gravity)
    hinge_y = vessel.hinge_m[1]
    pulses = hexapod_pulses(t, x[0] + hinge_y * x[1], xd[0] + hinge_y * xd[1], compensation)
    x, xd, xdd = compensation.residual * x, compensation.residual * xd, compensation.residual * xdd
    return rigid_body_imu(xdd[0] + pulses, (x[1], xd[1], xdd[1]), (x[2], xd[2], xdd[2]),
                          vessel.hinge_m, gravity)


def imu_stamps(duration_s, rate_hz, jitter_s, rng):
    """Sample times (s) at ``rate_hz`` with Gaussian jitter clipped to 40 % of the interval.

    The clip keeps the stamps strictly increasing.
    """
    dt = 1.0 / rate_hz
    nominal = np.arange(int(round(duration_s * rate_hz))) * dt
    return nominal + np.clip(rng.normal(0.0, jitter_s, nominal.size), -0.4 * dt, 0.4 * dt)


def quat_multiply(a, b):
    """Hamilton product ``a * b`` of quaternion arrays (n,4) in x, y, z, w order."""
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=1)


def sample_wind(t, mean_speed, direction_deg, rng, height_m=10.0, count=200):
    """Wind velocity (n,3) (m/s) in ``deck``: the mean plus Frøya gusts along it.

    Gust harmonics come from `froya` on log-spaced bins from 1/3600 Hz to 5 Hz
    (DNV-RP-C205 2.3.2). The velocity points along ``direction_deg`` (deg, from deck x
    towards deck y: the direction the air moves to); it is horizontal, z = 0.

    Parameters
    ----------
    t : array (n,), time (s).
    mean_speed : mean wind speed (m/s), > 0.
    direction_deg : direction of the wind velocity in ``deck`` (deg).
    rng : numpy.random.Generator.
    height_m : height above the sea (m) for the spectrum.
    """
    edges = np.geomspace(1.0 / 3600.0, 5.0, count + 1)
    f, amplitude, phase = random_phase_harmonics(
        edges, lambda f: froya(f, mean_speed, height_m), rng)
    gust = harmonic_sum(t, 2.0 * np.pi * f, (amplitude * np.exp(1j * phase))[None, :])[0][0]
    speed = mean_speed + gust
    a = math.radians(direction_deg)
    return np.stack([speed * math.cos(a), speed * math.sin(a), np.zeros_like(speed)], axis=1)


@dataclass(frozen=True)
class Step:
    """One step of a gangway procedure: ``joint`` moves from ``start`` to ``end``.

    Times in s; values in the joint's unit (rad for luff and slew, m for telescope).
    ``joint`` is an index into `JOINT_NAMES`, or None for a hold.
    """

    name: str
    joint: object
    t0: float
    t1: float
    start: float
    end: float


@dataclass(frozen=True)
class Landing:
    """Gangway pose at the landing point: luff (rad), slew (rad), telescope (m).

    Defaults are the thesis's manoeuvres (4.4): luff -20 deg, slew 90 deg, and an extension
    of 24 m, 1 m short of the stroke so the telescope can follow the landing point.
    """

    luff: float = math.radians(-20.0)
    slew: float = math.radians(90.0)
    telescope: float = 24.0


UNSTOW_LIFT = math.radians(5.0)
"""Luff lift out of the gangway rest (rad)."""


def stow_pose(params):
    """Stowed pose of the gangway: luff 0 rad, slew 0 rad, telescope fully retracted (m)."""
    return (0.0, 0.0, params.extension.retracted_length_m)


def rate_limits(params):
    """Joint rate limits in `JOINT_NAMES` order: luff (rad/s), slew (rad/s), telescope (m/s)."""
    return (params.joints.luff_rate_rad_s, params.joints.slew_rate_rad_s,
            params.extension.telescope_speed_m_s)


def transfer_procedure(duration_s, params, landing=Landing(), start_s=5.0, pause_s=2.0,
                       rate_fraction=0.9):
    """Steps of one transfer (thesis A.3) that fills ``duration_s``.

    Unstow (lift out of the rest), luff to the landing angle, slew out, extend to the
    landing point, hold while connected, retract, slew back, stow (`stow_pose`). Each move
    runs at ``rate_fraction`` of the joint's rate limit (`rate_limits`) at its peak (`ramp`);
    moves are separated by ``pause_s``; the hold takes what is left of ``duration_s``.

    Raises
    ------
    ValueError
        If the duration cannot hold the procedure (the message gives the minimum), or the
        landing pose is outside the joint ranges of ``params``.
    """
    ranges = joint_ranges(params)
    for name, value in zip(JOINT_NAMES, (landing.luff, landing.slew, landing.telescope)):
        lo, hi = ranges[name]
        if not lo <= value <= hi:
            raise ValueError(f'landing {name} = {value} is outside the joint range [{lo}, {hi}]')
    stow, limits = stow_pose(params), rate_limits(params)
    moves = [('unstow', 0, stow[0], UNSTOW_LIFT), ('luff', 0, UNSTOW_LIFT, landing.luff),
             ('slew', 1, stow[1], landing.slew), ('extend', 2, stow[2], landing.telescope),
             ('connected', None, 0.0, 0.0),
             ('retract', 2, landing.telescope, stow[2]), ('slew back', 1, landing.slew, stow[1]),
             ('stow', 0, landing.luff, stow[0])]
    lengths = [0.0 if j is None else ramp_duration(b - a, rate_fraction * limits[j])
               for _, j, a, b in moves]
    hold = duration_s - start_s - sum(lengths) - pause_s * len(moves)
    if hold <= 0.0:
        raise ValueError(f'duration {duration_s:g} s is too short for a transfer procedure: '
                         f'it needs more than {duration_s - hold:.1f} s')
    steps, t = [], start_s
    for (name, joint, a, b), length in zip(moves, lengths):
        length = hold if joint is None else length
        steps.append(Step(name, joint, t, t + length, a, b))
        t += length + pause_s
    return tuple(steps)


def ramp_duration(delta, peak_rate):
    """Duration (s) of a `ramp` over ``delta`` whose peak rate is ``peak_rate``."""
    return np.pi * abs(delta) / (2.0 * peak_rate)


def ramp(tau):
    """Cosine ramp 0 -> 1 over tau in [0, 1]: ``(1 - cos(pi tau)) / 2``; peak slope pi/2."""
    tau = np.clip(tau, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * tau)), 0.5 * np.pi * np.sin(np.pi * tau)


def sample_joints(t, steps, start_pose):
    """Joint positions and velocities at times ``t`` for a procedure of `Step` that starts at
    ``start_pose`` (luff rad, slew rad, telescope m).

    Returns
    -------
    position, velocity : arrays (n,3), columns in `JOINT_NAMES` order (rad, rad, m and
    rad/s, rad/s, m/s).
    """
    t = np.asarray(t, dtype=float)
    position = np.tile(np.asarray(start_pose, dtype=float), (t.size, 1))
    velocity = np.zeros((t.size, 3))
    for step in steps:
        if step.joint is None:
            continue
        length = step.t1 - step.t0
        s, ds = ramp((t - step.t0) / length)
        after = t >= step.t0
        position[after, step.joint] = step.start + (step.end - step.start) * s[after]
        velocity[:, step.joint] += (step.end - step.start) * ds / length
    return position, velocity


@dataclass(frozen=True)
class TrialSpec:
    """Everything that defines a synthetic sea trial; equal specs give equal trials.

    Attributes
    ----------
    duration_s : record length (s).
    sea, vessel : `SeaState`, `Vessel`.
    compensation : `Compensation`, or None for uncompensated operation.
    wind_speed : mean wind speed (m/s); wind_direction_deg : its direction in ``deck``
        (deg, see `sample_wind`).
    landing : `Landing` pose of the transfer (`transfer_procedure`).
    seed : seed of the random streams (waves, IMU noise and jitter, wind).
    start_ns : stamp of t = 0 (ns since the epoch).
    imu_hz, joints_hz, wind_hz : publication rates (Hz).
    noise : `ImuNoise`.
    """

    duration_s: float = 300.0
    sea: SeaState = SeaState()
    vessel: Vessel = Vessel()
    compensation: Compensation = Compensation()
    wind_speed: float = 8.0
    wind_direction_deg: float = 0.0
    landing: Landing = Landing()
    seed: int = 0
    start_ns: int = 1_717_243_200_000_000_000
    imu_hz: float = 200.0
    joints_hz: float = 20.0
    wind_hz: float = 10.0
    noise: ImuNoise = ImuNoise()


def sample_trial(spec, params=None):
    """Draw a sea trial of the gangway ``params`` (default: the bundled ``config/g25.yaml``).

    Returns
    -------
    dict of arrays: ``imu_t`` (n,) s, ``linear_acceleration``, ``angular_velocity`` (n,3),
    ``orientation`` (n,4); ``joints_t`` (m,) s, ``position``, ``velocity`` (m,3) in
    `JOINT_NAMES` order; ``wind_t`` (k,) s, ``wind`` (k,3) m/s; ``steps``: the procedure.
    """
    params = load_params() if params is None else params
    waves, imu_noise, wind = np.random.default_rng(spec.seed).spawn(3)
    steps = transfer_procedure(spec.duration_s, params, spec.landing)
    imu_t = imu_stamps(spec.duration_s, spec.imu_hz, spec.noise.jitter_s, imu_noise)
    accel, gyro, quat = deck_imu(imu_t, spec.sea, spec.vessel, waves, spec.compensation,
                                 gravity=params.loads.gravity_m_s2)
    n = imu_t.size
    error = imu_noise.normal(0.0, spec.noise.attitude_rad, (n, 2))
    joints_t = np.arange(int(round(spec.duration_s * spec.joints_hz))) / spec.joints_hz
    position, velocity = sample_joints(joints_t, steps, stow_pose(params))
    wind_t = np.arange(int(round(spec.duration_s * spec.wind_hz))) / spec.wind_hz
    return {
        'imu_t': imu_t,
        'linear_acceleration': accel + imu_noise.normal(0.0, spec.noise.accel_m_s2, (n, 3)),
        'angular_velocity': gyro + imu_noise.normal(0.0, spec.noise.gyro_rad_s, (n, 3)),
        'orientation': quat_multiply(quat, roll_pitch_quaternion(error[:, 0], error[:, 1])),
        'joints_t': joints_t, 'position': position, 'velocity': velocity,
        'wind_t': wind_t,
        'wind': sample_wind(wind_t, spec.wind_speed, spec.wind_direction_deg, wind),
        'steps': steps,
    }


def _stamps_ns(start_ns, t):
    return start_ns + np.round(np.asarray(t) * 1e9).astype(np.int64)


def _header(stamp_ns):
    types = TYPESTORE.types
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return types['std_msgs/msg/Header'](types['builtin_interfaces/msg/Time'](sec, nsec),
                                        contract.DECK_FRAME)


def serialize_trial(trial, spec):
    """CDR bytes of a trial per topic, as ``bags.write_bag`` takes them, on the contract's
    topics (absolute names) with the contract's types and QoS.

    The log time of every message is its header stamp. The IMU covariances are diagonal,
    the variances of `ImuNoise` (the attitude variance for all three orientation axes).
    """
    imu_topic, joint_topic, wind_topic = contract.DECK_IMU, contract.JOINT_COMMANDS, contract.WIND
    types, ser = TYPESTORE.types, TYPESTORE.serialize_cdr
    vec, quat = types['geometry_msgs/msg/Vector3'], types['geometry_msgs/msg/Quaternion']
    imu, joint, v3s = types[imu_topic.type], types[joint_topic.type], types[wind_topic.type]
    cov = [np.diag(np.full(3, s**2)).ravel() for s in
           (spec.noise.attitude_rad, spec.noise.gyro_rad_s, spec.noise.accel_m_s2)]
    imu_ns = _stamps_ns(spec.start_ns, trial['imu_t'])
    imu_raw = [ser(imu(_header(s), quat(*q), cov[0], vec(*w), cov[1], vec(*a), cov[2]),
                   imu_topic.type)
               for s, q, w, a in zip(imu_ns, trial['orientation'].tolist(),
                                     trial['angular_velocity'].tolist(),
                                     trial['linear_acceleration'].tolist())]
    joint_ns = _stamps_ns(spec.start_ns, trial['joints_t'])
    empty = np.zeros(0)
    joint_raw = [ser(joint(_header(s), list(JOINT_NAMES), np.asarray(p), np.asarray(v), empty),
                     joint_topic.type)
                 for s, p, v in zip(joint_ns, trial['position'], trial['velocity'])]
    wind_ns = _stamps_ns(spec.start_ns, trial['wind_t'])
    wind_raw = [ser(v3s(_header(s), vec(*w)), wind_topic.type)
                for s, w in zip(wind_ns, trial['wind'].tolist())]
    return [('/' + topic.name, topic.type, topic.qos, stamps, raws) for topic, stamps, raws in (
        (imu_topic, imu_ns, imu_raw), (joint_topic, joint_ns, joint_raw),
        (wind_topic, wind_ns, wind_raw))]


def write_trial(path, spec, storage='mcap', params=None):
    """Draw the trial of ``spec`` (`sample_trial` of ``params``) and write it as a rosbag2 bag
    (``'mcap'`` or ``'sqlite3'``).

    Returns
    -------
    The trial dict of `sample_trial`.
    """
    trial = sample_trial(spec, params)
    bags.write_bag(path, serialize_trial(trial, spec), storage)
    return trial


def write_split_trial(folder, spec, split_s, storage='mcap', params=None):
    """Draw the trial of ``spec`` and write it as a recorder splitting its recording does:
    one rosbag2 bag per ``split_s`` of stamp time, ``folder/part_000``, ``part_001``, ...,
    each message in the bag of its stamp (bag k+1 starts where bag k ends).

    Returns
    -------
    (the trial dict of `sample_trial`, the bag paths in time order).
    """
    trial = sample_trial(spec, params)
    topics = serialize_trial(trial, spec)
    split_ns = int(round(split_s * 1e9))
    count = int(np.ceil(spec.duration_s / split_s))
    paths = []
    for k in range(count):
        part = []
        for topic, msgtype, qos, stamps, raws in topics:
            mine = np.flatnonzero((stamps - spec.start_ns) // split_ns == k)
            part.append((topic, msgtype, qos, stamps[mine], [raws[i] for i in mine]))
        paths.append(Path(folder) / f'part_{k:03d}')
        bags.write_bag(paths[-1], part, storage)
    return trial, paths
