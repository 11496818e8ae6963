"""The node-path baseline of ``bench/node_latency.py``: the least a node on these topics does.

A minimal rclpy node in the style of ros2/examples (minimal subscriber and publisher): it
subscribes the contract's inputs with the monitor's QoS, and for each deck sample publishes a
tip deflection and a base stress stamped as the sample, with no simulation. It times its deck
callback as the simulator node does and writes the times (s, one per line) to the parameter
``times_path`` when stopped (SIGINT).

    python bench/minimal_relay.py --ros-args -p times_path:=FILE
"""
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from geometry_msgs.msg import Vector3Stamped  # noqa: E402
import rclpy  # noqa: E402
from rcl_interfaces.msg import ParameterDescriptor  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402

from g25_io import contract  # noqa: E402
from g25_monitor.nodes.common import qos_profile  # noqa: E402


class MinimalRelay(Node):

    def __init__(self):
        super().__init__('simulator_node')
        self.declare_parameter('times_path', '', ParameterDescriptor(
            description='file for the deck callback times (s), written when stopped'))
        self.times = []
        self.tip_pub = self.create_publisher(Vector3Stamped, contract.TIP_DEFLECTION.name,
                                             qos_profile(contract.TIP_DEFLECTION.qos))
        self.stress_pub = self.create_publisher(Vector3Stamped, contract.BASE_STRESS.name,
                                                qos_profile(contract.BASE_STRESS.qos))
        self.create_subscription(Imu, contract.DECK_IMU.name, self.on_imu,
                                 qos_profile(contract.DECK_IMU.qos))
        self.create_subscription(JointState, contract.JOINT_COMMANDS.name, lambda msg: None,
                                 qos_profile(contract.JOINT_COMMANDS.qos))
        self.create_subscription(Vector3Stamped, contract.WIND.name, lambda msg: None,
                                 qos_profile(contract.WIND.qos))

    def on_imu(self, msg):
        start = time.perf_counter()
        out = Vector3Stamped()
        out.header.stamp, out.header.frame_id = msg.header.stamp, contract.BASE_FRAME
        out.vector.x, out.vector.z = msg.linear_acceleration.x, msg.linear_acceleration.z
        self.tip_pub.publish(out)
        self.stress_pub.publish(out)
        self.times.append(time.perf_counter() - start)


def main():
    rclpy.init()
    node = MinimalRelay()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):  # SIGINT
        pass
    path = node.get_parameter('times_path').value
    if path:
        Path(path).write_text(''.join(f'{t!r}\n' for t in node.times))
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
