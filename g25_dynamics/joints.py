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
