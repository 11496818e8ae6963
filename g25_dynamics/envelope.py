"""The model's envelope: inputs and outputs that are valid numbers but outside what the model
describes (a hand-held IMU, a sensor fault, a structure past yield). They are applied (the
stream rule refuses only what is no physical reading) and counted, so that the node and
``g25 replay`` can warn with counts while the run goes on.
"""
from collections import namedtuple
import math

import numba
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
    deck_rows = np.ascontiguousarray(np.atleast_2d(deck_rows), dtype=float)
    flags = np.zeros((deck_rows.shape[0], 2), dtype=bool)
    _inputs_outside(deck_rows, float(gravity_m_s2), float(limits.specific_force_deviation_m_s2),
                    float(limits.angular_velocity_rad_s), flags)
    return flags


@numba.njit(cache=True)
def _inputs_outside(rows, gravity, deviation, angular_velocity, flags):
    """:func:`inputs_outside` into ``flags`` (a loop: the node checks one row per message)."""
    for i in range(rows.shape[0]):
        force = math.sqrt(rows[i, 0]**2 + rows[i, 1]**2 + rows[i, 2]**2)
        flags[i, 0] = abs(force - gravity) > deviation
        if int(rows[i, kernel.DECK_GIVEN]) & kernel.OMEGA_GIVEN:
            flags[i, 1] = math.sqrt(rows[i, 3]**2 + rows[i, 4]**2 + rows[i, 5]**2) \
                > angular_velocity


def outputs_outside(outputs, length_m, limits=DEFAULT_LIMITS):
    """(n, 2) bools: outputs (n, 9) outside the envelope, per check of :data:`OUTPUT_CHECKS`;
    ``length_m`` the gangway length (m)."""
    outputs = np.ascontiguousarray(np.atleast_2d(outputs), dtype=float)
    flags = np.zeros((outputs.shape[0], 2), dtype=bool)
    _outputs_outside(outputs, np.ascontiguousarray(np.broadcast_to(
        np.asarray(length_m, dtype=float), outputs.shape[:1])), float(limits.yield_stress_pa),
        float(limits.tip_deflection_fraction), flags)
    return flags


@numba.njit(cache=True)
def _outputs_outside(outputs, length_m, yield_stress, tip_fraction, flags):
    """:func:`outputs_outside` into ``flags`` (a loop: the node checks one row per output)."""
    for i in range(outputs.shape[0]):
        flags[i, 0] = abs(outputs[i, 3]) + abs(outputs[i, 6]) > yield_stress
        flags[i, 1] = math.hypot(outputs[i, 0], outputs[i, 1]) > tip_fraction * length_m[i]
