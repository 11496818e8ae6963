"""What an IMU at the boom tip reads of the gangway's motion (frame ``g25_tip``).

The tip rides on the deck (a moving, rotating frame whose hinge's specific force and angular
velocity the deck IMU gives), is placed by the joints (luff about the slewed x axis, slew
about the deck's z) and deflects elastically (tip deflection x, z and twist, as the simulator
reports them). With p the tip's position relative to the hinge in deck components and
derivatives taken in the deck frame, its specific force is that of the hinge plus the
relative acceleration in a rotating frame (Goldstein, *Classical Mechanics*, eq. 4.106):

    f_tip = f_hinge + dω/dt × p + ω × (ω × p) + 2 ω × dp/dt + d²p/dt²

(gravity is the same at both points, so it cancels from the difference of specific forces),
and its angular velocity is the deck's plus the joint rates plus the twist rate about the
boom. Both are given in the tip frame: the boom axes of :func:`g25_dynamics.kernel.boom_axes`.
The rotation of the tip section by bending (its slopes) is not part of the simulator's
outputs and is left out of the x and z angular rates.
"""
import numpy as np

from g25_dynamics.kernel import boom_axes


def boom_axes_series(luff_rad, slew_rad):
    """Boom axes x_b, y_b, z_b in ``deck`` (n, 3, 3) at each luff and slew angle (rad)."""
    return np.array([boom_axes(float(a), float(b)) for a, b in zip(luff_rad, slew_rad)])


def tip_imu_reading(stamp_s, deck_specific_force, deck_angular_velocity, luff_rad, slew_rad,
                    length_m, tip_deflection_m, tip_twist_rad):
    """Specific force (n, 3; m/s^2, gravity included) and angular velocity (n, 3; rad/s) an
    IMU at the boom tip reads, in ``g25_tip``.

    Parameters
    ----------
    stamp_s : (n,) sample times (s), increasing.
    deck_specific_force, deck_angular_velocity : (n, 3) the deck IMU at the hinge, in
        ``deck`` (m/s^2, rad/s).
    luff_rad, slew_rad, length_m : (n,) the gangway's pose.
    tip_deflection_m : (n, 2) elastic tip deflection x (lateral) and z (normal to the boom).
    tip_twist_rad : (n,) elastic twist of the tip about the boom axis.

    Derivatives are taken by second-order differences on the sample times (``np.gradient``).
    """
    t = np.asarray(stamp_s, dtype=float)
    axes = boom_axes_series(luff_rad, slew_rad)
    u = np.asarray(tip_deflection_m, dtype=float)
    p = (np.asarray(length_m, dtype=float)[:, None] * axes[:, 1]
         + u[:, 0:1] * axes[:, 0] + u[:, 1:2] * axes[:, 2])
    dp = np.gradient(p, t, axis=0)
    ddp = np.gradient(dp, t, axis=0)
    w = np.asarray(deck_angular_velocity, dtype=float)
    dw = np.gradient(w, t, axis=0)
    force = (np.asarray(deck_specific_force, dtype=float) + np.cross(dw, p)
             + np.cross(w, np.cross(w, p)) + 2 * np.cross(w, dp) + ddp)
    z_deck = np.array([0.0, 0.0, 1.0])
    rate = (w + np.gradient(np.asarray(slew_rad, dtype=float), t)[:, None] * z_deck
            + np.gradient(np.asarray(luff_rad, dtype=float), t)[:, None] * axes[:, 0]
            + np.gradient(np.asarray(tip_twist_rad, dtype=float), t)[:, None] * axes[:, 1])
    return np.einsum('nij,nj->ni', axes, force), np.einsum('nij,nj->ni', axes, rate)
