"""The gangway joints (luff, slew, telescope) as the drives move them.

Each kinematic drive is a position servo: a position loop around a velocity loop, critically
damped at its natural frequency (``joints.drive_bandwidth_hz``), under the rate limit and the
acceleration its drive allows (luff 2.2 deg/s, slew 10 deg/s, telescope 1 m/s; thesis 4.4;
the luff and slew accelerations from the drive torque beyond the dead-weight moment on the
rotating inertia, eq. 4.30, 4.33). Its reference is the latest command. A single target is
reached as the limits allow; a stream of commands (a staircase sampling one trajectory) is
followed smoothly, the servo filtering out the staircase. The accelerations are what loads
the structure. The thesis moves joints from rest to rest only (bang-coast-bang); how a drive
follows a command stream it leaves open (docs/VALIDATION.md §7).
"""
import math

import numba

JOINT_NAMES = ('luff', 'slew', 'telescope')

BRAKING_SHARE = 0.5
"""Share of the acceleration limit the position loop plans to brake with: the velocity loop
needs the rest to follow it, so that a move stops on its target without passing it."""


@numba.njit(cache=True)
def drive_step(position, velocity, target, rate, max_acceleration, bandwidth, dt):
    """One step ``dt`` (s) of a drive towards ``target``: returns (position, velocity,
    acceleration).

    Units are those of the joint (rad or m, per s, per s^2); ``bandwidth`` is the servo's
    natural frequency w (rad/s). A position loop of gain w / 2 asks a velocity loop of gain
    2 w for a speed: a critically damped second order system, x / r = w^2 / (s + w)^2, while
    no limit acts. The speed asked is at most ``rate`` and at most the speed from which
    braking at ``BRAKING_SHARE`` of the limit still stops on the target (the discrete braking
    curve u^2 / (2a') + u dt / 2 <= e - (u_0 + u) dt / 2, e the error, u_0 the velocity
    towards the target); the acceleration is at most ``max_acceleration`` (what the drive
    can give), and the position follows the velocity by the trapezoidal rule.
    """
    error = target - position
    towards = math.copysign(1.0, error)
    braking = BRAKING_SHARE * max_acceleration
    reach = abs(error) - 0.5 * towards * velocity * dt
    # u = a' (-dt + sqrt(dt^2 + 2 reach / a')), written so that a' = 0 gives 0.
    stopping = 0.0
    if reach > 0.0 and braking > 0.0:
        stopping = 2.0 * reach / (dt + math.sqrt(dt * dt + 2.0 * reach / braking))
    speed = towards * min(0.5 * bandwidth * abs(error), stopping, rate)
    acceleration = min(max(2.0 * bandwidth * (speed - velocity), -max_acceleration),
                       max_acceleration)
    new_velocity = velocity + acceleration * dt
    return position + 0.5 * (velocity + new_velocity) * dt, new_velocity, acceleration


STREAM_INTERVAL_S = 0.5
"""Commands of a joint at most this far apart (s) are a stream: samples of one trajectory."""
PREDICTION_S = 1.0
"""How long (s) the servo's reference goes on by a stream's last step without its commands
(lost on the way to the monitor: the drive itself had them) before it holds the last one:
a node that falls behind loses a reliable topic's commands a queue at a time (10 at 20 Hz,
0.5 s), and a reference held that long moves the drive by a full-torque pulse."""
INTERVAL_TOLERANCE = 0.2
"""Share by which an interval may exceed its stream's before it counts as commands lost:
above the stamps' jitter (2 ms rms at 50 ms leaves the damage as it is, docs/VALIDATION.md
§7)."""


@numba.njit(cache=True)
def stream_command(target, command_time, interval, new_target, stamp):
    """A drive's stream estimate after a command ``new_target`` at ``stamp`` (s), the latest
    before it ``target`` at ``command_time``, the stream's interval so far ``interval`` (s):
    returns (rate, interval), the staircase's slope (per s) and the stream's interval.

    Commands at most :data:`STREAM_INTERVAL_S` apart are a stream. Its slope is the secant
    through the two latest commands, whatever was lost between them (they sample one
    trajectory). Its interval is the latest one, unless that is longer than the known interval
    by more than :data:`INTERVAL_TOLERANCE` of it: then commands were lost and the known one
    stays (a stream that really slowed down is then predicted on a finer staircase of the
    same line). After a longer pause the command is a target: rate 0, the pause as interval.
    """
    since = stamp - command_time
    if not 0.0 < since <= STREAM_INTERVAL_S:
        return 0.0, since
    rate = (new_target - target) / since
    if 0.0 < interval <= STREAM_INTERVAL_S and since > (1.0 + INTERVAL_TOLERANCE) * interval:
        return rate, interval
    return rate, since


@numba.njit(cache=True)
def servo_reference(target, rate, command_time, interval, time):
    """The servo's reference at ``time`` (s): the latest command ``target``, or, once a
    stream's next command is overdue, what it would have been.

    A stream's next command (``rate`` and ``interval`` from :func:`stream_command`) that has
    not come when it was due is taken as lost on the way to the monitor (the gangway's own
    drive had it): the staircase goes on along its slope, a step ``rate`` ``interval`` per
    interval, for up to :data:`PREDICTION_S`; then the last one holds. A command merely late
    lands where the prediction put the reference, so nothing waits for it. A command after a
    longer pause is a target and holds.
    """
    if not 0.0 < interval <= STREAM_INTERVAL_S:
        return target
    overdue = math.floor((time - command_time) / interval + 1e-9)  # due: on time counts
    predicted = min(max(overdue, 0.0), math.floor(PREDICTION_S / interval))
    return target + predicted * rate * interval


TRACKING_INTERVALS = 200
"""Command intervals :func:`tracking_state` runs the drive for: its motion has settled."""


def tracking_state(target, rate, interval_s, since_s, rate_limit, max_acceleration,
                   bandwidth, dt):
    """Settled motion of a drive (:func:`drive_step`, steps ``dt``, s) that follows commands
    moving at ``rate`` (rad/s or m/s), issued ``interval_s`` (s) apart, ``since_s`` (s) after
    the latest one, ``target``: returns (position, velocity).

    Taken from the drive law itself, run over :data:`TRACKING_INTERVALS` commands from the
    larger of the linear servo's ramp lag, 2 v / w, and the braking distance at the share of
    the limit it brakes with, behind the commands' mean line (the settled motion does not
    depend on the start). A rate above ``rate_limit`` is cut to it (the drive cannot go
    faster).
    """
    v = min(max(rate, -rate_limit), rate_limit)
    steps = max(1, int(round(interval_s / dt)))
    if v == 0.0 or not interval_s > 0.0:
        return target, 0.0
    step = v * steps * dt
    braking = BRAKING_SHARE * max_acceleration
    lag = max(2.0 * abs(v) / bandwidth, v * v / (2.0 * braking) if braking > 0.0 else 0.0)
    position = target - TRACKING_INTERVALS * step - 0.5 * step - math.copysign(lag, v)
    velocity = v
    for k in range(TRACKING_INTERVALS, 0, -1):
        for _ in range(steps):
            position, velocity, _ = drive_step(position, velocity, target - k * step,
                                               rate_limit, max_acceleration, bandwidth, dt)
    for n in range(int(round(since_s / dt))):
        reference = servo_reference(target, v, 0.0, steps * dt, n * dt)
        position, velocity, _ = drive_step(position, velocity, reference, rate_limit,
                                           max_acceleration, bandwidth, dt)
    return position, velocity
