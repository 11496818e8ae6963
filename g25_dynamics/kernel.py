"""Compiled stepping loop of the :class:`~g25_dynamics.simulator.Simulator`.

One call advances both planes through a run of samples: per internal step the joint drives
move (:func:`g25_dynamics.joints.drive_step`), the modal basis follows the telescope length
over the precomputed grid (state projected, :mod:`g25_dynamics.reduction`), the deck reading
is interpolated between samples, the loads are formed in the boom axes and the Newmark
transition z ← A z + B s of the current configuration is applied. A configuration (length,
telescope speed, wind damping) met for the first time has no transition yet: the loop then
returns early with its key, the simulator computes it and calls again to resume.

Array layouts (all float64 unless said):

* ``scalars``: time, previous deck time, deck time, tip force, luff effort, slew effort;
* ``flags`` (int64): grid index, luff torque-driven, slew torque-driven, dead weight,
  first deck sample still to come;
* ``drives`` (6, 3): position, velocity, acceleration, target, rate, max acceleration of
  luff, slew, telescope (max acceleration of luff and slew is refreshed from ``inertia``);
* ``deck`` (6, 3): previous and current specific force, angular velocity, filtered angular
  acceleration, gravity reading, wind velocity;
* per plane, tables indexed by grid index: ``out`` (G, m, n), ``res`` (G, m, k), transfers
  ``up``/``down`` (G-1, n, n); transitions ``A`` (C, 3N, 3N), ``B`` (C, 3N, K) in slots
  found through ``slot`` (G, speed levels, wind levels).
"""
import math

import numba
import numpy as np

from g25_dynamics.joints import drive_step

OK, NEEDS_VERTICAL, NEEDS_HORIZONTAL = 0, 1, 2
ADVANCE, DECK, JOINTS, WIND = 0, 1, 2, 3
"""Kinds of input rows: a time to advance to, a deck sample, joint targets/efforts, wind."""
ROW = 9
"""Values per input row: deck f (3), ω (3), gravity reading (3); joints targets (3), luff and
slew efforts (2), NaN where not given; wind velocity (3)."""
OUTPUTS = 9
"""Per sample: tip x, tip z, tip twist, stress x at 3 sections, stress z at 3 sections."""


@numba.njit(cache=True)
def boom_axes(luff, slew):
    """Unit vectors x_b, y_b, z_b of the luffed, slewed boom in frame ``deck`` (3, 3)."""
    cs, ss, cl, sl = math.cos(slew), math.sin(slew), math.cos(luff), math.sin(luff)
    axes = np.empty((3, 3))
    axes[0, 0], axes[0, 1], axes[0, 2] = cs, ss, 0.0
    axes[1, 0], axes[1, 1], axes[1, 2] = -cl * ss, cl * cs, sl
    axes[2, 0], axes[2, 1], axes[2, 2] = sl * ss, -sl * cs, cl
    return axes


@numba.njit(cache=True)
def _dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@numba.njit(cache=True)
def _project(z, n_all, offset, P):
    """Apply a modal transfer P to displacement, velocity and acceleration of a plane state."""
    out = z.copy()
    n = P.shape[0]
    for block in range(3):
        base = block * n_all + offset
        out[base:base + n] = P @ z[base:base + n]
    return out


@numba.njit(cache=True)
def _plane_outputs(z, n_all, torque, sign, out, res, loads):
    """Reported quantities of a plane: c Φ q plus the static correction of the loads."""
    k = res.shape[1]
    eff = loads[:k].copy()
    offset = 0
    if torque:
        eff[1] += sign * z[2 * n_all]  # the rigid acceleration loads the truncated modes
        offset = 1
    return out @ z[offset:offset + out.shape[1]] + res @ eff


@numba.njit(cache=True)
def dead_weight_outputs(table, length, grid_origin, grid_spacing, gravity_normal):
    """Static dead-weight response at ``length`` (m), linear between grid lengths.

    ``table`` (G, m) is the static output per unit base acceleration at each grid length;
    ``gravity_normal`` (m/s^2) the component of the gravity reading normal to the boom.
    Gravity is slow beside the gangway's modes, so its response is the static one at the
    exact length: it follows the telescope without the grid's steps.
    """
    last = table.shape[0] - 1
    if last == 0:
        return -gravity_normal * table[0]
    u = min(max((length - grid_origin) / grid_spacing, 0.0), float(last))
    i = min(int(math.floor(u)), last - 1)
    w = u - i
    return -gravity_normal * ((1.0 - w) * table[i] + w * table[i + 1])


@numba.njit(cache=True)
def advance_samples(stamps, kinds, rows, dt, cutoff_hz, speed_res,
                    wind_res, drag_factor, grid_origin, grid_spacing, scalars, flags, drives,
                    deck, inertia, torques, z_v, z_h, out_v, res_v, up_v, down_v, dw_v, out_h,
                    res_h, up_h, down_h, dw_h, node_velocity, node_wind, quadratic_drag, slot_v,
                    slot_h, A_v, B_v, A_h, B_h, outputs, last, start, resumed):
    """Apply input rows ``start:`` in order; returns (status, row, speed level, wind level, index).

    Row i is of kind ``kinds[i]`` with values ``rows[i]`` (see :data:`ROW`): joint targets,
    efforts and wind apply from the time reached; a deck sample or an ADVANCE row advances to
    ``stamps[i]``. ``outputs[i]`` receives the response after each row; ``last`` holds the
    latest response. ``drag_factor`` is
    ½ ρ C_D L_eff; ``torques`` (2,) the luff and slew drive torques (N*m) that set their
    accelerations through ``inertia`` (2, G). The dynamics see the deck reading less gravity;
    with dead weight on, its static response (``dw_v``, ``dw_h``: :func:`dead_weight_outputs`)
    is added to the outputs. With ``quadratic_drag`` the wind load is
    ½ ρ C_D L_eff (V - v̇)|V - v̇| per node (``node_velocity``, ``node_wind``: see
    :class:`~g25_dynamics.reduction.ReducedPlane`): its steady part V|V| is the wind load, the
    rest enters as modal forces after the other horizontal loads, and the linear aerodynamic
    damping is off. On a NEEDS_*
    status the loop stopped before a
    step whose transition is missing (at that sample, grid index and levels); call again
    with ``start`` = that sample and ``resumed`` = True.
    """
    n_v_all = z_v.size // 3
    n_h_all = z_h.size // 3
    torque_v, torque_h = flags[1] == 1, flags[2] == 1
    loads_v = np.zeros(B_v.shape[2])
    loads_h = np.zeros(B_h.shape[2])
    speed_mid = (slot_v.shape[1] - 1) // 2
    speed_top = speed_mid
    wind_top = slot_h.shape[2] - 1
    last_index = up_v.shape[0]
    for i in range(start, stamps.size):
        stamp = stamps[i]
        kind = kinds[i]
        if kind == JOINTS:
            for j in range(3):
                torque_driven = (j == 0 and torque_v) or (j == 1 and torque_h)
                if not np.isnan(rows[i, j]) and not torque_driven:
                    drives[3, j] = rows[i, j]
            for j in range(2):
                if not np.isnan(rows[i, 3 + j]):
                    scalars[4 + j] = rows[i, 3 + j]
            outputs[i] = last
            continue
        if kind == WIND:
            deck[5] = rows[i, :3]
            outputs[i] = last
            continue
        if kind == DECK and not (resumed and i == start):
            previous = scalars[0] if flags[4] == 1 else scalars[2]
            interval = stamp - previous
            if flags[4] == 0 and interval > 0:
                gain = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * interval)
                for c in range(3):
                    deck[3, c] += gain * ((rows[i, 3 + c] - deck[2, c]) / interval - deck[3, c])
            deck[0] = deck[1]
            deck[1] = rows[i, 0:3]
            deck[2] = rows[i, 3:6]
            deck[4] = rows[i, 6:9]
            scalars[1], scalars[2] = previous, stamp
            flags[4] = 0
        steps = int(math.floor((stamp - scalars[0]) / dt + 1e-9))
        for _ in range(steps):
            # Drives (kinematic ones: a torque-driven angle is a state of its plane).
            moved = drives[:3].copy()
            for j in range(3):
                if not ((j == 0 and torque_v) or (j == 1 and torque_h)):
                    moved[0, j], moved[1, j], moved[2, j] = drive_step(
                        drives[0, j], drives[1, j], drives[3, j], drives[4, j], drives[5, j], dt)
            index = min(max(int(round((moved[0, 2] - grid_origin) / grid_spacing)), 0),
                        last_index)
            speed_level = min(max(int(round(moved[1, 2] / speed_res)), -speed_top), speed_top)
            axes = boom_axes(moved[0, 0], moved[0, 1])
            normal = _dot3(deck[5], axes[0])
            wind_level = 0 if quadratic_drag else min(int(round(abs(normal) / wind_res)),
                                                      wind_top)
            slot_vertical = slot_v[index, speed_level + speed_mid, 0]
            slot_horizontal = slot_h[index, speed_level + speed_mid, wind_level]
            if slot_vertical < 0:
                return NEEDS_VERTICAL, i, speed_level, 0, index
            if slot_horizontal < 0:
                return NEEDS_HORIZONTAL, i, speed_level, wind_level, index
            drives[:3] = moved
            while flags[0] != index:
                g = flags[0]
                up = index > g
                z_v[:] = _project(z_v, n_v_all, 1 if torque_v else 0,
                                  up_v[g] if up else down_v[g - 1])
                z_h[:] = _project(z_h, n_h_all, 1 if torque_h else 0,
                                  up_h[g] if up else down_h[g - 1])
                flags[0] = g + 1 if up else g - 1
            drives[5, 0] = torques[0] / inertia[0, index]
            drives[5, 1] = torques[1] / inertia[1, index]
            # Loads at the end of the step: deck reading interpolated between samples.
            t_next = scalars[0] + dt
            span = scalars[2] - scalars[1]
            frac = 1.0 if span <= 0 else min(1.0, max(0.0, (t_next - scalars[1]) / span))
            f = deck[0] + frac * (deck[1] - deck[0]) - deck[4]
            pitch = _dot3(deck[3], axes[0]) + (0.0 if torque_v else drives[2, 0])
            yaw = _dot3(deck[3], axes[2]) + (0.0 if torque_h else
                                             drives[2, 1] * math.cos(drives[0, 0]))
            loads_v[0] = -_dot3(f, axes[2])
            loads_v[1] = -pitch
            loads_v[2] = scalars[3]
            loads_h[0] = -_dot3(f, axes[0])
            loads_h[1] = yaw
            loads_h[2] = drag_factor * normal * abs(normal)
            if quadratic_drag:
                # The steady drag keeps its exact static response (load 2); what the
                # structure's own velocity changes in it enters as modal forces.
                n_h = node_wind.shape[1]
                first = n_h_all + (1 if torque_h else 0)
                relative = normal - node_velocity[flags[0]] @ z_h[first:first + n_h]
                loads_h[loads_h.size - n_h:] = node_wind[flags[0]] @ (
                    drag_factor * (relative * np.abs(relative) - normal * abs(normal)))
            if torque_v:
                loads_v[3] = scalars[4]
            if torque_h:
                loads_h[4] = scalars[5]
            z_v[:] = A_v[slot_vertical] @ z_v + B_v[slot_vertical] @ loads_v
            z_h[:] = A_h[slot_horizontal] @ z_h + B_h[slot_horizontal] @ loads_h
            if torque_v:
                drives[0, 0] = drives[3, 0] = z_v[0]
                drives[1, 0], drives[2, 0] = z_v[n_v_all], z_v[2 * n_v_all]
            if torque_h:
                drives[0, 1] = drives[3, 1] = z_h[0]
                drives[1, 1], drives[2, 1] = z_h[n_h_all], z_h[2 * n_h_all]
            scalars[0] = t_next
        if steps > 0:
            g = flags[0]
            v = _plane_outputs(z_v, n_v_all, torque_v, -1.0, out_v[g], res_v[g], loads_v)
            h = _plane_outputs(z_h, n_h_all, torque_h, 1.0, out_h[g], res_h[g], loads_h)
            if flags[3] == 1:
                axes = boom_axes(drives[0, 0], drives[0, 1])
                v += dead_weight_outputs(dw_v, drives[0, 2], grid_origin, grid_spacing,
                                         _dot3(deck[4], axes[2]))
                h += dead_weight_outputs(dw_h, drives[0, 2], grid_origin, grid_spacing,
                                         _dot3(deck[4], axes[0]))
            last[0], last[1], last[2] = h[0], v[0], h[1]
            for c in range(3):
                last[3 + c] = h[2 + c]
                last[6 + c] = v[1 + c]
        outputs[i] = last
        resumed = False
    return OK, stamps.size, 0, 0, flags[0]
