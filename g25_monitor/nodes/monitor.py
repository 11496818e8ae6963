"""``monitor``: the simulator node and the fatigue node in one process, one executor.

The default way to run the monitor: ``ros2 run g25_monitor monitor --ros-args --params-file
config/monitor.yaml``. Both nodes run on one rclpy EventsExecutor
(:func:`g25_monitor.nodes.common.spin`). SIGINT and SIGTERM end the spin (exit status 0, also
during start-up); the fatigue state is saved and the MCAP log closed on the way out. A bad
start-up parameter is one FATAL log line and exit status 2
(:class:`g25_monitor.nodes.common.ParameterError`).
"""
import rclpy

from g25_monitor.nodes.common import ParameterError, spin
from g25_monitor.nodes.fatigue_node import FatigueNode
from g25_monitor.nodes.simulator_node import SimulatorNode


def main(args=None):
    rclpy.init(args=args)
    simulator = fatigue = None
    try:
        try:
            simulator = SimulatorNode()
            fatigue = FatigueNode()
        except ParameterError:
            raise
        except Exception:
            if rclpy.ok():
                raise
            return  # SIGINT or SIGTERM while starting: the context was shut down under us
        try:
            spin(simulator, fatigue)
        finally:
            fatigue.shutdown()
    finally:
        for node in (simulator, fatigue):
            if node is not None:
                node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
