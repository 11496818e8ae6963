"""The model's envelope: inputs and outputs that are valid numbers but outside what the model
describes (a hand-held IMU, a sensor fault, a structure past yield). They are applied (the
stream rule refuses only what is no physical reading) and counted, so that the node and
``g25 replay`` can warn with counts while the run goes on.
"""
from collections import namedtuple

import numpy as np

from g25_dynamics import kernel

EnvelopeLimits = namedtuple('EnvelopeLimits', ['specific_force_deviation_m_s2',
                                               'angular_velocity_rad_s', 'yield_stress_pa',
                                               'tip_deflection_fraction'])
"""Limits of :func:`outside`: |specific force| farther than this from g (m/s^2), |angular
velocity| above this (rad/s; a vessel deck rolls and pitches well below 0.5 rad/s), base hot
spot stress |sigma_x| + |sigma_z| above the yield stress (Pa), tip deflection above this
fraction of the gangway length."""

DEFAULT_LIMITS = EnvelopeLimits(specific_force_deviation_m_s2=4.9, angular_velocity_rad_s=0.5,
                                yield_stress_pa=355e6, tip_deflection_fraction=0.05)
"""Half of g; 0.5 rad/s; S355 steel; 5 % of the length."""

INPUT_CHECKS = ('specific force', 'angular velocity')
OUTPUT_CHECKS = ('base stress above yield', 'tip deflection')
"""What each column of :func:`inputs_outside` and :func:`outputs_outside` counts."""


def inputs_outside(deck_rows, gravity_m_s2, limits=DEFAULT_LIMITS):
    """(n, 2) bools: deck samples (rows as ``kernel.ROW``) outside the envelope, per check of
    :data:`INPUT_CHECKS`."""
    deck_rows = np.atleast_2d(deck_rows)
    force = np.linalg.norm(deck_rows[:, 0:3], axis=1)
    given = deck_rows[:, kernel.DECK_GIVEN].astype(int) & kernel.OMEGA_GIVEN > 0
    omega = np.where(given, np.linalg.norm(deck_rows[:, 3:6], axis=1), 0.0)
    return np.column_stack([np.abs(force - gravity_m_s2) > limits.specific_force_deviation_m_s2,
                            omega > limits.angular_velocity_rad_s])


def outputs_outside(outputs, length_m, limits=DEFAULT_LIMITS):
    """(n, 2) bools: outputs (n, 9) outside the envelope, per check of :data:`OUTPUT_CHECKS`;
    ``length_m`` the gangway length (m)."""
    outputs = np.atleast_2d(outputs)
    stress = np.abs(outputs[:, 3]) + np.abs(outputs[:, 6])
    tip = np.hypot(outputs[:, 0], outputs[:, 1])
    return np.column_stack([stress > limits.yield_stress_pa,
                            tip > limits.tip_deflection_fraction * np.asarray(length_m)])
