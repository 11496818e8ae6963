"""The all-topic MCAP recorder: every contract topic, inputs and outputs, into a rosbag2 bag.

Each contract topic is subscribed raw: a message's bytes are kept as received, with their
receipt time on the node's clock (sim time under ``use_sim_time``), and written into a new
rosbag2 MCAP bag under ``log_dir`` (:class:`g25_io.mcap.BagLog`) in one batch every
``flush_period_s`` of wall time, the open chunk then handed to the OS: what a kill can lose.
Bags a killed process left behind in ``log_dir`` are repaired first
(:func:`g25_io.mcap.recover_bag`), but never one that a live process holds: each bag is written
with an flock held on its folder, and a bag is repaired only while that lock can be taken. Of ``/diagnostics`` only the statuses of this monitor's own nodes (the
recorder's node and the simulator node of its namespace) are kept. The inputs' subscriptions
take QoS overrides from parameters, as the simulator node's do. The fatigue node creates one
when ``log_enabled`` is true and hands it its ``log_*`` parameters.
"""
import dataclasses
import fcntl
import importlib
import os
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.serialization import deserialize_message, serialize_message

from g25_io import contract
from g25_io.mcap import BagLog, new_bag_dir, recover_bag
from g25_monitor.nodes.common import qos_overridable, qos_profile

MIN_DEPTH = 100
"""Least keep-last depth of the recorder's subscriptions, so that a burst arriving between two
executor turns is kept, not replaced."""


def message_class(type_name):
    """The rclpy message class of 'pkg/msg/Type'."""
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


class DirLock:
    """An flock on a folder itself (no lock file): exclusive, blocking or not.

    A log bag's folder is locked while a live process writes it; the kernel drops the lock
    when that process dies, so a killed writer's bag becomes repairable at once. The log folder
    is locked (blocking, briefly) while a starting recorder repairs bags and creates and locks
    its own, so no repair can begin on a bag between its creation and its lock."""

    def __init__(self, path, blocking=False):
        self._fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
        except OSError:
            os.close(self._fd)
            raise

    def release(self):
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def repair_bags(root, logger):
    """Repair every bag under ``root`` a killed process left; log what was done. A bag whose
    lock a live process holds is being written and is left alone."""
    for metadata in sorted(Path(root).glob('*/metadata.yaml')):
        try:
            lock = DirLock(metadata.parent)
        except BlockingIOError:
            continue
        try:
            repaired = recover_bag(metadata.parent)
        except (OSError, ValueError, KeyError) as exc:
            logger.error(f'cannot repair log bag {metadata.parent}: {exc}')
            continue
        finally:
            lock.release()
        if repaired:
            logger.warning(f'repaired log bag {metadata.parent} left by a killed process: '
                           f'{", ".join(p.name for p in repaired)}')


class Recorder:
    """Records every contract topic of ``node`` into a new bag under ``log_dir`` (of ``/diagnostics``
    only this monitor's own statuses, :attr:`own_nodes`).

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
        starting = DirLock(root, blocking=True)  # until this recorder's bag is locked
        try:
            repair_bags(root, node.get_logger())
            self._start(node, root, max_file_bytes, max_file_duration_s, chunk_bytes,
                        flush_period_s)
        finally:
            starting.release()
        node.get_logger().info(f'logging every contract topic to {self._log.bag_dir}')

    def _start(self, node, root, max_file_bytes, max_file_duration_s, chunk_bytes,
               flush_period_s):
        self._node = node
        self._pending = []
        """Messages received and not yet written: ``(topic, bytes, receipt time ns)``."""
        namespace = node.get_namespace().rstrip('/')
        self.own_nodes = frozenset({node.get_fully_qualified_name(),
                                    f'{namespace}/simulator_node'})
        """Names of the statuses of ``/diagnostics`` that are logged (this monitor's nodes)."""
        inputs = {t.name for t in contract.INPUTS}
        subscriptions = []
        for topic in contract.ALL:
            spec = dataclasses.replace(topic.qos, depth=max(topic.qos.depth, MIN_DEPTH))
            keep = (self._diagnostics_keeper() if topic.name == contract.DIAGNOSTICS.name
                    else self._keeper(topic.name))
            subscriptions.append((topic, node.create_subscription(
                message_class(topic.type), topic.name, keep, qos_profile(spec), raw=True,
                qos_overriding_options=qos_overridable() if topic.name in inputs else None)))
        # The names as the node resolved them (namespace, remapping): the bag's topics.
        self._resolved = {t.name: sub.topic_name for t, sub in subscriptions}
        self._log = BagLog(new_bag_dir(root),
                           [(sub.topic_name, t.type, t.qos) for t, sub in subscriptions],
                           max_file_bytes=max_file_bytes, max_file_duration_s=max_file_duration_s,
                           chunk_bytes=chunk_bytes, flush_period_s=flush_period_s)
        self._lock = DirLock(self._log.bag_dir)  # held while the bag is written
        self._timer = node.create_timer(flush_period_s, self.write,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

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

    def _diagnostics_keeper(self):
        """Keep only this monitor's own statuses of a ``/diagnostics`` array (the bytes as
        received when all are its own, re-serialized when only some are)."""
        append, clock, own = self._pending.append, self._node.get_clock(), self.own_nodes
        name = contract.DIAGNOSTICS.name

        def keep(data):
            array = deserialize_message(data, DiagnosticArray)
            mine = [s for s in array.status if s.name in own]
            if not mine:
                return
            if len(mine) < len(array.status):
                array.status = mine
                data = serialize_message(array)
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
        self._lock.release()
