"""The measured response of a gangway of known parameters (the truth), as a sea trial's
sensors record it: for testing the calibrated twin, whose model keeps its own parameters.

The truth's base stress is that of the trial's inputs replayed through the stream rule and
the Simulator with the truth's parameters (:func:`g25_io.replay.simulate`, as the monitor
would simulate that gangway); strain gauges at the boom foot read it as nominal strain
sigma / E of the truth's steel, with white gauge noise and a slow drift (a random walk:
temperature, creep), sampled at the deck samples' stamps.
"""
from dataclasses import dataclass
import tempfile
from pathlib import Path

import numpy as np

from g25_dynamics.joints import JOINT_NAMES
from g25_io import bags, contract, replay, seatrial
from g25_io.cdr import encode_stamped


@dataclass(frozen=True)
class StrainGauges:
    """The gauges' errors: ``noise`` rms strain of each sample (dimensionless; 2e-6 is a good
    foil-gauge bridge), ``drift_per_sqrt_s`` the random walk's rms growth per sqrt(s)."""

    noise: float = 2e-6
    drift_per_sqrt_s: float = 2e-8


def gauge_reading(stamp_ns, stress_pa, youngs_modulus_pa, gauges, rng):
    """Strain (n, 3) the gauges read of the nominal stress (n, 3) (Pa) at ``stamp_ns``."""
    strain = np.asarray(stress_pa, dtype=float) / youngs_modulus_pa
    dt = np.diff(np.asarray(stamp_ns), prepend=stamp_ns[0]) * 1e-9
    drift = np.cumsum(gauges.drift_per_sqrt_s * np.sqrt(dt)[:, None]
                      * rng.standard_normal(strain.shape), axis=0)
    reading = strain + drift + gauges.noise * rng.standard_normal(strain.shape)
    reading[:, 1] = 0.0  # y: no gauge (the contract's y = 0)
    return reading


def truth_base_strain(bag, truth, config, initial_joints, gauges=StrainGauges(), seed=0):
    """(stamps ns, strain (n, 3)) the gauges of the gangway ``truth`` (parameters) would have
    recorded during the trial in ``bag``."""
    _, _, stamps, outputs, _, _ = replay.simulate([bag], truth, config, initial_joints,
                                                  progress=False)
    stress = np.column_stack([outputs[:, 3], np.zeros(stamps.size), outputs[:, 6]])
    return stamps, gauge_reading(stamps, stress, truth.material.youngs_modulus_pa, gauges,
                                 np.random.default_rng(seed))


def write_truth_trial(path, spec, truth, config, storage='mcap', params=None,
                      gauges=StrainGauges()):
    """:func:`seatrial.write_trial` with the measured base strain of the gangway ``truth``
    on ``g25/measured/base_strain``; the inputs are the same trial as without it. Returns the
    trial dict with ``base_strain``: (stamps ns, strain (n, 3))."""
    trial = seatrial.sample_trial(spec, params)
    topics = seatrial.serialize_trial(trial, spec)
    with tempfile.TemporaryDirectory() as tmp:
        inputs_only = Path(tmp) / 'inputs'
        bags.write_bag(inputs_only, topics, 'mcap')
        start = {name: float(v) for name, v in zip(JOINT_NAMES, trial['position'][0])}
        stamps, strain = truth_base_strain(inputs_only, truth, config, start, gauges,
                                           spec.seed)
    topic = contract.MEASURED_BASE_STRAIN
    topics.append(('/' + topic.name, topic.type, topic.qos, stamps,
                   encode_stamped(stamps, strain, contract.BASE_FRAME)))
    bags.write_bag(path, topics, storage)
    trial['base_strain'] = (stamps, strain)
    return trial
