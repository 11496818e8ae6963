"""``monitor``: the simulator node and the fatigue node in one process, one executor.

The default way to run the monitor: ``ros2 run g25_monitor monitor --ros-args --params-file
config/monitor.yaml``. Both nodes run on one rclpy EventsExecutor
(:func:`g25_monitor.nodes.common.spin`). The fatigue node takes the simulator node's base
stress as it is published, in the process (:meth:`FatigueNode.take_stress_from`): none is
lost on the way, however busy the process; ``g25/base_stress`` is still published. SIGINT
and SIGTERM end the spin (exit status 0, also during start-up); the fatigue state is saved
and the MCAP log closed on the way out. A bad start-up parameter is one FATAL log line and
exit status 2 (:class:`g25_monitor.nodes.common.ParameterError`).
"""
from g25_monitor.nodes.common import run
from g25_monitor.nodes.fatigue_node import FatigueNode
from g25_monitor.nodes.simulator_node import SimulatorNode


def main(args=None):
    run([SimulatorNode, FatigueNode], args,
        connect=lambda simulator, fatigue: fatigue.take_stress_from(simulator))


if __name__ == '__main__':
    main()
