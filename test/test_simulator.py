"""The time-domain Simulator (g25_dynamics.simulator) against independent truths.

Truths are computed here from the full FE model of g25_dynamics.beam (all modes, no
reduction), from statics and closed forms, or from a twin Simulator fed differently; none
comes from the simulator's own reduced matrices. Fixed-length tests use a two-length grid
(16 m and 25 m, ``COARSE``) so parameter variants build in a fraction of a second; the
telescoping tests use the default 0.1 m grid.
"""
import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate

from g25_dynamics import beam, damping, elements
from g25_dynamics.simulator import Simulator, SimulatorConfig
from g25_io.params_file import load_params

PARAMS = load_params()
G = PARAMS.loads.gravity_m_s2
ETA = PARAMS.damping.kelvin_voigt_eta_s
L_EXT = PARAMS.extension.extended_length_m
L_RET = PARAMS.extension.retracted_length_m
COARSE = SimulatorConfig(length_spacing_m=L_EXT - L_RET, dead_weight=False)
DT = COARSE.time_step_s
VERTICAL, HORIZONTAL = beam.gangway_models(PARAMS, L_EXT)


def variant(params, **sections):
    """``params`` with some fields of its sections replaced: variant(P, damping={...})."""
    return dataclasses.replace(params, **{
        name: dataclasses.replace(getattr(params, name), **values)
        for name, values in sections.items()})


UNDAMPED = variant(PARAMS, damping={'kelvin_voigt_eta_s': 0.0})
RIGID = variant(PARAMS, material={'youngs_modulus_pa': PARAMS.material.youngs_modulus_pa * 1e4,
                                  'shear_modulus_pa': PARAMS.material.shear_modulus_pa * 1e4},
                base={'rotational_stiffness_n_m_rad':
                      PARAMS.base.rotational_stiffness_n_m_rad * 1e4})


def deck_sine(t, amplitude, omega, axis=2):
    """Deck specific force (gravity included) of a base acceleration amplitude*sin(ωt)."""
    force = np.zeros((np.size(t), 3))
    force[:, 2] = G
    force[:, axis] += amplitude * np.sin(omega * np.asarray(t))
    return force


def harmonic_fit(t, y, omega):
    """Amplitude, phase-free, of the ω component of y by least squares (mean removed)."""
    A = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return math.hypot(c[0], c[1]), c[2]


def vertical_frf(omega_b, model=VERTICAL, eta=ETA):
    """Tip deflection per unit base acceleration a·sin(Ω t), complex (all FE modes).

    M ẅ + η K ẇ + K w = -M r a sin Ω t (eq. 4.22, 4.23); modally q̈ + η ω² q̇ + ω² q = -Γ a,
    Γ = φᵀ M r with r = 1 on every deflection dof (w) and 0 on the rotations; ζ_n = η ω_n / 2.
    """
    omega, shapes = beam.natural_frequencies(model)
    r = np.zeros(model.size)
    w_dofs = model.deflection_dofs()
    r[w_dofs[w_dofs >= 0]] = 1.0
    gamma = shapes.T @ model.M @ r
    return np.sum(shapes[model.tip] * -gamma / (omega ** 2 - omega_b ** 2
                                                + 1j * eta * omega ** 2 * omega_b))


# -- base excitation ------------------------------------------------------------------------

OMEGA_1 = beam.natural_frequencies(VERTICAL, 1)[0][0]


@pytest.mark.parametrize('dead_weight', [False, True], ids=['no-dead-weight', 'dead-weight'])
@pytest.mark.parametrize('omega_b, duration', [(2 * np.pi * 0.2, 40.0), (0.95 * OMEGA_1, 100.0),
                                               (OMEGA_1, 120.0)],
                         ids=['0.2Hz', '0.95w1', 'w1'])
def test_steady_state_amplitude_equals_modal_frequency_response(omega_b, duration, dead_weight):
    """Deck specific force (0, 0, g + a sin Ωt): the tip amplitude is |H(Ω)| a within 1 %."""
    sim = Simulator(PARAMS, dataclasses.replace(COARSE, dead_weight=dead_weight))
    t = np.arange(1, int(round(duration / 0.005)) + 1) * 0.005
    z = sim.advance_deck_samples(t, deck_sine(t, 1.0, omega_b))['tip_deflection_z_m']
    period = 2 * np.pi / omega_b
    tail = t > t[-1] - max(1, int(20 / period)) * period - 1e-9
    amplitude, mean = harmonic_fit(t[tail], z[tail], omega_b)
    truth = abs(vertical_frf(omega_b))
    assert abs(amplitude / truth - 1) < 0.01, (amplitude, truth)   # measured < 2e-4
    if dead_weight:   # the mean is the dead-weight deflection of the full FE model
        static = beam.static_deflection(VERTICAL, beam.dead_weight_load(VERTICAL, G))
        assert abs(mean / static[VERTICAL.tip] - 1) < 1e-3
    else:
        assert abs(mean) < 1e-3 * truth   # what is left of the transient


# -- tip load -------------------------------------------------------------------------------

def tip_statics(force):
    """Tip deflection (FE statics) and outer-fibre stresses σ = M c / I from the moment F (L - y)."""
    x = beam.static_deflection(VERTICAL, beam.tip_load(VERTICAL, force))
    m, tee = PARAMS.main_boom, PARAMS.t_boom
    # Tension positive on the +z chord; a downward tip force (F < 0) hogs the boom.
    stress = [-force * (L_EXT - y) * c / i for y, c, i in (
        (0.0, m.chord_vertical_m, m.second_moment_vertical_m4),
        (L_EXT - tee.length_m, m.chord_vertical_m, m.second_moment_vertical_m4),
        (m.length_m, tee.chord_vertical_m, tee.second_moment_vertical_m4))]
    return x[VERTICAL.tip], np.array(stress)


def test_slowly_applied_tip_load_settles_on_the_static_deflection():
    """A person's weight ramped on over 20 s: tip deflection and stresses of the statics."""
    force = -PARAMS.loads.person_mass_kg * G
    sim = Simulator(PARAMS, COARSE)
    for k in range(1, 4001):
        t = 0.01 * k
        sim.set_tip_force(force * min(1.0, t / 20.0))
        response = sim.advance(t)
    tip, stress = tip_statics(force)
    assert abs(response.tip_deflection_z_m / tip - 1) < 1e-3      # measured 6e-5 after 40 s
    assert abs(response.base_stress_z_pa / stress[0] - 1) < 1e-3
    measured = np.array([z for _, z in response.section_stresses_pa])
    assert np.allclose(measured, stress, rtol=1e-3)
    assert all(x == 0.0 for x, _ in response.section_stresses_pa)


def test_person_at_the_tip_is_the_initial_static_state_and_a_sudden_load_doubles_it():
    """tip_force_n starts in equilibrium; the drift-away step (App. C) peaks near 2x static."""
    force = -PARAMS.loads.person_mass_kg * G
    tip, stress = tip_statics(force)
    sim = Simulator(PARAMS, COARSE, tip_force_n=force)
    for t in (0.0, 1.0, 5.0):
        response = sim.advance(t)
        assert abs(response.tip_deflection_z_m / tip - 1) < 1e-9
        assert abs(response.base_stress_z_pa / stress[0] - 1) < 1e-9
    step = Simulator(UNDAMPED, COARSE)
    step.set_tip_force(force)
    z = np.array([step.advance(0.005 * k).tip_deflection_z_m for k in range(1, 401)])
    # Undamped single step load: 2x static at the first mode's half period (higher modes
    # add a little): within 5 %.
    assert abs(z.min() / (2 * tip) - 1) < 0.05, z.min() / tip


# -- luffing and slewing in torque mode -----------------------------------------------------

@pytest.mark.parametrize('joint', ['luff', 'slew'])
def test_near_rigid_torque_drive_satisfies_newtons_law(joint):
    """T - M_dw = I_total φ̈, I_total = I_b + ∫ ρA y² dy over the three segments (eq. 4.30,
    4.33), M_dw the dead-weight moment (thesis 4.4.1)."""
    drives = {'luff_drive': 'torque'} if joint == 'luff' else {'slew_drive': 'torque'}
    sim = Simulator(RIGID, dataclasses.replace(COARSE, **drives))
    torque = (PARAMS.joints.luff_torque_n_m if joint == 'luff'
              else PARAMS.joints.slew_torque_n_m)
    sim.set_joints({}, efforts={joint: torque})
    t = np.arange(1, 201) * DT
    angle = np.array([(sim.advance(tk), sim.joint_positions[joint])[1] for tk in t])
    m, tee = PARAMS.main_boom, PARAMS.t_boom
    start = L_EXT - tee.length_m
    segments = ((0.0, start, m.mass_per_length),
                (start, m.length_m, m.mass_per_length + tee.mass_per_length),
                (m.length_m, L_EXT, tee.mass_per_length))
    inertia = sum(rho_a * (b ** 3 - a ** 3) / 3 for a, b, rho_a in segments)
    inertia += (PARAMS.base.luff_inertia_kg_m2 if joint == 'luff'
                else PARAMS.base.slew_inertia_kg_m2)
    # The luff drive carries the weight's moment g ∫ ρA y dy at luff 0; the slew axis is
    # vertical at a level deck, where the weight has no moment about it.
    weight = G * sum(rho_a * (b ** 2 - a ** 2) / 2 for a, b, rho_a in segments) \
        if joint == 'luff' else 0.0
    acceleration = 2 * np.polyfit(t, angle, 2)[0]
    # The base inertia alone is 0.3 % (luff) and 3 % (slew) of I_total.
    assert abs(acceleration * inertia / (torque - weight) - 1) < 1e-3   # measured 1e-5, 4e-6


# -- telescoping ----------------------------------------------------------------------------

def run_with_excitation(params, config, joints=None, duration=10.0):
    """Tip z under a base sine at 0.95 ω1, per sample (a moving joint takes this path anyway)."""
    sim = Simulator(params, config)
    if joints:
        sim.set_joints(joints)
    t = np.arange(1, int(round(duration / 0.005)) + 1) * 0.005
    forces = deck_sine(t, 1.0, 0.95 * OMEGA_1)
    z = np.empty(t.size)
    for i, tk in enumerate(t):
        sim.set_deck_motion(tk, forces[i])
        z[i] = sim.advance(tk).tip_deflection_z_m
    return z


@pytest.mark.slow
def test_telescoping_model_tends_to_the_fixed_length_model_as_speed_goes_to_zero():
    """Retracting at U_t = 1e-3 and 1e-4 m/s: the difference to a fixed run is O(U_t)."""
    config = dataclasses.replace(COARSE, speed_resolution_m_s=1e-6)
    fixed = run_with_excitation(PARAMS, config)
    differences = []
    for speed in (1e-3, 1e-4):
        slow = variant(PARAMS, extension={'telescope_speed_m_s': speed})
        moving = run_with_excitation(slow, config, {'telescope': L_RET})
        differences.append(np.max(np.abs(moving - fixed)) / np.max(np.abs(fixed)))
    assert differences[0] < 1e-3, differences
    assert 0 < differences[1] < differences[0] / 5, differences   # linear in U_t


@pytest.fixture(scope='module')
def telescoping_runs():
    """Tip z at 200 Hz, 16 -> 25 m and back, free vibration from a released 3 kN tip load."""
    runs = {}
    for start, end, dead_weight in ((L_RET, L_EXT, False), (L_EXT, L_RET, False),
                                    (L_RET, L_EXT, True)):
        config = SimulatorConfig(dead_weight=dead_weight)
        sim = Simulator(PARAMS, config, initial_joints={'telescope': start},
                        tip_force_n=0.0 if dead_weight else -3000.0)
        sim.set_tip_force(0.0)
        sim.set_joints({'telescope': end})
        t = np.arange(1, 2801) * 0.005
        z, length, index = (np.empty(t.size) for _ in range(3))
        for i, tk in enumerate(t):
            z[i] = sim.advance(tk).tip_deflection_z_m
            length[i] = sim.joint_positions['telescope']
            index[i] = sim.grid_index
        runs[start, dead_weight] = t, z, length, index
    return runs


def switch_jumps(run):
    """Largest sample-to-sample change across grid switches and elsewhere."""
    _, z, _, index = run
    change = np.abs(np.diff(z))
    switch = np.diff(index) != 0
    assert switch.sum() > 80   # 90 switches between 16 and 25 m at 0.1 m
    return change[switch].max(), change[~switch].max()


@pytest.mark.parametrize('start', [L_RET, L_EXT], ids=['extending', 'retracting'])
def test_tip_deflection_has_no_jumps_at_grid_switches(telescoping_runs, start):
    at_switch, elsewhere = switch_jumps(telescoping_runs[start, False])
    assert at_switch < 3 * elsewhere, (at_switch, elsewhere)   # measured 0.8 and 0.9


def test_tip_deflection_with_dead_weight_has_no_jumps_at_grid_switches(telescoping_runs):
    # The dead weight's static response is taken at the exact length, not the grid's.
    at_switch, elsewhere = switch_jumps(telescoping_runs[L_RET, True])
    assert at_switch < 3 * elsewhere, (at_switch, elsewhere)


def half_periods(t, z):
    """Times between successive zero crossings (linear interpolation) and their midpoints."""
    k = np.flatnonzero(np.sign(z[1:]) != np.sign(z[:-1]))
    crossings = t[k] - z[k] * (t[k + 1] - t[k]) / (z[k + 1] - z[k])
    return np.diff(crossings), 0.5 * (crossings[1:] + crossings[:-1])


@pytest.mark.parametrize('start', [L_RET, L_EXT], ids=['extending', 'retracting'])
def test_period_grows_while_extending_and_shrinks_while_retracting(telescoping_runs, start):
    """Half periods of the free vibration track π / ω1(L(t)) of the FE model within 1 %."""
    t, z, length, _ = telescoping_runs[start, False]
    half, middle = half_periods(t, z)
    at = np.interp(middle, t, length)
    moving = (at > L_RET + 0.5) & (at < L_EXT - 0.5)
    assert moving.sum() > 15
    omega_1 = np.array([beam.natural_frequencies(beam.gangway_models(PARAMS, L)[0], 1)[0][0]
                        for L in at[moving]])
    assert np.allclose(half[moving], np.pi / omega_1, rtol=0.01)   # measured < 0.3 %
    trend = np.diff(half[moving])
    assert np.all(trend > 0) if start == L_RET else np.all(trend < 0)


# -- wind -----------------------------------------------------------------------------------

WIND = PARAMS.wind
DRAG = 0.5 * WIND.air_density_kg_m3 * WIND.drag_coefficient * WIND.exposed_width_m


def stepped_integral(integrand, length=L_EXT):
    """∫_0^L integrand(y) dy piecewise over the three segments (quad, exact steps)."""
    edges = (0.0, length - PARAMS.t_boom.length_m, PARAMS.main_boom.length_m, length)
    return sum(scipy.integrate.quad(integrand, a, b)[0] for a, b in zip(edges[:-1], edges[1:]))


def section(y, main_value, tee_value, length=L_EXT):
    main_here = y <= PARAMS.main_boom.length_m
    tee_here = y >= length - PARAMS.t_boom.length_m
    return main_here * main_value + tee_here * tee_value


def test_constant_wind_settles_on_the_static_drag_deflection():
    """Wind ramped to 20 m/s: tip v and twist of the clamped stepped beam under q, q·e."""
    speed = 20.0
    q = DRAG * speed ** 2
    m, tee, mat = PARAMS.main_boom, PARAMS.t_boom, PARAMS.material
    e = m.shear_centre_offset_m   # the same offset for both booms
    ei = lambda y: mat.youngs_modulus_pa * section(y, m.second_moment_lateral_m4,  # noqa: E731
                                                   tee.second_moment_lateral_m4)
    gj = lambda y: mat.shear_modulus_pa * section(y, m.torsion_constant_m4,  # noqa: E731
                                                  tee.torsion_constant_m4)
    # Unit-load method: v(L) = ∫ M(y) (L - y) / EI dy, M = q (L - y)² / 2; β(L) = ∫ T / GJ dy.
    tip = stepped_integral(lambda y: q * (L_EXT - y) ** 3 / 2 / ei(y))
    twist = stepped_integral(lambda y: q * e * (L_EXT - y) / gj(y))
    fe = beam.static_deflection(HORIZONTAL, beam.distributed_load(HORIZONTAL, q)
                                + beam.distributed_torque(HORIZONTAL, q * e))
    assert np.allclose([fe[HORIZONTAL.tip], fe[HORIZONTAL.tip_twist]], [tip, twist], rtol=1e-8)

    sim = Simulator(PARAMS, COARSE)
    x, beta = [], []
    for k in range(1, 8001):
        t = 0.01 * k
        sim.set_wind((speed * min(1.0, math.sqrt(t / 20.0)), 0.0, 0.0))
        response = sim.advance(t)
        x.append(response.tip_deflection_x_m)
        beta.append(response.tip_torsion_rad)
    # The lowest (torsion) mode, 2.4 rad/s at ζ ≈ 1 %, still rings a little: average the
    # last 20 s.
    assert abs(np.mean(x[-2000:]) / tip - 1) < 1e-3, np.mean(x[-2000:]) / tip - 1
    assert abs(np.mean(beta[-2000:]) / twist - 1) < 0.01, np.mean(beta[-2000:]) / twist - 1


def lateral_mode_integrals(model, mode):
    """∫ φ_v² dy and ∫ (ρA φ_v² + 2 ρA e φ_v φ_β + I_s φ_β²) dy of a horizontal FE mode.

    Quadrature (Simpson, 21 points per element) of the Hermite-interpolated shape.
    """
    mesh = model.mesh
    nodal = beam.nodal_values(model, mode)
    padded = np.concatenate([mode, [0.0]])
    dofs = model.element_dofs
    shape_integral = modal_mass = 0.0
    for e in range(mesh.element_lengths.size):
        le = mesh.element_lengths[e]
        s = np.linspace(0.0, le, 21)
        d = elements.hermite_shape(le, s)
        v = d @ np.array([nodal['v'][e], nodal['theta'][e], nodal['v'][e + 1],
                          nodal['theta'][e + 1]])
        b = d @ padded[dofs[e, 4:]]
        shape_integral += scipy.integrate.simpson(v ** 2, x=s)
        modal_mass += scipy.integrate.simpson(
            mesh.mass_per_length[e] * v ** 2 + 2 * mesh.mass_offset_per_length[e] * v * b
            + mesh.torsional_inertia_per_length[e] * b ** 2, x=s)
    return shape_integral, modal_mass


def first_lateral_bending_mode():
    """Index, ω and shape of the lowest horizontal mode whose strain energy is mostly bending."""
    omega, shapes = beam.natural_frequencies(HORIZONTAL, 10)
    bend = np.unique(HORIZONTAL.element_dofs[:, :4])
    bend = bend[bend >= 0]
    for k in range(omega.size):
        phi = shapes[:, k]
        if phi[bend] @ HORIZONTAL.K[np.ix_(bend, bend)] @ phi[bend] > 0.9 * omega[k] ** 2:
            return k, omega[k], phi
    raise AssertionError('no bending mode')


@pytest.mark.parametrize('drag', ['linear', 'quadratic'])
def test_wind_adds_the_aerodynamic_damping_of_the_first_lateral_bending_mode(drag):
    """ζ_aero = ρ C_D L_eff V ∫φ_v² / (2 ω ∫(ρA φ_v² + 2ρAe φ_v φ_β + I_s φ_β²)) within 10 %.

    That is ρ C_D L_eff V / (2 μ ω) with μ the modal mass per ∫φ_v². Structural damping off
    (η = 0), so the decay measured is the aerodynamic one alone. The quadratic drag
    (V - v̇)|V - v̇| (eq. 2.8) linearizes to the same damping where v̇ << V (eq. 2.9).
    """
    k, omega, phi = first_lateral_bending_mode()
    assert 10.0 < omega < 11.0   # Table 4.2: 10.29 rad/s
    speed = 20.0
    shape_integral, modal_mass = lateral_mode_integrals(HORIZONTAL, phi)
    zeta_aero = 2 * DRAG * speed * shape_integral / (2 * omega * modal_mass)
    t = np.arange(1, 4001) * 0.005
    decays = {}
    for v_w in (0.0, speed):
        sim = Simulator(UNDAMPED, dataclasses.replace(COARSE, wind_drag=drag))
        sim.set_wind((v_w, 0.0, 0.0))
        forces = deck_sine(t, 0.0, 1.0)
        pulse = t < 0.3   # a lateral base pulse to start the decay
        forces[pulse, 0] = 2.0 * np.sin(np.pi * t[pulse] / 0.3)
        x = sim.advance_deck_samples(t, forces)['tip_deflection_x_m']
        static = beam.static_deflection(HORIZONTAL, beam.distributed_load(
            HORIZONTAL, DRAG * v_w ** 2) + beam.distributed_torque(
            HORIZONTAL, DRAG * v_w ** 2 * PARAMS.main_boom.shear_centre_offset_m))
        late = t > 1.0
        decays[v_w] = damping.identify_damping(t[late], x[late] - static[HORIZONTAL.tip])
    assert abs(decays[speed].natural_frequency_rad_s / omega - 1) < 0.01
    assert decays[0.0].damping_ratio < 1e-4   # no wind, no damping: measured 6e-6
    added = decays[speed].damping_ratio - decays[0.0].damping_ratio
    assert abs(added / zeta_aero - 1) < 0.10, (added, zeta_aero)   # -1.8 % lin., -2.5 % quad.


# -- input validation -----------------------------------------------------------------------

def snapshot(sim):
    """Every plain value of the simulator (arrays, numbers, tuples) copied: its whole state.

    Generic over the attributes so that it follows the implementation; the precomputed grid,
    the per-plane systems and their transition caches (filled on first use) are left out.
    """
    state = {}
    for name, value in vars(sim).items():
        if hasattr(value, '_fields'):  # the kernel's named state: each of its arrays
            state.update({f'{name}.{k}': np.copy(v) for k, v in value._asdict().items()})
        elif isinstance(value, np.ndarray):
            state[name] = value.copy()
        elif isinstance(value, (int, float, bool, str, tuple, type(None), dict)):
            state[name] = repr(value)
    return state


def same(a, b):
    return a.keys() == b.keys() and all(
        np.array_equal(a[k], b[k], equal_nan=True) if isinstance(a[k], np.ndarray)
        else a[k] == b[k] for k in a)


def state_is_finite(sim):
    return all(np.all(np.isfinite(v)) for v in sim.state)


NAN, INF = float('nan'), float('inf')
BAD_INPUTS = [
    ('deck nan', lambda s: s.set_deck_motion(1.0, [0.0, NAN, G]), 'linear_acceleration'),
    ('deck inf', lambda s: s.set_deck_motion(1.0, [0.0, 0.0, INF]), 'linear_acceleration'),
    ('gyro nan', lambda s: s.set_deck_motion(1.0, [0, 0, G], [NAN, 0, 0]), 'angular_velocity'),
    ('quat nan', lambda s: s.set_deck_motion(1.0, [0, 0, G], None, [0, 0, NAN, 1]),
     'orientation'),
    ('quat norm', lambda s: s.set_deck_motion(1.0, [0, 0, G], None, [0, 0, 0, 3.0]),
     'orientation'),
    ('deck stamp', lambda s: s.set_deck_motion(NAN, [0, 0, G]), 'stamp'),
    ('deck backwards', lambda s: s.set_deck_motion(0.2, [0, 0, G]), 'backwards'),
    ('wind nan', lambda s: s.set_wind([NAN, 0, 0]), 'wind'),
    ('wind inf', lambda s: s.set_wind([0, -INF, 0]), 'wind'),
    ('tip force', lambda s: s.set_tip_force(NAN), 'tip force'),
    ('luff range', lambda s: s.set_joints({'luff': 1.0}), 'luff'),
    ('telescope range', lambda s: s.set_joints({'telescope': 30.0}), 'telescope'),
    ('telescope nan', lambda s: s.set_joints({'telescope': NAN}), 'telescope'),
    ('slew inf', lambda s: s.set_joints({'slew': INF}), 'slew'),
    ('effort nan', lambda s: s.set_joints({}, efforts={'luff': NAN}), 'effort'),
    ('unknown joint', lambda s: s.set_joints({'hoist': 0.0}), 'hoist'),
    ('advance nan', lambda s: s.advance(NAN), 'advance'),
    ('advance backwards', lambda s: s.advance(0.1), 'backwards'),
    ('batch force', lambda s: s.advance_deck_samples(
        [1.0, 1.005, 1.01], [[0, 0, G], [0, 0, G], [NAN, 0, G]]), 'sample 2'),
    ('batch gyro', lambda s: s.advance_deck_samples(
        [1.0, 1.005], [[0, 0, G]] * 2, [[0, 0, 0], [0, INF, 0]]), 'angular_velocity'),
    ('batch quat nan', lambda s: s.advance_deck_samples(
        [1.0, 1.005], [[0, 0, G]] * 2, None, [[0, 0, 0, 1], [NAN, 0, 0, 1]]), 'orientation'),
    ('batch quat norm', lambda s: s.advance_deck_samples(
        [1.0, 1.005], [[0, 0, G]] * 2, None, [[0, 0, 0, 2.0], [0, 0, 0, 1]]), 'orientation'),
    ('batch stamps', lambda s: s.advance_deck_samples(
        [1.0, 0.99], [[0, 0, G]] * 2), 'backwards'),
]


@pytest.fixture(scope='module')
def busy_simulator():
    """A simulator with history: deck motion, wind, a tip force, advanced to 0.5 s."""
    def make():
        sim = Simulator(PARAMS, dataclasses.replace(COARSE, dead_weight=True))
        sim.set_wind([8.0, 3.0, 0.0])
        sim.set_tip_force(-500.0)
        for k in range(1, 101):
            t = 0.005 * k
            sim.set_deck_motion(t, [0.3 * math.sin(t), 0.1, G + math.sin(3 * t)],
                                [0.01, 0.0, 0.002], [0.0, 0.0, 0.0, 1.0])
            sim.advance(t)
        return sim
    return make


@pytest.mark.parametrize('name, call, word', BAD_INPUTS, ids=[b[0] for b in BAD_INPUTS])
def test_bad_input_raises_naming_it_and_leaves_the_state_unchanged(busy_simulator, name, call,
                                                                   word):
    sim, twin = busy_simulator(), busy_simulator()
    before = snapshot(sim)
    with pytest.raises(ValueError, match=word):
        call(sim)
    assert same(snapshot(sim), before), name
    # And the future is the twin's, bit for bit; the state holds no NaN.
    for s in (sim, twin):
        s.set_deck_motion(1.5, [0.0, 0.2, G + 0.5])
    a, b = sim.advance(1.5), twin.advance(1.5)
    assert a == b
    assert state_is_finite(sim)


# -- batch path -----------------------------------------------------------------------------

def deck_stream(n, rng, start=0.0):
    """Jittered 200 Hz stamps and a smooth random deck motion with gyro and orientation."""
    stamps = start + 0.005 * np.arange(1, n + 1) + rng.uniform(-1.5e-3, 1.5e-3, n)
    t = stamps
    forces = np.column_stack([0.4 * np.sin(0.9 * t + 1), 0.3 * np.sin(1.3 * t),
                              G + 1.2 * np.sin(1.7 * t) + 0.3 * np.sin(6.1 * t)])
    omegas = np.column_stack([0.02 * np.sin(0.8 * t), 0.03 * np.cos(0.7 * t),
                              0.01 * np.sin(0.5 * t)])
    roll, pitch = 0.05 * np.sin(0.8 * t), 0.04 * np.cos(0.7 * t)
    quats = np.column_stack([np.sin(roll / 2) * np.cos(pitch / 2),
                             np.cos(roll / 2) * np.sin(pitch / 2),
                             -np.sin(roll / 2) * np.sin(pitch / 2),
                             np.cos(roll / 2) * np.cos(pitch / 2)])
    return stamps, forces, omegas, quats


OUTPUT_KEYS = ('tip_deflection_x_m', 'tip_deflection_z_m', 'tip_torsion_rad',
               'base_stress_x_pa', 'base_stress_z_pa')


@pytest.mark.parametrize('dead_weight', [True, False], ids=['dead-weight', 'no-dead-weight'])
@pytest.mark.parametrize('joint_moves', [False, True], ids=['at-rest', 'slewing'])
def test_batch_path_equals_per_sample_path(dead_weight, joint_moves):
    """advance_deck_samples == set_deck_motion + advance per sample, within 1e-12."""
    rng = np.random.default_rng(7)
    config = dataclasses.replace(COARSE, dead_weight=dead_weight)
    sims = [Simulator(PARAMS, config, tip_force_n=-400.0) for _ in range(2)]
    for sim in sims:
        sim.set_wind([12.0, -4.0, 0.0])
        if joint_moves:
            sim.set_joints({'slew': 0.3})
    batch, each = sims
    results = []
    for block in range(3):   # three calls: the state carries over between batches
        stamps, forces, omegas, quats = deck_stream(400, rng, start=2.0 * block)
        out = batch.advance_deck_samples(stamps, forces, omegas, quats)
        ref = {key: np.empty(stamps.size) for key in OUTPUT_KEYS}
        for i, stamp in enumerate(stamps):
            each.set_deck_motion(stamp, forces[i], omegas[i], quats[i])
            response = each.advance(stamp)
            for key in OUTPUT_KEYS:
                ref[key][i] = getattr(response, key)
        results.append((out, ref))
    for out, ref in results:
        for key in OUTPUT_KEYS:
            scale = np.max(np.abs(ref[key]))
            assert scale > 0
            assert np.max(np.abs(out[key] - ref[key])) <= 1e-12 * scale, key
    assert batch.time_s == each.time_s
    assert state_is_finite(batch) and state_is_finite(each)
    if joint_moves:
        assert batch.joint_positions['slew'] > 0.29


# -- qualitative findings of the thesis -----------------------------------------------------

SINE_OMEGA = 2 * np.pi * 0.2   # 1 m heave at 0.2 Hz (thesis 4.3.1)


def base_response(acceleration, t):
    """Tip z (dead weight off) for a vertical base acceleration history at stamps t."""
    sim = Simulator(PARAMS, COARSE)
    forces = deck_sine(t, 0.0, 1.0)
    forces[:, 2] += acceleration
    return sim.advance_deck_samples(t, forces)['tip_deflection_z_m']


def test_sinusoid_transient_dies_out_within_about_four_seconds():
    """|z - z_ss| falls below 10 % of the steady amplitude ~4-5 s in (thesis Fig. 4.7).

    z_ss from the FE frequency response; B = sin(Ω t), B̈ = -Ω² sin(Ω t).
    """
    t = np.arange(1, 4001) * 0.005
    z = base_response(-SINE_OMEGA ** 2 * np.sin(SINE_OMEGA * t), t)
    h = -SINE_OMEGA ** 2 * vertical_frf(SINE_OMEGA)
    steady = np.imag(h * np.exp(1j * SINE_OMEGA * t))
    transient = np.abs(z - steady) / abs(h)
    settled = t[np.flatnonzero(transient > 0.10)[-1]]
    assert 3.0 < settled < 6.0, settled   # measured 4.6 s; 1 % after ~15 s
    assert transient[:200].max() > 0.15   # there is a transient to die out


def test_pulse_response_is_more_abrupt_than_the_sinusoid():
    """0.5 s one-cycle-sine pulse with the sinusoid's peak acceleration (thesis Fig. 4.9).

    Abruptness as max |ż| / max |z|: the pulse rings at the first mode (ratio → ω1), the
    sinusoid follows the 0.2 Hz motion quasi-statically (ratio near Ω).
    """
    t = np.arange(1, 4001) * 0.005
    peak = SINE_OMEGA ** 2
    sine = base_response(-peak * np.sin(SINE_OMEGA * t), t)
    pulse = base_response(np.where(t < 0.5, peak * np.sin(2 * np.pi * t / 0.5), 0.0), t)
    ratios = [np.max(np.abs(np.diff(z))) / 0.005 / np.max(np.abs(z)) for z in (sine, pulse)]
    assert ratios[1] > 0.8 * OMEGA_1, ratios
    assert ratios[0] < 0.5 * OMEGA_1, ratios
    # and the pulse's spectrum peaks at the first natural frequency
    spectrum = np.abs(np.fft.rfft(pulse * np.hanning(t.size)))
    freqs = 2 * np.pi * np.fft.rfftfreq(t.size, 0.005)
    assert abs(freqs[np.argmax(spectrum)] / OMEGA_1 - 1) < 0.05


def test_under_wind_bending_decays_faster_than_torsion():
    """20 m/s wind step (thesis Fig. 4.10): decay rate ζω of tip v (bending) and twist."""
    speed = 20.0
    sim = Simulator(PARAMS, COARSE)
    sim.set_wind((speed, 0.0, 0.0))
    t = np.arange(1, 12001) * 0.005
    out = sim.advance_deck_samples(t, deck_sine(t, 0.0, 1.0))
    q = DRAG * speed ** 2
    static = beam.static_deflection(HORIZONTAL, beam.distributed_load(HORIZONTAL, q)
                                    + beam.distributed_torque(
                                        HORIZONTAL, q * PARAMS.main_boom.shear_centre_offset_m))
    early = (t > 0.3) & (t < 5.0)   # bending has decayed into the torsion ringing after that
    bending = damping.identify_damping(t[early], out['tip_deflection_x_m'][early]
                                       - static[HORIZONTAL.tip])
    late = t > 5.0
    torsion = damping.identify_damping(t[late], out['tip_torsion_rad'][late]
                                       - static[HORIZONTAL.tip_twist])
    rates = [e.damping_ratio * e.natural_frequency_rad_s for e in (bending, torsion)]
    assert abs(bending.natural_frequency_rad_s / 10.4 - 1) < 0.02
    assert abs(torsion.natural_frequency_rad_s / 2.41 - 1) < 0.02
    assert rates[0] > 5 * rates[1], rates
    assert bending.damping_ratio > 2 * torsion.damping_ratio
