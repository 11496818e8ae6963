"""The nodes' throttled logging (:class:`g25_monitor.nodes.common.LogThrottle`): once per
period per key, with the count held back. (It decides before calling the logger: rclpy's own
throttle looks up the caller's frame on every call, and a flood of refused deck samples cost
0.75 ms each, 0.20 ms with this; ``docs/OPERATIONS.md`` §6.)"""
import time

from g25_monitor.nodes.common import LogThrottle


class Lines:
    """A logger that keeps what it is given, by level."""

    def __init__(self):
        self.lines = []

    def warning(self, message):
        self.lines.append(('warning', message))

    def error(self, message):
        self.lines.append(('error', message))


def test_once_per_period_per_key_with_the_count_held_back():
    lines = Lines()
    throttle = LogThrottle(lines)
    for i in range(5):
        throttle.log('deck/imu', 'warning', f'refused {i}', 0.2)
    throttle.log('error', 'error', 'boom', 0.2)
    assert lines.lines == [('warning', 'refused 0'), ('error', 'boom')]
    time.sleep(0.25)
    throttle.log('deck/imu', 'warning', 'refused 5', 0.2)
    assert lines.lines[-1] == ('warning', 'refused 5 (4 more since the last such message)')
    throttle.log('deck/imu', 'warning', 'refused 6', 0.2)
    assert len(lines.lines) == 3

