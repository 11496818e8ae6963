"""A restart of the monitor (a SIGKILL and a new process, as ``bench/kill_campaign.py`` does
live) loses the dynamic state of the gangway, and nothing else: its outputs after the restart
stay within the uninterrupted run's own dynamic range, and its damage within what that lost
state can add. Offline, without DDS: each record a new :class:`GangwayStream` fed the inputs
from the restart on (as a restarted simulator node receives them), the fatigue accumulator
saved and loaded through :mod:`g25_fatigue.state` between records (as the fatigue node
resumes), inputs lost while the monitor is down.

Before the fix the drives started a record at rest on a moving command and caught up at full
torque: a restart mid-slew swung the lateral base stress by 330 MPa and added 1e-6 to 1e-5
of damage, against 4e-9 of the whole uninterrupted run over the same samples.
"""
import math

import numpy as np
import pytest

from g25_dynamics import inputs, kernel
from g25_dynamics.joints import JOINT_NAMES, drive_step, tracking_state
from g25_dynamics.simulator import SimulatorConfig
from g25_dynamics.stream import GangwayStream
from g25_fatigue.miner import MinerAccumulator
from g25_fatigue.sn_curve import parse_sn_curve
from g25_fatigue.state import load_state, save_state
from g25_io import seatrial
from g25_io.params_file import load_params

PARAMS = load_params(None)
CONFIG = SimulatorConfig()
POSE = {'luff': 0.0, 'slew': 0.0, 'telescope': 16.0}
"""The campaign's initial pose (stowed), held until the first joint command."""
SPEC = seatrial.TrialSpec(duration_s=121.0, seed=0)
END_S = 64.0
"""The trial up to here: stowed, unstow, luff to -20 deg, slew to 90 deg, extend (s)."""
RESTARTS_S = (14.0, 21.5, 33.0, 37.5, 41.0, 45.5, 52.0, 58.0)
"""Restart moments (trial s): mid-luff, the start, peak and end of the slew, mid-extension."""
DOWN_S = 2.0
"""The monitor is down this long at each restart: those inputs are lost (s)."""
WINDOW_S = 3.0
"""Longer than the gangway's longest natural period at 16 m (the first torsion mode,
2.41 rad/s: 2.6 s), so a window holds a whole oscillation of every mode (s)."""
CURVE = parse_sn_curve('B1')


@pytest.fixture(scope='module')
def trial_rows():
    """The trial as stream inputs in stamp order (joint commands, wind, then deck at equal
    stamps); joint commands carry positions only, as the campaign's feeder sends them."""
    trial = seatrial.sample_trial(SPEC)
    ns = lambda t: SPEC.start_ns + np.round(np.asarray(t) * 1e9).astype(np.int64)  # noqa: E731
    deck = inputs.deck_rows(trial['linear_acceleration'], trial['angular_velocity'],
                            trial['orientation'])
    joints = np.array([inputs.joint_command_row(dict(zip(JOINT_NAMES, p)))
                       for p in trial['position']])
    wind = np.array([inputs.wind_row(v) for v in trial['wind']])
    kinds = np.concatenate([np.full(len(joints), kernel.JOINTS), np.full(len(wind), kernel.WIND),
                            np.full(len(deck), kernel.DECK)])
    stamps = np.concatenate([ns(trial['joints_t']), ns(trial['wind_t']), ns(trial['imu_t'])])
    rank = np.concatenate([np.zeros(len(joints)), np.ones(len(wind)), np.full(len(deck), 2)])
    order = np.lexsort((rank, stamps))
    keep = stamps[order] < ns(END_S)
    return kinds[order][keep], stamps[order][keep], np.concatenate([joints, wind, deck])[
        order][keep]


def run(rows, lo_s, hi_s):
    """Base stress (stamp ns, sigma_x Pa, sigma_z Pa) of a new stream fed the inputs stamped
    in [lo_s, hi_s) of the trial: the record a monitor started at ``lo_s`` computes."""
    kinds, stamps, values = rows
    t = (stamps - SPEC.start_ns) * 1e-9
    inside = (t >= lo_s) & (t < hi_s)
    stream = GangwayStream(PARAMS, CONFIG, POSE)
    results = [stream.push(kinds[inside], stamps[inside], values[inside]), stream.flush()]
    out = np.concatenate([r.outputs for r in results])
    return np.concatenate([r.stamp_ns for r in results]), out[:, 3], out[:, 6]


def resumed_damage(pieces, path):
    """Governing damage of base-stress pieces pushed into one accumulator, saved after each
    piece and loaded before the next, as the fatigue node checkpoints and resumes."""
    accumulator = MinerAccumulator(CURVE)
    for k, (stamps, sx, sz) in enumerate(pieces):
        if k:
            accumulator = load_state(path, CURVE)
        accumulator.push(stamps * 1e-9, sx, sz)
        save_state(path, accumulator)
    return accumulator


@pytest.fixture(scope='module')
def campaign(trial_rows, tmp_path_factory):
    """The uninterrupted run from 0 s, and the run restarted at RESTARTS_S: per record its
    outputs and the uninterrupted run's at the same stamps."""
    whole = run(trial_rows, 0.0, END_S)
    starts = (0.0,) + tuple(t + DOWN_S for t in RESTARTS_S)
    ends = RESTARTS_S + (END_S,)
    records = []
    for lo, hi in zip(starts, ends):
        restarted = run(trial_rows, lo, hi)
        at = np.searchsorted(whole[0], restarted[0])
        np.testing.assert_array_equal(whole[0][at], restarted[0])
        records.append((restarted, tuple(a[at] for a in whole)))
    path = tmp_path_factory.mktemp('restart') / 'fatigue_state.json'
    return records, resumed_damage([r for r, _ in records], path), \
        resumed_damage([u for _, u in records], path.with_name('uninterrupted.json'))


def test_the_first_outputs_after_a_restart_stay_within_the_lost_dynamic_range(campaign):
    """A record starts in static equilibrium with the drives in the motion commanded; what
    it lacks is the uninterrupted run's dynamic response at that moment. The two runs then
    see the same loads, so they differ by a free vibration no larger than that response, at
    most its peak-to-peak range over a whole period of every mode (WINDOW_S), in either
    bending plane."""
    records, _, _ = campaign
    for (stamps, sx, sz), (_, ux, uz) in records[1:]:
        window = stamps - stamps[0] < WINDOW_S * 1e9
        for name, got, uninterrupted in (('sigma_x', sx, ux), ('sigma_z', sz, uz)):
            error = np.abs(got[window] - uninterrupted[window]).max()
            bound = np.ptp(uninterrupted[window])
            assert error <= bound, (name, (stamps[0] - SPEC.start_ns) * 1e-9, error, bound)


def test_restarts_add_no_more_damage_than_the_lost_dynamic_state_can(campaign):
    """Damage of the restarted run against the uninterrupted run's over the same samples
    (those lost while down left out of both, the same save and load between records).

    Each restart leaves a free vibration of at most R, the first-output bound of the
    restart, the uninterrupted peak-to-peak range in its first window (hot spot: x and z
    ranges added). It adds cycles of at most R decaying at the least damped mode's ratio
    zeta (the first torsion mode, eta omega / 2 = 0.0107): at most
    n = 1 / (1 - exp(-2 pi zeta m)) cycles' worth of R on a slope m (m = 5 below the knee,
    where R lies), and it can raise the range of the cycles it overlaps by R; as
    (S + R)^m <= 2^(m-1) (S^m + R^m), the restarted damage is at most
    2^(m-1) (D_uninterrupted + sum over restarts of n d(R))."""
    records, restarted, uninterrupted = campaign
    m = 5.0
    zeta = PARAMS.damping.kelvin_voigt_eta_s * 2.41 / 2
    cycles = 1.0 / (1.0 - math.exp(-2 * math.pi * zeta * m))
    transient = 0.0
    for (stamps, _, _), (_, ux, uz) in records[1:]:
        window = stamps - stamps[0] < WINDOW_S * 1e9
        r = np.ptp(ux[window]) + np.ptp(uz[window])
        transient += cycles * CURVE.damage(np.array([r]), np.array([1.0]))
    bound = 2 ** (m - 1) * (uninterrupted.governing_damage + transient)
    assert restarted.covered_s == pytest.approx(uninterrupted.covered_s, abs=1e-9)
    assert restarted.governing_damage <= bound, (restarted.governing_damage, bound,
                                                 uninterrupted.governing_damage)


@pytest.mark.parametrize('rate, acceleration, limit', [
    (0.15, 1.13, 0.1745),  # slew at 16 m: near its peak rate in the trial
    (-0.03, 1.7, 0.0384),  # a luff
    (0.9, 0.5, 1.0)])      # the telescope
def test_the_tracking_state_is_the_drive_law_s_own(rate, acceleration, limit):
    """joints.tracking_state against the drive law itself (drive_step, a 1 Hz servo, 2.5 ms
    steps): a drive run from rest after 20 Hz commands moving at ``rate`` is, 30 to 32 s on
    (the telescope's braking-limited lag settles with a time constant of 3.5 s) and at every
    phase of the interval, within 1 % of a command step of its position and of its
    speed (the settled motion, reached from another start)."""
    dt, interval_s, w = 0.0025, 0.05, 2.0 * math.pi
    steps = int(round(interval_s / dt))
    position = velocity = 0.0
    for k in range(int(32.0 / dt)):
        target = rate * dt * (k // steps) * steps
        if 30.0 < k * dt < 32.0 and k % 7 == 0:
            expected, speed = tracking_state(target, rate, interval_s, (k % steps) * dt, limit,
                                             acceleration, w, dt)
            assert abs(position - expected) <= 0.01 * abs(rate) * interval_s
            assert abs(velocity - speed) <= 0.01 * abs(rate)
        position, velocity, _ = drive_step(position, velocity, target, limit, acceleration, w,
                                           dt)


def test_a_gap_mid_slew_restarts_in_the_motion_its_last_commands_describe(trial_rows):
    """Deck motion missing from 36 to 42 s (longer than max_gap_s) while the gangway slews
    and joint commands go on: the record after the gap is that of a new stream given the
    last two commands before its first sample (the same rule, from the commands the stream
    kept), and within the lost dynamic range of the uninterrupted run."""
    kinds, stamps, values = trial_rows
    t = (stamps - SPEC.start_ns) * 1e-9
    keep = (kinds != kernel.DECK) | (t < 36.0) | (t >= 42.0)
    stream = GangwayStream(PARAMS, CONFIG, POSE)
    result = stream.push(kinds[keep], stamps[keep], values[keep])
    after = (result.stamp_ns - SPEC.start_ns) * 1e-9 >= 42.0
    assert stream.records == 2 and result.record_start[np.flatnonzero(after)[0]]
    first = result.stamp_ns[after][0]
    commands = np.flatnonzero((kinds == kernel.JOINTS) & (stamps <= first))[-2:]
    rest = np.flatnonzero(stamps >= first)
    fresh = GangwayStream(PARAMS, CONFIG, POSE)
    wind = np.flatnonzero((kinds == kernel.WIND) & (stamps <= first))[-1:]
    order = np.concatenate([commands, wind, rest])
    alone = fresh.push(kinds[order], stamps[order], values[order])
    np.testing.assert_array_equal(alone.stamp_ns, result.stamp_ns[after])
    np.testing.assert_array_equal(alone.outputs, result.outputs[after])
    whole = run(trial_rows, 0.0, END_S)
    at = np.searchsorted(whole[0], alone.stamp_ns)
    window = alone.stamp_ns - first < WINDOW_S * 1e9
    for column, uninterrupted in ((3, whole[1][at]), (6, whole[2][at])):
        error = np.abs(alone.outputs[window, column] - uninterrupted[window]).max()
        assert error <= np.ptp(uninterrupted[window]), (column, error)
