"""Bag decode speed: the numpy reader of g25_io.bags (g25_io.cdr) against rosbags' deserialize_cdr.

Generates a one-hour compensated sea trial (200 Hz IMU, 20 Hz joints, 10 Hz wind) in a
temporary directory, in MCAP and sqlite3 storage, and reports in the same run
- the rosbags reference: raw read by ``rosbags.rosbag2.Reader`` plus ``deserialize_cdr`` of
  every message (messages/s),
- ``bags.read_bag``: the whole read, record scan + numpy decode + checks (messages/s),
- the ratio and the real-time factor of the read for the 200 Hz deck motion.

Usage: ``python bench/bag_decode.py [--duration S]``
"""
import argparse
import tempfile
import time
from pathlib import Path

from rosbags.rosbag2 import Reader

from g25_io import bags, seatrial
from g25_io.mcap import TYPESTORE


def rosbags_decode(path):
    """Messages of a bag decoded by rosbags (Reader + deserialize_cdr); the message count."""
    count = 0
    with Reader(path) as reader:
        for conn, _, raw in reader.messages():
            TYPESTORE.deserialize_cdr(raw, conn.msgtype)
            count += 1
    return count


def timed(func, *args):
    start = time.perf_counter()
    result = func(*args)
    return result, time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=3600.0, help='record length (s)')
    args = parser.parse_args()
    spec = seatrial.TrialSpec(duration_s=args.duration, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        for storage in ('mcap', 'sqlite3'):
            path = Path(tmp) / storage
            _, made = timed(seatrial.write_trial, path, spec, storage)
            size = sum(f.stat().st_size for f in path.iterdir()) / 1e6
            count, t_ref = timed(rosbags_decode, path)
            data, t_np = timed(bags.read_bag, path)
            assert sum(data.messages.values()) == count and not data.warnings
            print(f'{storage:8s} {args.duration:.0f} s, {count} messages, {size:.1f} MB '
                  f'(generated in {made:.1f} s)')
            print(f'  rosbags Reader + deserialize_cdr: {count / t_ref:12,.0f} msg/s '
                  f'({t_ref:.2f} s, {args.duration / t_ref:6.0f}x real time)')
            print(f'  bags.read_bag (numpy):           {count / t_np:12,.0f} msg/s '
                  f'({t_np:.2f} s, {args.duration / t_np:6.0f}x real time)')
            print(f'  ratio: {t_ref / t_np:.1f}x')


if __name__ == '__main__':
    main()
