"""Crash-safe persistence of a :class:`~g25_fatigue.miner.MinerAccumulator`.

The file is one JSON object ``{"schema_version", "sha256", "state"}``; ``sha256`` is the
digest of the canonical JSON of ``state`` (sorted keys, no spaces), which holds the damage,
cycles and rainflow residue per hot spot, the sample count, the first and last sample times,
the coverage (``gap_s``, ``gap_count`` and the last gaps; a file without them, from before
they existed, loads as having no gaps) and the S-N curve with its parameters; and, once a
measured response has been counted beside the model's, ``state["measured"]``: the state of
that second accumulator, alike (a file without it, from before, loads with no measured part).
Floats are written by ``repr`` and so come back bit-identical.

Saving is atomic: the JSON is written to ``<name>.tmp`` in the same directory, flushed and
fsync'ed, renamed over the file with ``os.replace`` and the directory is fsync'ed; a crash at
any moment leaves either the old file or the new one, and so does a save that fails (a full
or read-only disk: the temporary file is removed and the error raised). Loading refuses a file that is not
valid JSON, fails its checksum, is truncated, has another schema version or another S-N
curve: the file is moved aside to ``<name>.corrupt-<UTC time>`` (or ``.mismatch-<UTC time>``)
and a :class:`StateFileError` naming it is raised. Nothing here resets the damage; the caller
decides what to do.

Checkpoint policy (:class:`Checkpointer`): save whenever at least ``interval_s`` of stream
time has passed since the last save, and on shutdown. A crash then loses at most the samples
of the last ``interval_s`` of stream time (plus one chunk).

Ownership (:class:`StateLock`): one process at a time holds a state file, by an exclusive
``flock`` on ``<name>.lock`` beside it, held until the process ends (the kernel releases it
when the process dies, so a killed holder never blocks a restart).
"""
from datetime import datetime, timezone
import fcntl
import hashlib
import json
import os
from pathlib import Path

from g25_fatigue.miner import MinerAccumulator

SCHEMA_VERSION = 1


class StateFileError(ValueError):
    """A state file is corrupt or does not match; it has been moved to ``moved_to``."""

    def __init__(self, message, path, moved_to):
        super().__init__(message)
        self.path = path
        self.moved_to = moved_to


def _canonical(state):
    return json.dumps(state, sort_keys=True, separators=(',', ':'), allow_nan=False)


def _fsync_directory(directory):
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def save_state(path, accumulator, measured=None):
    """Write the accumulator's state to ``path`` atomically (write, fsync, rename, fsync dir).

    Parameters
    ----------
    path : str or Path
        State file; its directory must exist. A file already there is replaced only once the
        new one is complete on disk.
    accumulator : MinerAccumulator
    measured : MinerAccumulator or None
        The measured response's accumulator, saved beside it (``state["measured"]``).
    """
    path = Path(path)
    state = accumulator.state()
    if measured is not None:
        state['measured'] = measured.state()
    document = {'schema_version': SCHEMA_VERSION,
                'sha256': hashlib.sha256(_canonical(state).encode()).hexdigest(),
                'state': state}
    temporary = path.with_name(path.name + '.tmp')
    text = json.dumps(document, allow_nan=False)
    try:
        with open(temporary, 'w', encoding='utf-8') as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
    except OSError:
        # A full disk: free what the partial file took, so the next try has the room.
        temporary.unlink(missing_ok=True)
        raise
    os.replace(temporary, path)
    _fsync_directory(path.parent)


def _move_aside(path, reason):
    stamp = datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%S.%fZ')
    target = path.with_name(f'{path.name}.{reason}-{stamp}')
    os.replace(path, target)
    _fsync_directory(path.parent)
    return target


def load_state(path, curve, max_gap_s=5.0):
    """The model's accumulator of :func:`load_states` (the measured part, if any, left)."""
    return load_states(path, curve, max_gap_s)[0]


def load_states(path, curve, max_gap_s=5.0):
    """Restore the accumulators saved in ``path``, which must be for ``curve``.

    Parameters
    ----------
    path : str or Path
        State file written by :func:`save_state`.
    curve : g25_fatigue.sn_curve.SNCurve
        The curve the caller is configured with; the file must hold the same curve and
        parameters.
    max_gap_s : float
        Gap threshold of the restored accumulator (:class:`MinerAccumulator`).

    Returns
    -------
    (MinerAccumulator, MinerAccumulator or None)
        The model's, and the measured response's (None in a file without it).

    Raises
    ------
    FileNotFoundError
        If there is no file (a first start).
    StateFileError
        If the file is corrupt (not JSON, checksum failed, truncated, malformed) or
        mismatched (another schema version, another curve). The file has then been moved
        aside; the message names both paths.
    """
    path = Path(path)
    raw = path.read_bytes()
    try:
        document = json.loads(raw.decode('utf-8'))
        state = document['state']
        version = document['schema_version']
        intact = hashlib.sha256(_canonical(state).encode()).hexdigest() == document['sha256']
    except (ValueError, KeyError, TypeError) as exc:
        problem, reason = f'not a valid state file ({exc})', 'corrupt'
    else:
        if not intact:
            problem, reason = 'checksum failed', 'corrupt'
        elif version != SCHEMA_VERSION:
            problem, reason = f'schema version {version}, expected {SCHEMA_VERSION}', 'mismatch'
        elif state.get('curve') != curve.to_dict():
            problem = f'saved for S-N curve {state.get("curve")}, configured {curve.to_dict()}'
            reason = 'mismatch'
        else:
            try:
                measured = state.get('measured')
                if measured is not None and measured.get('curve') != state['curve']:
                    raise ValueError('the measured part is for another S-N curve')
                return (MinerAccumulator.from_state(state, max_gap_s),
                        None if measured is None else
                        MinerAccumulator.from_state(measured, max_gap_s))
            except (ValueError, KeyError, TypeError, IndexError, AttributeError) as exc:
                problem, reason = f'malformed state ({exc})', 'corrupt'
    moved_to = _move_aside(path, reason)
    raise StateFileError(f'fatigue state file {path}: {problem}; moved aside to {moved_to}',
                         path, moved_to)


class Checkpointer:
    """The checkpoint policy: save every ``interval_s`` of stream time, and on demand.

    Parameters
    ----------
    path : str or Path
        State file.
    interval_s : float
        Stream time (s, from the sample stamps) between checkpoints.
    """

    def __init__(self, path, interval_s=10.0):
        if not interval_s > 0:
            raise ValueError(f'checkpoint interval must be > 0 s, got {interval_s}')
        self.path = Path(path)
        self.interval_s = float(interval_s)
        self._tried_at_s = None

    def due(self, accumulator, time_s):
        """Whether a sample at ``time_s`` makes a save due once pushed: ``interval_s`` since the
        last save, before the first save since the accumulator's first sample. True while the
        accumulator has no sample (its first sample starts the interval)."""
        if accumulator.start_time_s is None:
            return True
        since = self._tried_at_s if self._tried_at_s is not None else accumulator.start_time_s
        return time_s - since >= self.interval_s

    def maybe_save(self, accumulator, measured=None):
        """Save if ``interval_s`` of stream time has passed since the last save; return whether.

        Before the first save the interval runs from the accumulator's first sample; the
        measured accumulator, if any, is saved with it (:func:`save_state`).
        """
        if accumulator.last_time_s is None or not self.due(accumulator, accumulator.last_time_s):
            return False
        self.save(accumulator, measured)
        return True

    def save(self, accumulator, measured=None):
        """Save now (e.g. on shutdown) and restart the interval; return True.

        Raises
        ------
        OSError
            If the file cannot be written (full, read-only...); the last good file is kept.
            The interval restarts all the same, so a full disk is tried once per interval
            rather than at every sample.
        """
        self._tried_at_s = accumulator.last_time_s
        save_state(self.path, accumulator, measured)
        return True


class StateLocked(RuntimeError):
    """Another process holds the state file; ``holder`` is what it wrote in the lock file."""

    def __init__(self, path, holder):
        super().__init__(f'fatigue state file {path} is held by another process '
                         f'({holder or "holder unknown"})')
        self.path = path
        self.holder = holder


class StateLock:
    """An exclusive lock on a state file for this process's life: ``flock`` on
    ``<state file>.lock``, in which the holder is written (best effort: a full disk leaves it
    empty, and the lock holds all the same).

    Parameters
    ----------
    path : str or Path
        State file; its directory must exist.
    holder : str
        Who holds it, written into the lock file (e.g. process id and node name).

    Raises
    ------
    StateLocked
        If another process holds it.
    OSError
        If the lock file cannot be opened.
    """

    def __init__(self, path, holder):
        self.path = Path(str(path) + '.lock')
        # Opened without truncating: the holder's text must survive our failed attempt.
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            text = self.path.read_text(encoding='utf-8', errors='replace').strip()
            os.close(self._fd)
            raise StateLocked(Path(path), text) from None
        try:
            os.ftruncate(self._fd, 0)
            os.write(self._fd, holder.encode())
        except OSError:
            pass  # a full disk: the lock is what protects the file, the text only informs

    def release(self):
        os.close(self._fd)
