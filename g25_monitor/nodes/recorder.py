"""The all-topic MCAP recorder: every contract topic, inputs and outputs, into a rosbag2 bag.

Each contract topic is subscribed raw: a message's bytes are kept as received, with their
receipt time on the node's clock (sim time under ``use_sim_time``), and written into a new
rosbag2 MCAP bag under ``log_dir`` (:class:`g25_io.mcap.BagLog`) in one batch every
``flush_period_s`` of wall time, the open chunk then handed to the OS: what a kill can lose.
Bags a killed process left behind in ``log_dir`` are repaired first
(:func:`g25_io.mcap.recover_bag`). The fatigue node creates one when ``log_enabled`` is true
and hands it its ``log_*`` parameters.
"""
import dataclasses
import importlib
from pathlib import Path

from rclpy.clock import Clock, ClockType

from g25_io import contract
from g25_io.mcap import BagLog, new_bag_dir, recover_bag
from g25_monitor.nodes.common import qos_profile

MIN_DEPTH = 100
"""Least keep-last depth of the recorder's subscriptions, so that a burst arriving between two
executor turns is kept, not replaced."""


def message_class(type_name):
    """The rclpy message class of 'pkg/msg/Type'."""
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def repair_bags(root, logger):
    """Repair every bag under ``root`` a killed process left; log what was done."""
    for metadata in sorted(Path(root).glob('*/metadata.yaml')):
        try:
            repaired = recover_bag(metadata.parent)
        except (OSError, ValueError, KeyError) as exc:
            logger.error(f'cannot repair log bag {metadata.parent}: {exc}')
            continue
        if repaired:
            logger.warning(f'repaired log bag {metadata.parent} left by a killed process: '
                           f'{", ".join(p.name for p in repaired)}')


class Recorder:
    """Records every contract topic of ``node`` into a new bag under ``log_dir``.

    Parameters
    ----------
    node : the rclpy node that subscribes and runs the flush timer.
    log_dir : folder of the bags, one per start (``~`` expanded; created if missing).
    max_file_bytes, max_file_duration_s : a new file of the bag starts past this size (bytes)
        or span of log time (s).
    chunk_bytes : MCAP chunk size (bytes): a chunk is closed once it passes this.
    flush_period_s : period (s, wall time) of writing the received messages out.
    """

    def __init__(self, node, log_dir, *, max_file_bytes, max_file_duration_s, chunk_bytes,
                 flush_period_s):
        root = Path(log_dir).expanduser()
        root.mkdir(parents=True, exist_ok=True)
        repair_bags(root, node.get_logger())
        self._node = node
        self._pending = []
        """Messages received and not yet written: ``(topic, bytes, receipt time ns)``."""
        subscriptions = []
        for topic in contract.ALL:
            spec = dataclasses.replace(topic.qos, depth=max(topic.qos.depth, MIN_DEPTH))
            subscriptions.append((topic, node.create_subscription(
                message_class(topic.type), topic.name, self._keeper(topic.name),
                qos_profile(spec), raw=True)))
        # The names as the node resolved them (namespace, remapping): the bag's topics.
        self._resolved = {t.name: sub.topic_name for t, sub in subscriptions}
        self._log = BagLog(new_bag_dir(root),
                           [(sub.topic_name, t.type, t.qos) for t, sub in subscriptions],
                           max_file_bytes=max_file_bytes, max_file_duration_s=max_file_duration_s,
                           chunk_bytes=chunk_bytes, flush_period_s=flush_period_s)
        self._timer = node.create_timer(flush_period_s, self.write,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        node.get_logger().info(f'logging every contract topic to {self._log.bag_dir}')

    @property
    def bag_dir(self):
        """The bag being written."""
        return self._log.bag_dir

    @property
    def files(self):
        """Paths of the bag's files so far."""
        return self._log.files

    def _keeper(self, name):
        append, clock = self._pending.append, self._node.get_clock()

        def keep(data):
            append((self._resolved[name], data, clock.now().nanoseconds))
        return keep

    def write(self):
        """Write the messages received since the last call and flush the open chunk."""
        self._log.write_many(self._pending)
        self._pending.clear()
        self._log.flush()

    def close(self):
        """Write what is pending, finish the bag and stop the flush timer."""
        self._node.destroy_timer(self._timer)
        self._log.write_many(self._pending)
        self._pending.clear()
        self._log.close()
