"""The gangway joints (luff, slew, telescope) as the drives move them.

A commanded position is a target: each drive moves towards it on the time-optimal
trapezoidal profile its rate limit and its acceleration allow (luff 2.2 deg/s, slew 10 deg/s,
telescope 1 m/s; thesis 4.4). The luff and slew accelerations follow from the drive torque and
the rotating inertia, T / I (eq. 4.30, 4.33), the same bang-coast-bang motion as the thesis's
torque profiles. The accelerations are what loads the structure.
"""
import math

import numba

JOINT_NAMES = ('luff', 'slew', 'telescope')


@numba.njit(cache=True)
def drive_step(position, velocity, target, rate, max_acceleration, dt):
    """One step ``dt`` (s) of a drive towards ``target``: returns (position, velocity, acceleration).

    Units are those of the joint (rad or m, per s, per s^2). The drive accelerates at most at
    ``max_acceleration`` up to ``rate``, brakes so as to stop on the target, and lands on it
    when the target is within one step of rest or the discrete profile would pass it.
    """
    error = target - position
    if abs(error) <= 0.5 * max_acceleration * dt * dt and abs(velocity) <= max_acceleration * dt:
        return target, 0.0, -velocity / dt
    wanted = math.copysign(min(rate, math.sqrt(2.0 * max_acceleration * abs(error))), error)
    change = min(max(wanted - velocity, -max_acceleration * dt), max_acceleration * dt)
    new_velocity = velocity + change
    new_position = position + 0.5 * (velocity + new_velocity) * dt
    if (target - new_position) * error < 0:
        return target, 0.0, -velocity / dt
    return new_position, new_velocity, change / dt


def tracking_state(target, rate, interval_s, rate_limit, max_acceleration):
    """Steady motion of a drive (:func:`drive_step`) that follows commands moving at ``rate``
    (rad/s or m/s), issued ``interval_s`` (s) apart, as the latest one, ``target``, applies:
    returns (position, velocity).

    The commands are a staircase that lags the motion it samples by half a step, |v| Δ/2, on
    average; the drive follows it a braking distance v²/(2a) behind, where the speed it
    wants, sqrt(2 a e), is v. So it runs at v, v²/(2a) + |v| Δ/2 behind the latest command.
    That holds while it cannot finish a step within one interval: from rest to rest a step
    |v| Δ takes 2 sqrt(|v| Δ / a), longer than Δ when |v| > a Δ / 4. Slower, the drive stops
    on every command, and it is at rest on ``target``. A rate above ``rate_limit`` is cut to
    it (the drive cannot go faster).
    """
    v = min(max(rate, -rate_limit), rate_limit)
    if not (interval_s > 0.0 and abs(v) > 0.25 * max_acceleration * interval_s):
        return target, 0.0
    lag = v * v / (2.0 * max_acceleration) + 0.5 * abs(v) * interval_s
    return target - math.copysign(lag, v), v
