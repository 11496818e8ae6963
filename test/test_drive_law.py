"""The kinematic drive (joints.drive_step, joints.servo_reference): a critically damped position
servo within its limits, against the closed forms of a linear servo and of the time-optimal
move, and the damage it gives against the timing of the commands (docs/VALIDATION.md §7)."""
import importlib.util
import math
from pathlib import Path

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from g25_dynamics.joints import PREDICTION_S, drive_step, servo_reference, stream_command
from g25_dynamics.simulator import SimulatorConfig
from g25_io.params_file import load_params

DT = 0.0025
W = 2.0 * math.pi  # a 1 Hz servo (rad/s)
SLEW = dict(rate=0.1745, limit=1.13)

commands = st.lists(st.tuples(st.floats(-0.5, 0.5), st.integers(1, 200),
                              st.floats(0.05, 1.5)), min_size=1, max_size=30)


@settings(max_examples=100, deadline=None)
@given(commands, st.floats(0.02, 1.0), st.floats(0.3, 4.0))
def test_the_acceleration_never_exceeds_the_limit(commands, rate, bandwidth_hz):
    """Targets that jump back and forth, held any number of steps, under a limit that changes
    with them (the dead-weight moment moves it), at any bandwidth: every step's acceleration
    is within that step's limit and is the change of the velocity, and the speed within the
    rate. (The time-optimal law landed on a target it would pass at -v/dt: up to 7 times the
    slew's limit on a sea trial.) Held, the drive settles on the last target."""
    w = 2.0 * math.pi * bandwidth_hz
    position = velocity = 0.0
    for target, steps, limit in commands:
        for _ in range(steps):
            before = velocity
            position, velocity, acceleration = drive_step(position, velocity, target, rate,
                                                          limit, w, DT)
            assert abs(acceleration) <= limit * (1 + 1e-12)
            assert acceleration == pytest.approx((velocity - before) / DT, abs=1e-9)
            assert abs(velocity) <= rate * (1 + 1e-12)
    target, _, limit = commands[-1]
    for _ in range(int((2.0 / rate + 4.0 / (limit * rate) + 30.0 / w) / DT)):
        position, velocity, _ = drive_step(position, velocity, target, rate, limit, w, DT)
    assert abs(position - target) <= 1e-9 and abs(velocity) <= 1e-9


def test_a_small_step_is_the_critically_damped_response():
    """A step no limit cuts (1 mrad on the slew): x(t) = d (1 - (1 + w t) e^(-w t)), the
    closed form of x / r = w^2 / (s + w)^2, within 0.3 % of the step over 3 s."""
    d, position, velocity, worst = 1e-3, 0.0, 0.0, 0.0
    for k in range(1, int(3.0 / DT) + 1):
        position, velocity, _ = drive_step(position, velocity, d, SLEW['rate'], SLEW['limit'],
                                           W, DT)
        t = k * DT
        worst = max(worst, abs(position - d * (1.0 - (1.0 + W * t) * math.exp(-W * t))))
    assert worst <= 3e-3 * d


@pytest.mark.parametrize('distance, limit, rate', [
    (0.1, 1.13, 0.1745),   # slew, short: the servo's own time sets it
    (1.5, 1.13, 0.1745),   # slew, 86 deg: coasts at 10 deg/s
    (0.35, 0.36, 0.0384),  # luff, 20 deg
    (9.0, 0.5, 1.0)])      # telescope, 16 to 25 m
def test_a_move_from_rest_never_passes_its_target(distance, limit, rate):
    """From rest to a target the drive never passes it, and comes within 0.1 % of it no later
    than the time-optimal move (closed form: 2 sqrt(d/a), or d/v + v/a with a coast), doubled
    for braking at half the limit, plus the linear servo's own time to 0.1 %
    ((1 + w t) e^(-w t) = 1e-3 at w t = 9.23)."""
    if math.sqrt(distance * limit) < rate:
        optimal = 2.0 * math.sqrt(distance / limit)
    else:
        optimal = distance / rate + rate / limit
    position = velocity = 0.0
    arrived = None
    for k in range(int((2 * optimal + 20.0) / DT)):
        position, velocity, _ = drive_step(position, velocity, distance, rate, limit, W, DT)
        assert position <= distance * (1 + 1e-12)
        if arrived is None and distance - position <= 1e-3 * distance:
            arrived = (k + 1) * DT
    assert arrived <= 2.0 * optimal + 9.23 / W


def follow(commands, times, steps, rate=SLEW['rate'], limit=SLEW['limit']):
    """Drive positions and accelerations at each step of ``DT`` following ``commands`` at
    ``times`` (s) through the servo's reference, as the kernel does."""
    position = velocity = 0.0
    target = command_rate = 0.0
    command_time, interval = -1e9, 0.0
    k, out = 0, np.empty((2, steps))
    for n in range(steps):
        t = n * DT
        while k < len(times) and times[k] <= t:
            command_rate, interval = stream_command(target, command_time, interval, commands[k],
                                                    times[k])
            target, command_time = commands[k], times[k]
            k += 1
        reference = servo_reference(target, command_rate, command_time, interval, t)
        position, velocity, out[1, n] = drive_step(position, velocity, reference, rate, limit,
                                                   W, DT)
        out[0, n] = position
    return out


def test_a_stream_of_commands_is_followed_at_its_rate_behind_by_the_servo_lag():
    """20 Hz commands of a slew at 0.15 rad/s: after 4 s the drive runs behind the commands'
    mean line (the staircase is half a step behind its samples) by 2 v / w, the ramp lag of a
    critically damped type-1 servo, within 2 % (1.0 % measured: the commands apply at the
    step after their stamps)."""
    v, interval = 0.15, 0.05
    times = np.arange(0.0, 8.0, interval)
    x = follow(v * times, times, int(8.0 / DT))[0]
    t = np.arange(x.size) * DT
    late = (t >= 4.0) & (t < 7.9)
    lag = np.mean(v * (t[late] - 0.5 * interval) - x[late])
    assert lag == pytest.approx(2.0 * v / W, rel=0.02)


def test_the_stream_estimate_keeps_its_interval_across_lost_commands():
    """stream_command: the slope is the secant of the two latest commands; an interval
    longer than the stream's by more than the tolerance is commands lost (the stream's
    interval stays); a shorter one is the stream's; a pause beyond a stream's is a target."""
    assert stream_command(1.0, 2.0, 0.05, 1.03, 2.15) == pytest.approx((0.2, 0.05))
    assert stream_command(1.0, 2.0, 0.05, 1.01, 2.055) == pytest.approx((0.01 / 0.055, 0.055))
    assert stream_command(1.0, 2.0, 0.1, 1.01, 2.05) == pytest.approx((0.2, 0.05))
    assert stream_command(1.0, 2.0, 0.05, 1.5, 3.0) == (0.0, 1.0)


@pytest.mark.parametrize('lost', [1, 2, 10, int(PREDICTION_S / 0.05)])
def test_commands_lost_on_the_way_leave_the_motion_as_it_was(lost):
    """A stream with ``lost`` commands missing (up to PREDICTION_S of them; 10: a reliable
    queue's depth, what a node that falls behind loses at a time) in the middle of the slew:
    the reference goes on along the commands' line, each step at most a step ``DT`` later
    than the command would have applied. A step of size v interval delayed d moves the drive
    by at most its impulse v interval d times the servo's impulse response peak, w / e
    (w^2 t e^(-w t) at t = 1 / w): the drive is within that bound, summed over the lost
    commands, of the full stream's motion throughout."""
    v, interval = 0.15, 0.05
    times = np.arange(0.0, 6.0, interval)
    full = follow(v * times, times, int(6.0 / DT))[0]
    keep = np.ones(times.size, bool)
    keep[60:60 + lost] = False
    gappy = follow(v * times[keep], times[keep], int(6.0 / DT))[0]
    bound = lost * v * interval * DT * W / math.e
    assert np.abs(gappy - full).max() <= bound


def test_dense_losses_on_a_curved_path_stay_within_the_prediction_error():
    """A slew back and forth, x = A (1 - cos(W t)), commanded at 20 Hz, with most of its
    commands lost at random, in runs of 1 to 7 between runs of 1 to 3 received (the runs a
    node at the edge of its machine lost live, docs/OPERATIONS.md §6, packed close). Over a gap of length L the secant slope and the step
    ahead along it miss the path by at most a L^2 (a the path's peak acceleration), and a
    reference error e changes the servo's acceleration by w^2 e (a position loop w / 2
    inside a velocity loop 2 w): the drive's acceleration is within w^2 a L^2 of the full
    stream's throughout. (Predicting by the last step received, which after a loss spans the
    gap, stepped the reference by whole gaps: 1.17 rad/s^2 off here, the slew's limit.)"""
    amplitude, omega, interval = 0.3, 0.4, 0.05
    times = np.arange(0.0, 30.0, interval)
    path = amplitude * (1.0 - np.cos(omega * times))
    rng = np.random.default_rng(3)
    keep, k = np.ones(times.size, bool), 10
    while k < times.size - 10:
        run = rng.integers(1, 8)
        keep[k:k + run] = False
        k += run + rng.integers(1, 4)
    assert 0.5 < 1.0 - keep.mean() < 0.8
    full = follow(path, times, int(30.0 / DT))[1]
    gappy = follow(path[keep], times[keep], int(30.0 / DT))[1]
    longest = interval * (np.diff(np.flatnonzero(keep)).max())
    bound = W * W * amplitude * omega * omega * longest * longest
    assert np.abs(gappy - full).max() <= bound


def _drive_timing():
    spec = importlib.util.spec_from_file_location(
        'drive_timing', Path(__file__).parents[1] / 'scripts' / 'drive_timing.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_the_damage_does_not_hang_on_the_timing_of_the_commands():
    """The table of docs/VALIDATION.md §7 (scripts/drive_timing.py: 60 s of a sea trial with
    the luff and slew moving): lost bursts of deck samples, commands lost inside them, every
    command a step late, stamps jittered 2 ms rms: the damage within 25 % of the recorded
    stream's (on the time-optimal drive these moved it 0.08 to 2,100 times)."""
    timing, params, config = _drive_timing(), load_params(), SimulatorConfig()
    runs = dict((name, timing.damage(events, params, config))
                for name, events in timing.timing_runs(5, 60.0, config.time_step_s))
    recorded = runs.pop('as recorded')[2]
    for name, (_, _, damage) in runs.items():
        assert damage == pytest.approx(recorded, rel=0.25), name
