"""The contract's topics: relative name, ROS 2 type and QoS, in one table (no rclpy here).

The nodes turn a :class:`QosSpec` into an rclpy ``QoSProfile``; the MCAP log writes it as the
offered QoS of its channels, so that ``ros2 bag play`` of a log offers what the nodes offered.
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class QosSpec:
    """The QoS of a contract topic: reliability, durability and keep-last depth."""

    reliable: bool
    transient_local: bool
    depth: int


@dataclass(frozen=True)
class Topic:
    """A contract topic: ``name`` relative (so a namespace can be pushed), ``type`` as pkg/msg/T."""

    name: str
    type: str
    qos: QosSpec


SENSOR_DATA = QosSpec(reliable=False, transient_local=False, depth=50)
LATCHED = QosSpec(reliable=True, transient_local=True, depth=1)

DECK_IMU = Topic('deck/imu', 'sensor_msgs/msg/Imu', SENSOR_DATA)
JOINT_COMMANDS = Topic('gangway/joint_commands', 'sensor_msgs/msg/JointState',
                       QosSpec(reliable=True, transient_local=False, depth=10))
WIND = Topic('wind', 'geometry_msgs/msg/Vector3Stamped',
             QosSpec(reliable=True, transient_local=False, depth=10))
TIP_DEFLECTION = Topic('g25/tip_deflection', 'geometry_msgs/msg/Vector3Stamped',
                       QosSpec(reliable=True, transient_local=False, depth=10))
BASE_STRESS = Topic('g25/base_stress', 'geometry_msgs/msg/Vector3Stamped',
                    QosSpec(reliable=True, transient_local=False, depth=100))
DAMAGE = Topic('g25/fatigue/damage', 'std_msgs/msg/Float64', LATCHED)
REMAINING_LIFE = Topic('g25/remaining_life', 'std_msgs/msg/Float64', LATCHED)
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                    QosSpec(reliable=True, transient_local=False, depth=10))

MEASURED_BASE_STRAIN = Topic('g25/measured/base_strain', 'geometry_msgs/msg/Vector3Stamped',
                             SENSOR_DATA)

INPUTS = (DECK_IMU, JOINT_COMMANDS, WIND)
MEASURED_TIP_IMU = Topic('g25/measured/tip_imu', 'sensor_msgs/msg/Imu', SENSOR_DATA)

MEASURED = (MEASURED_BASE_STRAIN, MEASURED_TIP_IMU)
"""The measured response, optional: read from bags for identification (``g25 calibrate``)
and recorded in the MCAP log."""
OUTPUTS = (TIP_DEFLECTION, BASE_STRESS, DAMAGE, REMAINING_LIFE, DIAGNOSTICS)
ALL = INPUTS + MEASURED + OUTPUTS

BASE_FRAME = 'g25_base'
DECK_FRAME = 'deck'
TIP_FRAME = 'g25_tip'
"""Frame of ``g25/measured/tip_imu``: the ``g25_base`` axes carried by the undeformed tip."""
"""Frame of ``deck/imu`` and ``wind``: the transfer deck, equal to ``g25_base`` at slew 0."""
