"""The measured response of a gangway of known parameters (the truth), as a sea trial's
sensors record it: for testing the calibrated twin, whose model keeps its own parameters.

The truth's response is that of the trial's inputs replayed through the stream rule and the
Simulator with the truth's parameters (:func:`g25_io.replay.simulate`, as the monitor would
simulate that gangway), sampled at the deck samples' stamps. Strain gauges at the boom foot
read its base stress as nominal strain sigma / E of the truth's steel; an IMU at the tip
reads its motion (:func:`g25_dynamics.sensors.tip_imu_reading`, the pose taken from the joint
commands). Each sensor adds white noise and a slow drift (a random walk: temperature, creep,
gyro and accelerometer bias).
"""
from dataclasses import dataclass
import tempfile
from pathlib import Path

import numpy as np
import scipy.signal

from g25_dynamics import sensors
from g25_dynamics.joints import JOINT_NAMES
from g25_io import bags, contract, replay, seatrial
from g25_io.cdr import IMU_DOUBLES, encode_stamped


@dataclass(frozen=True)
class SensorErrors:
    """A sensor's errors in its own unit: ``noise`` the rms of each sample's white noise,
    ``drift_per_sqrt_s`` the rms growth of its random-walk drift per sqrt(s)."""

    noise: float
    drift_per_sqrt_s: float

    def read(self, stamp_ns, true_values, rng):
        """``true_values`` (n, k) at ``stamp_ns`` as the sensor reads them."""
        true_values = np.asarray(true_values, dtype=float)
        dt = np.diff(np.asarray(stamp_ns), prepend=stamp_ns[0]) * 1e-9
        drift = np.cumsum(self.drift_per_sqrt_s * np.sqrt(dt)[:, None]
                          * rng.standard_normal(true_values.shape), axis=0)
        return true_values + drift + self.noise * rng.standard_normal(true_values.shape)


STRAIN_GAUGES = SensorErrors(noise=2e-6, drift_per_sqrt_s=2e-8)
"""A good foil-gauge bridge: 2e-6 rms strain per sample (dimensionless)."""
TIP_ACCELEROMETER = SensorErrors(noise=5e-3, drift_per_sqrt_s=1e-4)
"""A MEMS accelerometer at 100 Hz (about 0.5 mg rms; m/s^2)."""
TIP_GYROSCOPE = SensorErrors(noise=3e-4, drift_per_sqrt_s=2e-6)
"""A MEMS gyroscope at 100 Hz (about 0.017 deg/s rms; rad/s)."""


MOTION_BANDWIDTH_HZ = 2.0
"""Above this the deck's rotation and the joints' motion are taken as sensor noise, not
motion (a vessel's motion and the drives lie well below it)."""


ELASTIC_BANDWIDTH_HZ = 10.0
"""The tip's elastic motion enters the IMU differentiated, low-passed here first: the
simulator's quasi-static correction of the truncated modes follows the deck accelerometer's
noise sample by sample, which twice differentiated would swamp the modes (identified below
8 Hz)."""


def low_passed(t, values, bandwidth_hz=MOTION_BANDWIDTH_HZ):
    """``values`` (n, k) at times ``t`` (s) low-passed at ``bandwidth_hz`` (zero phase,
    2nd-order Butterworth) on a uniform grid of the median interval, then read back at ``t``:
    the deck's rotation and the pose enter the tip's motion differentiated, and neither the
    deck gyro's noise nor the command staircase is motion."""
    step = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1] + step, step)
    sos = scipy.signal.butter(2, bandwidth_hz, fs=1 / step, output='sos')
    smooth = scipy.signal.sosfiltfilt(sos, np.column_stack(
        [np.interp(grid, t, v) for v in np.transpose(values)]), axis=0)
    return np.column_stack([np.interp(t, grid, v) for v in smooth.T])


def truth_response(bag, truth, config, initial_joints, seed=0):
    """What the sensors of the gangway ``truth`` (parameters) would have recorded during the
    trial in ``bag``: (stamps ns, base strain (n, 3), tip specific force (n, 3), tip angular
    velocity (n, 3)), the strain's y and nothing else zero."""
    _, parts, stamps, outputs, deck_rows, records = replay.simulate(
        [bag], truth, config, initial_joints, progress=False)
    if records != 1:
        raise ValueError(f'{bag}: {records} records (gaps in deck/imu); a truth is made of one')
    # Each output is the state at the last simulator step before its stamp (the record's
    # clock starts at its first deck sample): the tip moved at those times. Two stamps
    # within one step read the same state.
    dt = config.time_step_s
    t, first, same = np.unique(np.floor((stamps - stamps[0]) * 1e-9 / dt + 1e-9) * dt,
                               return_index=True, return_inverse=True)
    rng = np.random.default_rng(seed)
    stress = np.column_stack([outputs[:, 3], np.zeros(stamps.size), outputs[:, 6]])
    strain = STRAIN_GAUGES.read(stamps, stress / truth.material.youngs_modulus_pa, rng)
    strain[:, 1] = 0.0  # y: no gauge (the contract's y = 0)
    joints = parts[0].joints
    pose = [np.interp(stamps[first], joints.stamp_ns[given], joints.position[given, k])
            for k in range(3) for given in [np.isfinite(joints.position[:, k])]]
    deck = deck_rows[first]
    elastic = low_passed(t, outputs[first, 0:3], ELASTIC_BANDWIDTH_HZ)
    force, rate = sensors.tip_imu_reading(
        t, deck[:, 0:3], low_passed(t, deck[:, 3:6]), *low_passed(t, np.transpose(pose)).T,
        elastic[:, 0:2], elastic[:, 2])
    force, rate = force[same], rate[same]
    return (stamps, strain, TIP_ACCELEROMETER.read(stamps, force, rng),
            TIP_GYROSCOPE.read(stamps, rate, rng))


def write_truth_trial(path, spec, truth, config, storage='mcap', params=None):
    """:func:`seatrial.write_trial` with the measured response of the gangway ``truth`` on
    ``g25/measured/base_strain`` and ``g25/measured/tip_imu``; the inputs are the same trial
    as without it. Returns the trial dict with ``base_strain``: (stamps ns, strain (n, 3))
    and ``tip_imu``: (stamps ns, specific force (n, 3), angular velocity (n, 3))."""
    trial = seatrial.sample_trial(spec, params)
    topics = seatrial.serialize_trial(trial, spec)
    with tempfile.TemporaryDirectory() as tmp:
        inputs_only = Path(tmp) / 'inputs'
        bags.write_bag(inputs_only, topics, 'mcap')
        start = {name: float(v) for name, v in zip(JOINT_NAMES, trial['position'][0])}
        stamps, strain, force, rate = truth_response(inputs_only, truth, config, start,
                                                     spec.seed)
    for topic, values, frame in (
            (contract.MEASURED_BASE_STRAIN, strain, contract.BASE_FRAME),
            (contract.MEASURED_TIP_IMU, imu_values(force, rate), contract.TIP_FRAME)):
        topics.append(('/' + topic.name, topic.type, topic.qos, stamps,
                       encode_stamped(stamps, values, frame)))
    bags.write_bag(path, topics, storage)
    trial['base_strain'] = (stamps, strain)
    trial['tip_imu'] = (stamps, force, rate)
    return trial


def imu_values(specific_force, angular_velocity):
    """The float64 fields of sensor_msgs/Imu (n, 37) of readings without orientation (its
    covariance -1), the sensors' white-noise variances on the diagonals."""
    n = specific_force.shape[0]
    values = np.zeros((n, IMU_DOUBLES))
    values[:, 4] = -1.0
    values[:, 13:16], values[:, 25:28] = angular_velocity, specific_force
    for start, errors in ((16, TIP_GYROSCOPE), (28, TIP_ACCELEROMETER)):
        values[:, start:start + 9:4] = errors.noise ** 2
    return values
