"""The tip IMU's reading (``g25_dynamics.sensors.tip_imu_reading``) against closed forms of
rigid-body kinematics and against the tip's inertial trajectory differenced twice."""
import numpy as np
import scipy.spatial.transform

from g25_dynamics import sensors
from g25_dynamics.kernel import boom_axes

L = 24.0
T = np.linspace(0.0, 20.0, 4001)  # 200 Hz
ZERO = np.zeros((T.size, 3))
GRAVITY = np.tile([0.0, 0.0, 9.81], (T.size, 1))  # a level deck at rest reads +g up


def reading(deck_rate=ZERO, luff=0.0, slew=0.0, length=L, deflection=0.0, twist=0.0):
    def series(v):
        return np.broadcast_to(np.asarray(v, dtype=float), T.shape).copy()
    return sensors.tip_imu_reading(T, GRAVITY, deck_rate, series(luff), series(slew),
                                   series(length), np.zeros((T.size, 2)) + deflection,
                                   series(twist))


def inner(values):
    return values[5:-5]  # one-sided differences at the ends


def test_a_deck_spinning_about_z_gives_the_centripetal_force_and_its_rate():
    spin = 0.2
    force, rate = reading(deck_rate=np.tile([0.0, 0.0, spin], (T.size, 1)))
    np.testing.assert_allclose(inner(force), np.tile([0.0, -spin**2 * L, 9.81], (T.size - 10, 1)),
                               atol=1e-9)
    np.testing.assert_allclose(rate, np.tile([0.0, 0.0, spin], (T.size, 1)), atol=1e-12)


def test_a_luff_at_constant_rate_swings_the_tip_on_a_circle():
    r = 0.03
    luff = -0.3 + r * T
    force, rate = reading(luff=luff)
    # In the tip frame: centripetal -r^2 L along the boom, gravity turned with the boom.
    expected = np.column_stack([np.zeros(T.size), -r**2 * L + 9.81 * np.sin(luff),
                                9.81 * np.cos(luff)])
    np.testing.assert_allclose(inner(force), inner(expected), atol=1e-6)
    np.testing.assert_allclose(rate, np.tile([r, 0.0, 0.0], (T.size, 1)), atol=1e-12)


def test_the_elastic_tip_motion_is_read_as_its_derivatives():
    omega, a, b = 2 * np.pi * 0.9, 0.02, 0.004
    z = a * np.sin(omega * T)
    twist = b * np.sin(omega * T)
    force, rate = reading(deflection=np.column_stack([0 * z, z]), twist=twist)
    dt = T[1] - T[0]
    bound = omega**4 * a * dt**2  # the central difference's truncation, twice
    np.testing.assert_allclose(inner(force[:, 2] - 9.81), inner(-omega**2 * z), atol=bound)
    np.testing.assert_allclose(inner(rate[:, 1]), inner(b * omega * np.cos(omega * T)),
                               atol=omega**3 * b * dt**2)


def test_a_moving_pose_on_a_rolling_deck_equals_the_inertial_trajectory_differenced():
    """Deck angular velocity, luff, slew and length all vary; the deck's hinge has zero
    acceleration. Integrate the deck's attitude, place the tip in inertial space, difference
    it twice and turn it into the tip frame: the same specific force and rate."""
    deck_rate = np.column_stack([0.05 * np.sin(0.6 * T), 0.03 * np.cos(0.4 * T),
                                 0.02 + 0.01 * np.sin(0.3 * T)])
    luff, slew, length = -0.2 + 0.1 * np.sin(0.2 * T), 0.5 * np.sin(0.1 * T), 20 + 0.2 * T
    dt = T[1] - T[0]
    # Attitude of the deck (body rates): exact exponential steps at the midpoint rates.
    rotation = [scipy.spatial.transform.Rotation.identity()]
    for k in range(T.size - 1):
        midpoint = 0.5 * (deck_rate[k] + deck_rate[k + 1])
        rotation.append(rotation[-1] * scipy.spatial.transform.Rotation.from_rotvec(midpoint * dt))
    deck = np.array([r.as_matrix() for r in rotation])  # deck -> inertial
    axes = np.array([boom_axes(a, b) for a, b in zip(luff, slew)])  # rows: boom axes in deck
    inertial = np.einsum('nij,nj->ni', deck, length[:, None] * axes[:, 1])
    accel = np.gradient(np.gradient(inertial, T, axis=0), T, axis=0)
    expected = np.einsum('nij,nj->ni', axes, np.einsum('nji,nj->ni', deck, accel + [0, 0, 9.81]))
    force, rate = sensors.tip_imu_reading(T, np.einsum('nji,j->ni', deck, [0, 0, 9.81]),
                                          deck_rate, luff, slew, length, np.zeros((T.size, 2)),
                                          np.zeros(T.size))
    np.testing.assert_allclose(inner(force), inner(expected), atol=1e-5)  # 1.7e-6
    # The rate: deck rate plus the joints', against the attitude of the boom differenced.
    boom = np.einsum('nij,nkj->nik', deck, axes)  # columns: boom axes in inertial
    spin = np.einsum('nji,njk->nik', boom, np.gradient(boom, T, axis=0))  # skew(omega)
    np.testing.assert_allclose(inner(rate), inner(np.column_stack(
        [spin[:, 2, 1], spin[:, 0, 2], spin[:, 1, 0]])), atol=1e-6)  # 1.3e-7
