"""``monitor``: the simulator node and the fatigue node in one process, one executor.

The default way to run the monitor: ``ros2 run g25_monitor monitor --ros-args --params-file
config/monitor.yaml``. Both nodes run on one rclpy EventsExecutor
(:func:`g25_monitor.nodes.common.spin`). SIGINT and SIGTERM end the spin; the fatigue state
is saved and the MCAP log closed on the way out.
"""
import rclpy

from g25_monitor.nodes.common import spin
from g25_monitor.nodes.fatigue_node import FatigueNode
from g25_monitor.nodes.simulator_node import SimulatorNode


def main(args=None):
    rclpy.init(args=args)
    simulator, fatigue = SimulatorNode(), FatigueNode()
    try:
        spin(simulator, fatigue)
    finally:
        fatigue.shutdown()
        simulator.destroy_node()
        fatigue.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
