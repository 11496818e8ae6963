"""The telescoping (axially moving) T-boom against independent truths (VALIDATION §2.4).

The T-boom's material runs out at U = dL/dt; its transverse acceleration is the material
derivative D²w/Dt² = w_tt + 2 U w_yt + U² w_yy + U̇ w_y. Checks:

* the element and assembled transport matrices are the Galerkin integrals of those terms
  (Gauss quadrature of exact polynomial fields) and a straight boom running out along itself
  feels no end forces, where the thesis's B.5/B.6 put ±ρA_T U² w' at the T-boom's ends;
* a Ritz model of the stepped boom with the limits moving (global polynomials, matrices
  integrated over the current domains) keeps the energy balance of the telescoping beam with
  the full form and breaks it with the thesis's;
* the real-time simulator follows a full FE model remeshed at the exact length every step;
* on torque drives, a free slewing boom keeps its angular momentum while it extends (the
  Coriolis moment) and a free luffing boom keeps its orientation in space as the deck pitches.
"""
from pathlib import Path

import numpy as np
from numpy.polynomial import legendre, polynomial
import pytest
import scipy.integrate

from g25_dynamics import beam, elements, reduction
from g25_io.params_file import load_params

CONFIG = Path(__file__).resolve().parent.parent / 'config'
PARAMS = load_params(CONFIG / 'g25.yaml')
GAUSS = np.polynomial.legendre.leggauss(8)


def gauss(lo, hi, points=GAUSS):
    x, w = points
    return lo + (hi - lo) * (x + 1) / 2, w * (hi - lo) / 2


# Thesis App. B.5 and B.6 as printed (B.6's row 2, column 4 symmetrized: -l_e^2, see
# elements.transport_curvature), per unit ρA U and ρA U².
def thesis_b5(le):
    return np.array([[0, 6 * le, 30, -6 * le], [-6 * le, 0, 6 * le, -le**2],
                     [-30, -6 * le, 0, 6 * le], [6 * le, le**2, -6 * le, 0]]) / 30.0


def thesis_b6(le):
    return -np.array([[36, 3 * le, -36, 3 * le], [3 * le, 4 * le**2, -3 * le, -le**2],
                      [-36, -3 * le, 36, -3 * le], [3 * le, -le**2, -3 * le, 4 * le**2]]) / (30 * le)


@pytest.mark.parametrize('le', [0.3, 1.7])
def test_element_transport_matrices_are_the_galerkin_integrals(le):
    s, w = gauss(0.0, le)
    d, d1, d2 = (f(le, s) for f in (elements.hermite_shape, elements.hermite_slope,
                                     elements.hermite_curvature))
    gradient = np.einsum('q,qi,qj->ij', w, d, d1)
    curvature = np.einsum('q,qi,qj->ij', w, d, d2)
    scale = np.abs(gradient).max()
    assert np.abs(elements.transport_gradient(1.0, le) - gradient).max() < 1e-14 * scale
    assert np.abs(elements.transport_curvature(1.0, le) - curvature).max() < 1e-14 * scale / le
    # The thesis's B.5 is the skew part of 2 ∫ d d'^T, the difference the end values.
    ends = np.diag([-1.0, 0.0, 1.0, 0.0])
    assert np.abs(2 * gradient - thesis_b5(le) - ends).max() < 1e-14
    # The thesis's B.6 is -∫ d' d'^T, the difference [d d'^T]_0^le.
    jump = np.zeros((4, 4))
    jump[2, 3], jump[0, 1] = 1.0, -1.0
    assert np.abs(curvature - thesis_b6(le) - jump).max() < 1e-13 / le
    y0 = 2.5
    assert np.allclose(elements.moment_gradient(1.0, y0, le), (w * (y0 + s)) @ d1, atol=1e-14)
    assert np.allclose(elements.moment_curvature(1.0, y0, le), (w * (y0 + s)) @ d2, atol=1e-13)


def cubic_field(model, coefficients):
    """Free-dof vector of the cubic w(y) = Σ c_k y^k (w(0) = 0) on the mesh nodes."""
    p = polynomial.Polynomial(coefficients)
    nodal = {'w': p(model.mesh.nodes), 'theta': p.deriv()(model.mesh.nodes)}
    q = np.zeros(model.size)
    for name, i, j in beam._NODAL_DOFS['vertical']:
        dofs = np.concatenate([model.element_dofs[:, i], model.element_dofs[-1:, j]])
        keep = dofs >= 0
        q[dofs[keep]] = nodal[name][keep]
    return p, q


@pytest.mark.parametrize('length', [16.0, 20.5, 25.0])
def test_assembled_transport_terms_are_the_galerkin_form_of_the_material_derivative(length):
    """∫_T ρA_T N (2 U w_yt + U² w_yy + U̇ w_y) dy by quadrature equals 2U G q̇ + (U² H + U̇ G) q
    for exact cubic fields w and w_t, over the T-boom from its root to the tip."""
    model, _ = beam.gangway_models(PARAMS, length)
    G, H, moment_g, moment_h = reduction.transport_matrices(model)
    p, q = cubic_field(model, [0.0, 0.01, -3e-4, 2e-6])
    pt, qt = cubic_field(model, [0.0, -0.02, 1e-4, 5e-6])
    U, Udot = 1.0, 0.5
    rho_t = PARAMS.t_boom.mass_per_length
    mesh = model.mesh
    galerkin, moment = np.zeros(model.size), 0.0
    for e in np.flatnonzero(mesh.segment >= 1):
        y0, le = mesh.nodes[e], mesh.element_lengths[e]
        s, w = gauss(0.0, le)
        y = y0 + s
        field = rho_t * (2 * U * pt.deriv()(y) + U**2 * p.deriv(2)(y) + Udot * p.deriv()(y))
        local = (w * field) @ elements.hermite_shape(le, s)
        dofs = model.element_dofs[e, :4]
        np.add.at(galerkin, dofs[dofs >= 0], local[dofs >= 0])
        moment += (w * y) @ field
    matrices = 2 * U * G @ qt + (U**2 * H + Udot * G) @ q
    assert np.abs(matrices - galerkin).max() < 1e-10 * np.abs(galerkin).max()
    rigid = 2 * U * moment_g @ qt + (U**2 * moment_h + Udot * moment_g) @ q
    assert abs(rigid - moment) < 1e-10 * abs(moment)


def thesis_transport(model, U):
    """The thesis's Coriolis and centrifugal matrices (B.5, B.6) on the T-boom's elements."""
    mesh = model.mesh
    rho_t = PARAMS.t_boom.mass_per_length
    moving = mesh.segment >= 1
    bend = slice(0, 4)
    C = reduction._assemble_block(model, [rho_t * m * U * thesis_b5(le) for m, le in
                                          zip(moving, mesh.element_lengths)], bend, bend)
    K = reduction._assemble_block(model, [rho_t * m * U**2 * thesis_b6(le) for m, le in
                                          zip(moving, mesh.element_lengths)], bend, bend)
    return C, K


def test_a_straight_boom_running_out_along_itself_feels_no_end_forces():
    """w = θ y, at rest in the base frame, with the T-boom's material sliding along it at U:
    every particle moves on a straight line at constant speed (D²w/Dt² = 0), so no transverse
    force acts. The full form gives none (to round-off); the thesis's gives -ρA_T U² θ at the
    tip and +ρA_T U² θ at the T-boom's root."""
    U, theta = 1.0, 0.01
    model, _ = beam.gangway_models(PARAMS, 20.5)
    _, q = cubic_field(model, [0.0, theta])
    G, H, moment_g, moment_h = reduction.transport_matrices(model)
    end_force = PARAMS.t_boom.mass_per_length * U**2 * theta
    full = 2 * U * G @ np.zeros(model.size) + U**2 * H @ q
    assert np.abs(full).max() < 1e-12 * end_force   # measured 0 to 3e-14
    assert abs(U**2 * moment_h @ q) < 1e-12 * end_force * 20.5
    _, K_thesis = thesis_transport(model, U)
    thesis = K_thesis @ q
    root = model.element_dofs[model.mesh.step_nodes[0], 0]
    assert thesis[model.tip] == pytest.approx(-end_force, rel=1e-10)
    assert thesis[root] == pytest.approx(end_force, rel=1e-10)
    others = np.delete(thesis, [model.tip, root])
    assert np.abs(others).max() < 1e-10 * end_force


class RitzBoom:
    """The stepped boom (vertical plane) in a global polynomial basis, limits moving.

    w(y, t) = Σ q_k p_k(y), p_k = (y/L_max) P_k(2 y/L_max - 1) (Legendre P_k), w(0) = 0 and
    the rotational spring k_r at the hinge. The main boom fills 0..L_M, the T-boom
    L - L_T..L with L = L_0 + s(t) moving at U = ṡ; every matrix is integrated (Gauss) over
    the current domains. Independent of the finite elements and the modal reduction.
    """

    def __init__(self, params, length_0, n=4, points=12):
        m, t = params.main_boom, params.t_boom
        E = params.material.youngs_modulus_pa
        self.rho_m, self.rho_t = m.mass_per_length, t.mass_per_length
        self.ei_m, self.ei_t = E * m.second_moment_vertical_m4, E * t.second_moment_vertical_m4
        self.l_m, self.l_t = m.length_m, t.length_m
        self.k_r = params.base.rotational_stiffness_n_m_rad
        self.length_0 = length_0
        span = params.extension.extended_length_m
        x = polynomial.Polynomial([-1.0, 2.0 / span])
        basis = [polynomial.Polynomial([0.0, 1.0 / span])
                 * legendre.Legendre.basis(k).convert(kind=polynomial.Polynomial)(x)
                 for k in range(n)]
        self.basis, self.span = basis, span
        # Power series in ξ = y / span of p_k and of its y-derivatives (columns k).
        unit = [polynomial.Polynomial([0.0, 1.0])
                * legendre.Legendre.basis(k).convert(kind=polynomial.Polynomial)(
                    polynomial.Polynomial([-1.0, 2.0])) for k in range(n)]
        self.coefficients = [np.array([np.pad(p.deriv(order).coef, (0, n + 1 - p.deriv(
            order).coef.size)) for p in unit]).T / span**order for order in range(3)]
        self.points = np.polynomial.legendre.leggauss(points)

    def values(self, y, order=0):
        """p_k^(order)(y), one row per point."""
        return polynomial.polyvander(np.asarray(y, float) / self.span, len(self.basis)) @ \
            self.coefficients[order]

    def _integrals(self, lo, hi):
        """(i, j) -> ∫ p^(i) p^(j)^T dy over lo..hi (m), from the moments of ξ."""
        m = np.arange(2 * len(self.basis) + 1)
        moments = self.span * ((hi / self.span) ** (m + 1) - (lo / self.span) ** (m + 1)) / (m + 1)
        hankel = moments[np.add.outer(m[:len(self.basis) + 1], m[:len(self.basis) + 1])]
        c = self.coefficients
        return lambda i, j: c[i].T @ hankel @ c[j]

    def matrices(self, s):
        """M, K, G = ∫_T ρA_T p p'^T, H = ∫_T ρA_T p p''^T, H_1 = ∫_T ρA_T p' p'^T at s."""
        a, b = self.length_0 + s - self.l_t, self.length_0 + s
        main, tee = self._integrals(0.0, self.l_m), self._integrals(a, b)
        slope = self.values(np.array([0.0]), 1)[0]
        M = self.rho_m * main(0, 0) + self.rho_t * tee(0, 0)
        K = self.ei_m * main(2, 2) + self.ei_t * tee(2, 2) + self.k_r * np.outer(slope, slope)
        return M, K, self.rho_t * tee(0, 1), self.rho_t * tee(0, 2), self.rho_t * tee(1, 1)

    def _sample(self, s):
        """Quadrature points of the three parts at s, their weights, ρA, ρA_T, EI, and the
        basis with its derivatives there and at the T-boom's root and tip (last two rows)."""
        a, b = self.length_0 + s - self.l_t, self.length_0 + s
        parts = ((0.0, a, self.rho_m, 0.0, self.ei_m),
                 (a, self.l_m, self.rho_m + self.rho_t, self.rho_t, self.ei_m + self.ei_t),
                 (self.l_m, b, self.rho_t, self.rho_t, self.ei_t))
        y, w = zip(*(gauss(lo, hi, self.points) for lo, hi, *_ in parts))
        count = self.points[0].size
        rho, tee, ei = (np.repeat([part[k] for part in parts], count) for k in (2, 3, 4))
        points = np.concatenate(y + ([a, b],))
        return np.concatenate(w), rho, tee, ei, [self.values(points, k) for k in range(3)]

    def fields(self, s, q, qdot, U):
        """Transverse energy E, axial momentum of the transverse motion Π = ∫_T ρA_T (Dw/Dt) w',
        and the Lagrangian density ℓ = ½ ρA_T (Dw/Dt)² - ½ EI_T w''² at the T-boom's root and
        tip, all from the fields (not the matrices)."""
        w, rho, tee, ei, (p, p1, p2) = self._sample(s)
        wt, w1, w2 = p @ qdot, p1 @ q, p2 @ q
        material = wt + U * w1
        main = rho - tee
        inner = slice(None, -2)
        energy = w @ (0.5 * main * wt[inner]**2 + 0.5 * tee * material[inner]**2
                      + 0.5 * ei * w2[inner]**2)
        energy += 0.5 * self.k_r * (self.values(np.array([0.0]), 1)[0] @ q) ** 2
        momentum = w @ (tee * material[inner] * w1[inner])
        density = 0.5 * self.rho_t * material[-2:]**2 - 0.5 * self.ei_t * w2[-2:]**2
        return energy, momentum, density[1] - density[0]


def telescope_speed(t, top=1.0, ramp=2.0):
    """Speed (m/s) and acceleration (m/s^2): a smooth ramp to ``top`` in ``ramp`` s, then steady."""
    if t >= ramp:
        return top, 0.0
    return (top * np.sin(0.5 * np.pi * t / ramp) ** 2,
            top * 0.5 * np.pi / ramp * np.sin(np.pi * t / ramp))


def energy_balance(form, duration=5.0):
    """Integrate the Ritz boom from a released tip load while it extends from 16 m, in the
    ``form`` 'full' or 'thesis'; returns the energy change and the balance's residual."""
    ritz = RitzBoom(PARAMS, 16.0)
    n = len(ritz.basis)
    M0, K0, *_ = ritz.matrices(0.0)
    q0 = np.linalg.solve(K0, -2e4 * ritz.values(np.array([16.0]))[0])  # 20 kN at the tip

    def rhs(t, z):
        s, q, qdot = z[0], z[1:n + 1], z[n + 1:2 * n + 1]
        U, Udot = telescope_speed(t)
        M, K, G, H, H1 = ritz.matrices(s)
        if form == 'full':
            force = -2 * U * G @ qdot - (K + U**2 * H + Udot * G) @ q
        else:   # eq. 4.36 with B.5, B.6: the skew Coriolis part, -U² ∫ p'p'^T, no U̇ term
            force = -U * (G - G.T) @ qdot - (K - U**2 * H1) @ q
        momentum = qdot @ G @ q + U * q @ H1 @ q
        ends = np.array([ritz.length_0 + s - ritz.l_t, ritz.length_0 + s])
        material = ritz.values(ends) @ qdot + U * (ritz.values(ends, 1) @ q)
        density = 0.5 * ritz.rho_t * material**2 - 0.5 * ritz.ei_t * (ritz.values(ends, 2) @ q)**2
        density = density[1] - density[0]
        # Work of the telescoping actions: ∫ U dΠ/dt - U [ℓ] dt = [U Π] - ∫ (U̇ Π + U [ℓ]) dt.
        return np.concatenate([[U], qdot, np.linalg.solve(M, force),
                               [-Udot * momentum - U * density]])

    times = np.linspace(0.0, duration, 141)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, duration), np.concatenate(
        [[0.0], q0, np.zeros(n), [0.0]]), method='DOP853', t_eval=times, rtol=1e-8, atol=1e-12)
    assert sol.success
    E, work = np.empty(times.size), np.empty(times.size)
    for k, t in enumerate(times):
        U, _ = telescope_speed(t)
        z = sol.y[:, k]
        E[k], momentum, _ = ritz.fields(z[0], z[1:n + 1], z[n + 1:2 * n + 1], U)
        work[k] = U * momentum + z[-1]
    work -= work[0]
    change = E - E[0]
    return change, change - work, E[0]


@pytest.mark.slow
def test_energy_balance_of_the_telescoping_boom_holds_in_the_full_form_and_not_the_thesis():
    """With the T-boom's axial position s a coordinate, the Lagrangian L = T - V of the boom
    (T = ½ ∫ ρA (Dw/Dt)², material velocities in the base frame) has no explicit time, so its
    energy ½ m_T U² + E changes only by the winch's work P U. The axial Lagrange equation gives
    P - m_T U̇ = dΠ/dt - ∂L/∂s with ∂L/∂s = [ℓ] at the moving limits (the energy the moving
    ends carry), so for the transverse energy E (kinetic + strain + hinge spring)

        E(t) - E(0) = ∫ U (dΠ/dt - [ℓ]_root^tip) dt.

    The balance is computed from the fields; the equations of motion are the ones under test."""
    change, residual, start = energy_balance('full')
    scale = np.abs(change).max()
    assert scale > 0.05 * start     # the telescoping does measurable work (measured 23 %)
    assert np.abs(residual).max() < 1e-6 * scale   # measured 6.9e-9
    change, residual, _ = energy_balance('thesis')
    assert np.abs(residual).max() > 0.05 * np.abs(change).max()   # measured 219 %


def remeshed_reference(params, duration, joints_0, targets, heave, elements_total=40,
                       form='full', dt=0.0025):
    """The vertical plane as a full finite-element model remeshed at the exact length every
    step (``elements_total`` elements, no modal reduction), the state's fields carried over
    by Hermite interpolation, stepped by Newmark-β with its matrices rebuilt every step.

    Kinematic drives as the simulator's (:func:`g25_dynamics.joints.drive_step`, the luff's
    limit net of the dead-weight moment), deck heave ``heave(t)`` (m/s^2), no gravity on the
    structure. Returns times and (tip w, base stress) per step.
    """
    from g25_dynamics import kernel
    from g25_dynamics.joints import drive_step
    from g25_dynamics.newmark import Newmark
    j, b = params.joints, params.base
    chords = (params.main_boom.chord_vertical_m, params.t_boom.chord_vertical_m)
    eta = params.damping.kelvin_voigt_eta_s
    rate = [j.luff_rate_rad_s, j.slew_rate_rad_s, params.extension.telescope_speed_m_s]
    bandwidth = 2.0 * np.pi * j.drive_bandwidth_hz

    def model_at(length):
        mesh = beam.stepped_mesh(params, length, elements_total)
        return beam.vertical_model(mesh, b.rotational_stiffness_n_m_rad)

    def acceleration_limits(length, luff):
        # The drive's torque beyond the dead-weight moment it carries, as the simulator's.
        mesh = beam.stepped_mesh(params, length)
        weight = beam.dead_weight_moment(mesh, params.loads.gravity_m_s2 * np.cos(luff))
        return [kernel.drive_acceleration(j.luff_torque_n_m, weight, b.luff_inertia_kg_m2
                                          + beam.rotation_inertia(mesh)), 0.0,
                j.telescope_acceleration_m_s2]

    position, velocity = np.array(joints_0, float), np.zeros(3)
    limit = acceleration_limits(position[2], position[0])
    model = model_at(position[2])
    shapes = reduction.load_shapes(model)
    x = np.linalg.solve(model.K, shapes[:, 0] * -heave(0.0) * np.cos(position[0]))
    v, a = np.zeros_like(x), np.zeros_like(x)
    steps = int(round(duration / dt))
    out = np.empty((steps + 1, 2))
    rows = reduction.output_rows(model, chords)
    out[0] = rows[0] @ x, rows[1] @ x
    for n in range(1, steps + 1):
        t = n * dt
        acceleration = np.zeros(3)
        for k in (0, 2):
            position[k], velocity[k], acceleration[k] = drive_step(
                position[k], velocity[k], targets[k], rate[k], limit[k], bandwidth, dt)
        new = model_at(position[2])
        T = reduction.field_transfer(model, new)
        x, v, a, model = T @ x, T @ v, T @ a, new
        limit = acceleration_limits(position[2], position[0])
        G, H, _, _ = reduction.transport_matrices(model)
        U, Udot = velocity[2], acceleration[2]
        if form == 'full':
            C = eta * model.K + 2 * U * G
            K = model.K + U**2 * H + Udot * G
        else:
            C_t, K_t = thesis_transport(model, U)
            C, K = eta * model.K + C_t, model.K + K_t
        shapes = reduction.load_shapes(model)
        axes = kernel.boom_axes(position[0], position[1])
        force = (shapes[:, 0] * -heave(t) * axes[2, 2] + shapes[:, 1] * -acceleration[0]
                 + shapes[:, 3] * -2.0 * U * velocity[0])
        x, v, a = Newmark(model.M, C, K, dt).step(x, v, a, force)
        rows = reduction.output_rows(model, chords)
        out[n] = rows[0] @ x, rows[1] @ x
    return np.arange(steps + 1) * dt, out


def simulated(params, duration, joints_0, targets, heave):
    """The real-time simulator (reduced, length grid) on the same manoeuvre, no dead weight."""
    from g25_dynamics import inputs
    from g25_dynamics.simulator import Simulator, SimulatorConfig
    g = params.loads.gravity_m_s2
    sim = Simulator(params, SimulatorConfig(dead_weight=False),
                    dict(zip(('luff', 'slew', 'telescope'), joints_0)),
                    deck_sample=inputs.deck_row([0.0, 0.0, g + heave(0.0)]))
    sim.set_joints(dict(zip(('luff', 'slew', 'telescope'), targets)))
    stamps = np.arange(1, int(round(duration * 200)) + 1) / 200.0
    force = np.zeros((stamps.size, 3))
    force[:, 2] = g + np.array([heave(t) for t in stamps])
    r = sim.advance_deck_samples(stamps, force)
    return stamps, np.column_stack([r.tip_deflection_z_m, r.base_stress_z_pa])


def heave(t):
    return 1.5 * np.sin(2 * np.pi * 0.7 * t)


@pytest.mark.slow
def test_a_free_slewing_boom_keeps_its_angular_momentum_while_it_extends():
    """Slew drive on torque, spun up and let go, the boom extended 16 -> 25 m: the T-boom's
    Coriolis load (its moment ∫ ρA_T y dy 2 Ω U on the rigid rotation) slows the rotation so
    that the angular momentum stays: the rigid coordinate's momentum I(L) Ω - r^T q̇ (r the
    modal rotation load, the elastic share). Without the Coriolis moment Ω would stay and the
    momentum grow with I(L), 2.2-fold."""
    from g25_dynamics.simulator import Simulator, SimulatorConfig
    sim = Simulator(PARAMS, SimulatorConfig(slew_drive='torque', dead_weight=False),
                    {'telescope': 16.0})
    sim.set_joints({}, efforts={'slew': PARAMS.joints.slew_torque_n_m})
    sim.advance(0.5)
    sim.set_joints({'telescope': 25.0}, efforts={'slew': 0.0})
    n = sim.horizontal.size

    def momentum():
        r, z = sim.grid.horizontal[sim.grid_index], sim.state.z_horizontal
        return ((PARAMS.base.slew_inertia_kg_m2 + r.rotation_inertia) * z[n]
                - r.modal_loads[:, 1] @ z[n + 1:2 * n])

    sim.advance(0.5025)
    start, rate = momentum(), sim.state.drives[1, 1]
    sim.advance(14.0)
    assert sim.joint_positions['telescope'] == pytest.approx(25.0)
    assert sim.state.drives[1, 1] / rate < 0.5
    assert momentum() / start == pytest.approx(1.0, abs=3e-3)   # measured 9e-4


@pytest.mark.slow
def test_a_torque_driven_luff_without_torque_holds_its_angle_in_space_as_the_deck_pitches():
    """No drive torque: the deck's angular acceleration acts on the rigid rotation too, so the
    boom keeps its orientation in space and the luff angle (relative to the deck) is minus the
    deck's pitch; before, the deck's rotation did not reach the rigid degree of freedom."""
    from dataclasses import replace
    from g25_dynamics.simulator import Simulator, SimulatorConfig
    # Without gravity: no weight moment on the drive (a pitching deck whose gravity reading
    # did not turn with it would tilt the weight against the boom).
    weightless = replace(PARAMS, loads=replace(PARAMS.loads, gravity_m_s2=0.0))
    sim = Simulator(weightless, SimulatorConfig(luff_drive='torque', dead_weight=False))
    amplitude, frequency = 0.02, 0.05   # rad, Hz: a slow 1.1 degree pitch
    w = 2 * np.pi * frequency
    t = np.arange(1, 4001) * 0.005
    rate = np.zeros((t.size, 3))
    rate[:, 0] = amplitude * w * np.sin(w * t)
    pitch = amplitude * (1 - np.cos(w * t))
    luff = []
    for k, tk in enumerate(t):
        sim.set_deck_motion(tk, [0.0, 0.0, 0.0], rate[k])
        sim.advance(tk)
        luff.append(sim.joint_positions['luff'])
    assert np.abs(np.array(luff) + pitch).max() < 0.03 * 2 * amplitude


@pytest.mark.slow
@pytest.mark.parametrize('luff', [False, True], ids=['telescope', 'telescope+luff'])
def test_the_simulator_follows_a_full_model_remeshed_every_step(luff):
    """Extending from 16 m (at 1 m/s from 2 s on) under a 1.5 m/s^2, 0.7 Hz deck heave, luffing
    from -10 degrees up at the same time or not, 7 s: the reduced simulator (6 modes, 0.1 m
    length grid) against the full FE model on 40 elements (30 in the simulator's),
    remeshed at the exact length every step."""
    deg = np.pi / 180
    joints_0, targets = ((-10 * deg, 0.0, 16.0), (10 * deg, 0.0, 22.0)) if luff else \
        ((0.0, 0.0, 16.0), (0.0, 0.0, 22.0))
    stamps, sim = simulated(PARAMS, 7.0, joints_0, targets, heave)
    times, ref = remeshed_reference(PARAMS, 7.0, joints_0, targets, heave)
    ref = ref[np.rint(stamps / 0.0025).astype(int)]
    error = np.abs(sim - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert error[0] < 0.01 and error[1] < 0.01
