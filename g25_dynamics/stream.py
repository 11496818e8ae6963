"""The stream rule: which inputs of one gangway apply, in which order, and where a record ends.

The simulator node (one message at a time) and ``g25 replay`` (a bag at a time) both push
their inputs, in the order they arrived, through :class:`GangwayStream`; so they give the same
outputs from the same arrivals, whatever the batch size. The rule (docs/INTERFACE.md):

1. *Admission* (:func:`g25_dynamics.inputs.admit`): an input is applied whole or refused
   whole with one reason; deck samples must come after the last accepted deck stamp (a
   repeated deck stamp is refused as ``stamp_backwards``), joint commands and wind not
   before their own last accepted stamp. A refused input changes nothing.
2. *Order*: a deck sample is applied once an input stamped ``reorder_window_s`` after it
   has arrived (0: at once; :meth:`GangwayStream.flush` applies the rest). A joint command or
   wind sample takes effect at its stamp: it is held until the first deck sample stamped at
   or after it that is applied after its arrival (at equal stamps: joint commands, then wind,
   then in arrival order), and the record advances to its stamp first (the deck reading held
   from the last sample, so a command inside a gap of the deck takes effect where it was
   stamped; the drives time their commands by it). So inputs that arrive late by less than the
   window still apply in stamp order; one that arrives after the deck has passed its stamp is
   applied before the next deck sample and counted ``late``, and the window then grows to
   ``reorder_window_s`` plus its lag behind the newest stamp, up to ``max_reorder_window_s``,
   so that inputs lagging as that one did apply in stamp order from then on (a node that
   falls behind takes a topic's oldest queued sample: each topic then lags by its queue's
   depth, seconds for a 20 Hz topic against half a second for the deck).
3. *Records*: a deck sample more than ``max_gap_s`` after the previous accepted one starts a
   new record, as does the first: the dynamics restart from the static equilibrium at the
   pose commanded so far (the joints at their targets, the wind and efforts in force, the
   deck as that sample reads it), on a clock that counts from that sample. A joint that its
   last two commands move (at the rate of their difference, the later one at most two of
   their intervals before the record starts) starts in the settled motion of its drive
   following them (:func:`g25_dynamics.joints.tracking_state`), not at rest: a drive
   started at rest under a moving command would catch up at full torque, a load the gangway
   never felt. The first record waits for the first two joint commands and for the
   commands to be current, the newest within ``reorder_window_s`` of the newest deck sample
   (at most ``max_gap_s`` of stamp time; then it starts with what came, at the initial pose
   if nothing did), and starts at the first deck sample stamped at or after the first
   command, at its pose: no pose is known before it, so earlier deck samples are passed over
   (counted in ``unposed``; the fatigue state counts their time as not covered). Time
   inside a record is integer nanoseconds from its first sample, so the outputs depend on
   stamps only through their differences.
"""
from collections import namedtuple

import numpy as np

from g25_dynamics import inputs, kernel
from g25_dynamics.joints import JOINT_NAMES
from g25_dynamics.simulator import Simulator

PushResult = namedtuple('PushResult', ['codes', 'columns', 'late', 'stamp_ns', 'outputs',
                                       'record_start'])
"""What :meth:`GangwayStream.push` did: per input row the reason code (0 accepted, else
``inputs.REASONS[code - 1]``), the column at fault and whether it came late (after the deck
passed its stamp); per deck sample applied its stamp (int ns), its outputs (m, 9)
(:meth:`g25_dynamics.simulator.Response.of`) and whether it started a record."""

_NONE = np.iinfo(np.int64).min

def _spread(at, values, fill):
    """``values`` placed at rows ``at`` (increasing) of an array ``fill`` elsewhere."""
    out = np.full((int(at[-1]) + 1,) + values.shape[1:], fill, dtype=values.dtype)
    out[at] = values
    return out


def _release_order(kinds, stamps_ns, arrivals, release, deck_ns, deck_arrivals):
    """Joint and wind rows released before deck samples (``release``: the index of the deck
    sample each goes before) merged with the deck samples: (kinds, stamps, order). Per deck
    sample, the inputs it releases by stamp, joints before wind, by arrival; then the deck
    sample itself."""
    kind = np.concatenate([kinds, np.full(deck_ns.size, kernel.DECK)])
    stamp = np.concatenate([stamps_ns, deck_ns])
    group = np.concatenate([release, np.arange(deck_ns.size)])
    arrival = np.concatenate([arrivals, deck_arrivals])
    order = np.lexsort((arrival, kind == kernel.WIND, stamp, kind == kernel.DECK, group))
    return kind, stamp, order


class GangwayStream:
    """One gangway's inputs under the stream rule.

    Parameters
    ----------
    params : g25_dynamics.params.GangwayParams
    config : g25_dynamics.simulator.SimulatorConfig
    initial_joints : dict
        Pose before the first joint command: ``{'luff': rad, 'slew': rad, 'telescope': m}``.
    constant_wind : sequence of 3 float
        Wind (m/s in ``deck``) until the first wind sample.
    max_gap_s : float
        A longer interval between accepted deck samples ends a record (s).
    max_future_s : float
        An input stamped this much after the clock given with it is refused (s).
    reorder_window_s : float
        A deck sample waits for an input stamped this much later before it is applied (s).
    max_reorder_window_s : float, optional
        After a push that applied an input late, the window grows to ``reorder_window_s``
        plus its lag behind the newest stamp at its arrival, up to this (s); default
        ``reorder_window_s`` (a fixed window). A batch grows it once, after it: pushed one
        at a time (the node), the window follows each late arrival.
    step_origin_ns : int, optional
        The first record's clock starts up to one internal step before its first deck sample,
        at a whole number of steps from this stamp: its steps fall where those of a record
        started at this stamp fall. A stream that joins another's record midway (a warm-up,
        ``g25 fleet``) then converges to it; on another step grid it would stay apart by the
        step's discretization (1e-2 of the vertical stress at 2.5 ms, more of the lateral,
        VALIDATION §9). Default: at the first deck sample, as every later record.
    """

    def __init__(self, params, config, initial_joints, constant_wind=(0.0, 0.0, 0.0),
                 max_gap_s=5.0, max_future_s=5.0, reorder_window_s=0.0,
                 max_reorder_window_s=None, step_origin_ns=None):
        self.params, self.config = params, config
        self.step_origin_ns = step_origin_ns
        self.step_ns = int(round(config.time_step_s * 1e9))
        self.bounds = inputs.input_bounds(params)
        self.max_gap_ns = int(round(max_gap_s * 1e9))
        self.max_future_ns = int(round(max_future_s * 1e9))
        self.window_ns = self.base_window_ns = int(round(reorder_window_s * 1e9))
        self.max_window_ns = max(self.window_ns, int(round(
            (reorder_window_s if max_reorder_window_s is None else max_reorder_window_s) * 1e9)))
        self.newest_ns = _NONE
        """The latest stamp accepted of any input (int ns)."""
        self.applied_ns = _NONE
        """Stamp of the last deck sample applied (int ns)."""
        self._waiting = (np.zeros(0, np.int64), np.zeros((0, kernel.ROW)), np.zeros(0, bool))
        """Admitted deck samples not yet applied (the reorder window): stamp, row, whether
        it starts a record."""
        self.last_ns = inputs.last_stamps()
        """Last accepted stamp (int ns) per input kind."""
        self.simulator = Simulator(params, config, initial_joints, wind=constant_wind)
        """The current record's simulator; before the first deck sample, the pose held."""
        self.origin_ns = None
        """Stamp of the current record's first deck sample (int ns); None before it."""
        self.records = 0
        self.unposed = 0
        """Deck samples passed over before the first joint command (no pose known yet)."""
        self._commands = (np.full((2, 3), _NONE), np.zeros((2, 3)))
        """Per joint the last two commands applied that name it: stamps (int ns, oldest
        first; _NONE where none) and positions (rad, m)."""
        self._joint_commands = 0
        """Joint commands accepted so far, counted up to 2 (the first record waits for two)."""
        self._held = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64),
                      np.zeros((0, kernel.ROW)))
        """Admitted joint commands and wind samples not yet applied: arrival sequence (< 0,
        before the next push), stamp (ns), kind, row."""

    @property
    def waiting(self):
        """Deck samples admitted and not yet applied (the reorder window)."""
        return int(self._waiting[0].size)

    @property
    def started(self):
        """Whether a deck sample has been applied (a record is running)."""
        return self.origin_ns is not None

    def push(self, kinds, stamps_ns, rows, preset=None, clock_ns=None):
        """Apply input rows in arrival order; returns a :class:`PushResult`.

        ``kinds`` are ``kernel.DECK``, ``JOINTS`` or ``WIND``, ``stamps_ns`` int64 header
        stamps, ``rows`` as :data:`g25_dynamics.kernel.ROW` (``inputs.deck_row`` and its
        kin). ``preset`` (optional int codes) refuses rows already found malformed or naming
        an unknown joint where they were decoded. ``clock_ns`` (optional, int ns, one or one
        per row) is the clock at arrival: ROS time in a node, the log time in a replay; a row
        stamped more than ``max_future_s`` after it is refused (stamp_future).
        """
        kinds = np.asarray(kinds, dtype=np.int64).reshape(-1)
        stamps_ns = np.asarray(stamps_ns, dtype=np.int64).reshape(-1)
        rows = np.ascontiguousarray(rows, dtype=float).reshape(kinds.size, kernel.ROW)
        codes = np.zeros(kinds.size, np.int64)
        columns = np.full(kinds.size, -1, np.int64)
        previous_ns = self.last_ns.copy()  # admission moves last_ns on
        previous_deck_ns = int(previous_ns[kernel.DECK])
        commands_before = self._joint_commands
        latest = None
        if clock_ns is not None:
            latest = np.empty(kinds.size, np.int64)
            latest[:] = np.asarray(clock_ns, np.int64) + self.max_future_ns
        if preset is None:
            inputs.admit(kinds, stamps_ns, rows, self.last_ns, self.bounds.joint_low,
                         self.bounds.joint_high, codes, columns, latest)
        else:  # rows refused where they were decoded are not admitted
            codes[:] = preset
            fresh = np.flatnonzero(codes == 0)
            fresh_codes, fresh_columns = codes[fresh], columns[fresh]
            inputs.admit(kinds[fresh], stamps_ns[fresh], rows[fresh], self.last_ns,
                         self.bounds.joint_low, self.bounds.joint_high, fresh_codes,
                         fresh_columns, None if latest is None else latest[fresh])
            codes[fresh], columns[fresh] = fresh_codes, fresh_columns
        accepted = codes == 0
        self._joint_commands = min(2, commands_before + int(np.count_nonzero(
            accepted & (kinds == kernel.JOINTS))))
        if (kinds.size == 1 and accepted[0] and kinds[0] == kernel.DECK and self.started
                and not self.window_ns and not self._held[0].size
                and stamps_ns[0] - previous_deck_ns <= self.max_gap_ns):
            # One deck sample, nothing held or waiting: the rule's order is the sample alone.
            self.newest_ns = self.applied_ns = max(self.newest_ns, int(stamps_ns[0]))
            return PushResult(codes, columns, np.zeros(1, bool), stamps_ns,
                              self._run_deck(stamps_ns, rows), np.zeros(1, bool))
        if (kinds.size == 1 and accepted[0] and self.started and self.window_ns
                and not self._waiting[2].any()
                and (kinds[0] != kernel.DECK
                     or stamps_ns[0] - previous_deck_ns <= self.max_gap_ns)):
            return self._apply_one(int(kinds[0]), int(stamps_ns[0]), rows, codes, columns)
        return self._apply(kinds, stamps_ns, rows, codes, columns, previous_ns,
                           commands_before=commands_before)

    def flush(self):
        """Apply every deck sample still waiting in the reorder window (the end of a bag, a
        node's input gone quiet); returns the :class:`PushResult` of no input rows."""
        empty = np.zeros(0, np.int64)
        return self._apply(empty, empty, np.zeros((0, kernel.ROW)), empty, empty,
                           self.last_ns, flush=True, commands_before=2)

    def _apply(self, kinds, stamps_ns, rows, codes, columns, previous_ns, flush=False,
               commands_before=2):
        """Rules 2 and 3 for admitted rows (``codes`` 0) in arrival order 0..n-1;
        ``previous_ns``: the last accepted stamp per kind before these rows;
        ``commands_before``: joint commands accepted before these rows (counted up to 2)."""
        previous_deck_ns = int(previous_ns[kernel.DECK])
        n = kinds.size
        accepted = codes == 0
        decks = np.flatnonzero(accepted & (kinds == kernel.DECK))
        others = np.flatnonzero(accepted & (kinds != kernel.DECK))
        # Deck samples: the waiting ones (arrived before: position -1) then the new ones.
        wait_ns, wait_rows, wait_start = self._waiting
        new_ns = stamps_ns[decks]
        starts = np.diff(new_ns, prepend=previous_deck_ns) > self.max_gap_ns
        if decks.size and (not self.started and not wait_ns.size
                           or previous_deck_ns == _NONE):
            starts[0] = True
        deck_ns = np.concatenate([wait_ns, new_ns])
        deck_rows = np.concatenate([wait_rows, rows[decks]])
        deck_start = np.concatenate([wait_start, starts])
        arrived = np.concatenate([np.full(wait_ns.size, -1), decks])
        # The newest stamp after each arrival; a deck sample is applied at the first arrival
        # that brings an input stamped a window after it (both increase along the arrivals).
        newest = np.maximum.accumulate(np.concatenate(
            [[self.newest_ns], np.where(accepted, stamps_ns, _NONE)]))[1:]
        due = np.maximum(arrived, np.searchsorted(newest, deck_ns + self.window_ns))
        if not self.started and deck_ns.size:
            # The pose is unknown until the first joint command and its motion until the
            # second; and commands that lag the deck by more than the window (a reader just
            # matched gets its first ones in a burst) would apply late, the drives chasing
            # them. So the first record waits for two commands and for the commands to be
            # current (within the window of the newest deck sample), or for max_gap_s.
            joint = accepted & (kinds == kernel.JOINTS)
            deck = accepted & (kinds == kernel.DECK)
            newest_joint = np.maximum.accumulate(np.concatenate(
                [[previous_ns[kernel.JOINTS]], np.where(joint, stamps_ns, _NONE)]))[1:]
            newest_deck = np.maximum.accumulate(np.concatenate(
                [[previous_deck_ns], np.where(deck, stamps_ns, _NONE)]))[1:]
            ready = np.flatnonzero((commands_before + np.cumsum(joint) >= 2)
                                   & (newest_joint >= newest_deck - self.window_ns))
            arrival = ready[0] if ready.size else n
            due = np.maximum(due, min(arrival, np.searchsorted(
                newest, deck_ns[0] + self.max_gap_ns)))
        if flush:
            due[:] = 0
        applied = due < max(n, 1)
        unposed = np.zeros_like(applied)
        held_joints = np.concatenate([self._held[1][self._held[2] == kernel.JOINTS],
                                      stamps_ns[others][kinds[others] == kernel.JOINTS]])
        if not self.started and applied.any() and held_joints.size:
            # No pose is known before the first joint command: the deck samples stamped
            # before it are passed over (counted, and not covered), and the first record
            # starts at the first one at or after it, at its pose and in its motion.
            unposed = applied & (deck_ns < held_joints.min())
            applied &= ~unposed
            if applied.any():
                deck_start[np.flatnonzero(applied)[0]] = True
            self.unposed += int(np.count_nonzero(unposed))
        wait = ~applied & ~unposed
        self._waiting = (deck_ns[wait], deck_rows[wait], deck_start[wait])
        if n:
            self.newest_ns = max(self.newest_ns, int(newest[-1]))
        run_ns, run_due = deck_ns[applied], due[applied]
        # Joint commands and wind: released before the first deck sample applied after
        # their arrival and stamped at or after them (both sets are suffixes of the run).
        seq, held_ns, held_kinds, held_rows = self._held
        seq = np.concatenate([seq, others])
        held_ns = np.concatenate([held_ns, stamps_ns[others]])
        held_kinds = np.concatenate([held_kinds, kinds[others]])
        held_rows = np.concatenate([held_rows, rows[others]])
        release = np.maximum(np.searchsorted(run_due, seq, side='left'),
                             np.searchsorted(run_ns, held_ns, side='left'))
        # Late: the deck had already passed its stamp when it arrived.
        before = np.searchsorted(run_due, others, side='left')
        passed = np.concatenate([[self.applied_ns], run_ns])[before]
        late = np.zeros(n, bool)
        late[others] = stamps_ns[others] <= passed
        if late.any():  # to the given window plus how far they lagged the newest stamp
            lag = int(np.max(newest[late] - stamps_ns[late]))
            self.window_ns = min(self.max_window_ns, max(self.window_ns,
                                                         self.base_window_ns + lag))
        keep = release >= run_ns.size
        self._held = (seq[keep] - n, held_ns[keep], held_kinds[keep], held_rows[keep])
        go = ~keep
        kind, stamp, order = _release_order(held_kinds[go], held_ns[go], seq[go], release[go],
                                            run_ns, run_due)
        if run_ns.size and not self.started and (held_kinds == kernel.JOINTS).any():
            # The first record starts at the first joint command's pose and in the motion
            # of the first two (the second may be stamped after its first deck sample).
            joints = np.flatnonzero(held_kinds == kernel.JOINTS)
            joints = joints[np.argsort(seq[joints], kind='stable')]
            self.simulator.run_rows(np.zeros(1), np.array([kernel.JOINTS]),
                                    held_rows[joints[:1]])
            # Its motion: from the first two (by arrival, so in stamp order).
            self._remember(held_ns[joints[:2]], held_rows[joints[:2]])
        outputs = self._run(kind[order], stamp[order],
                            np.concatenate([held_rows[go], deck_rows[applied]])[order],
                            deck_start[applied])
        if run_ns.size:
            self.applied_ns = int(run_ns[-1])
        return PushResult(codes, columns, late, run_ns, outputs, deck_start[applied])

    def _apply_one(self, kind, stamp, rows, codes, columns):
        """:meth:`_apply` for one admitted row of a running record with a reorder window and
        no record start waiting (the node's steady state), in fewer array operations: the
        same rule (``test_stream.py`` checks it against whole pushes)."""
        self.newest_ns = newest = max(self.newest_ns, stamp)
        wait_ns, wait_rows, wait_start = self._waiting
        seq, held_ns, held_kinds, held_rows = self._held
        late = False
        if kind == kernel.DECK:
            wait_ns, wait_rows = np.append(wait_ns, stamp), np.concatenate([wait_rows, rows])
            wait_start = np.append(wait_start, False)
        else:
            late = stamp <= self.applied_ns  # the deck had passed its stamp
            seq, held_ns = np.append(seq, 0), np.append(held_ns, stamp)
            held_kinds, held_rows = np.append(held_kinds, kind), np.concatenate([held_rows, rows])
        # Applied: the deck samples a window before the newest stamp (stamps increase).
        k = int(np.searchsorted(wait_ns, newest - self.window_ns, side='right'))
        if late:  # the window grows after the push, as in _apply
            self.window_ns = min(self.max_window_ns, max(self.window_ns,
                                                         self.base_window_ns + newest - stamp))
        self._waiting = (wait_ns[k:], wait_rows[k:], wait_start[k:])
        run_ns = wait_ns[:k]
        release = np.searchsorted(run_ns, held_ns, side='left')
        keep = release >= k
        self._held = (seq[keep] - 1, held_ns[keep], held_kinds[keep], held_rows[keep])
        if k == 0:
            return PushResult(codes, columns, np.array([late]), run_ns,
                              np.empty((0, kernel.OUTPUTS)), np.zeros(0, bool))
        go = ~keep
        if go.any():
            kind_all, stamp_all, order = _release_order(
                held_kinds[go], held_ns[go], seq[go], release[go], run_ns, np.zeros(k, np.int64))
            outputs = self._run(kind_all[order], stamp_all[order],
                                np.concatenate([held_rows[go], wait_rows[:k]])[order],
                                np.zeros(k, bool))
        else:
            outputs = self._run_deck(run_ns, wait_rows[:k])
        self.applied_ns = int(run_ns[-1])
        return PushResult(codes, columns, np.array([late]), run_ns, outputs, np.zeros(k, bool))

    def _run_deck(self, stamps_ns, rows):
        """:meth:`_run` of deck rows alone in the running record, without its bookkeeping
        (the node's steady state): each at its stamp, or at the time reached if later."""
        t = (stamps_ns - self.origin_ns) * 1e-9
        t = np.maximum.accumulate(np.maximum(t, self.simulator.time_s))
        return self.simulator.run_rows(t, np.full(t.size, kernel.DECK), rows)

    def _run(self, kinds, stamps_ns, rows, record_start):
        """Apply ordered rows record by record, restarting the simulator where one starts;
        returns the outputs at the deck rows."""
        if self.origin_ns is not None and not record_start.any() \
                and np.all(kinds == kernel.DECK):
            return self._run_deck(stamps_ns, rows)
        outputs = np.empty((np.count_nonzero(kinds == kernel.DECK), kernel.OUTPUTS))
        deck_rows = np.flatnonzero(kinds == kernel.DECK)
        starts = deck_rows[record_start]
        bounds = np.concatenate([[0], starts, [kinds.size]])
        written = 0
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            if lo == hi:
                continue
            if lo in starts:
                self.origin_ns = int(stamps_ns[lo])
                if self.step_origin_ns is not None and not self.records:
                    self.origin_ns -= (self.origin_ns - self.step_origin_ns) % self.step_ns
                self.simulator = self.simulator.restarted(self._joint_rates(self.origin_ns),
                                                          rows[lo])
                self.records += 1
            segment, segment_rows = kinds[lo:hi], rows[lo:hi]
            if self.origin_ns is None:  # before the first record: no time yet
                t = np.zeros(hi - lo)
            else:
                # A joint or wind row takes effect at its stamp: the record advances to it
                # first (within a deck gap the deck held), or at the time reached if later.
                # Joint rows keep their own stamps (the drives' command intervals).
                t = (stamps_ns[lo:hi] - self.origin_ns) * 1e-9
                other = segment != kernel.DECK
                at = np.arange(hi - lo) + np.cumsum(other)  # each row after its ADVANCE
                advance = at[other] - 1
                segment, segment_rows, t = _spread(at, segment, kernel.ADVANCE), \
                    _spread(at, segment_rows, 0.0), _spread(at, t, 0.0)
                t[advance] = t[advance + 1]
                timed = segment != kernel.JOINTS
                t[timed] = np.maximum.accumulate(np.maximum(t[timed], self.simulator.time_s))
            out = self.simulator.run_rows(t, segment, segment_rows)
            commands = lo + np.flatnonzero(kinds[lo:hi] == kernel.JOINTS)
            self._remember(stamps_ns[commands], rows[commands])
            mine = segment == kernel.DECK
            outputs[written:written + mine.sum()] = out[mine]
            written += mine.sum()
        return outputs

    def _remember(self, stamps_ns, rows):
        """Keep per joint the last two commands naming it, of joint rows in stamp order (a
        command at the stamp of the one kept replaces it; an earlier one is passed over)."""
        kept_ns, kept = self._commands
        given = rows[:, kernel.JOINT_GIVEN].astype(np.int64) if rows.size else np.zeros(0, int)
        for j in range(len(JOINT_NAMES)):
            named = (given >> j) & 1 == 1
            if not named.any():
                continue
            ns = np.concatenate([kept_ns[:, j], stamps_ns[named]])
            values = np.concatenate([kept[:, j], rows[named, j]])
            keep = (ns != _NONE) & (ns >= np.maximum.accumulate(ns))
            ns, values = ns[keep], values[keep]
            last = np.append(ns[1:] != ns[:-1], True)  # the last of equal stamps
            ns, values = ns[last][-2:], values[last][-2:]
            kept_ns[:, j], kept[:, j] = _NONE, 0.0
            kept_ns[2 - ns.size:, j], kept[2 - ns.size:, j] = ns, values

    def _joint_rates(self, start_ns):
        """``{joint: (rate, interval_s, since_s)}`` of the last two commands of each joint, for
        a record starting at ``start_ns`` (the later one ``since_s`` before it); a joint whose
        later command is more than two of their intervals before the start is left out (its
        commands stopped: the motion ended)."""
        kept_ns, kept = self._commands
        rates = {}
        for j, name in enumerate(JOINT_NAMES):
            earlier, later = int(kept_ns[0, j]), int(kept_ns[1, j])
            if earlier == _NONE or start_ns - later > 2 * (later - earlier):
                continue
            interval_s = (later - earlier) * 1e-9
            rates[name] = ((kept[1, j] - kept[0, j]) / interval_s, interval_s,
                           (start_ns - later) * 1e-9)
        return rates
