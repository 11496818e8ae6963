"""The stream rule: which inputs of one gangway apply, in which order, and where a record ends.

The simulator node (one message at a time) and ``g25 replay`` (a bag at a time) both push
their inputs, in the order they arrived, through :class:`GangwayStream`; so they give the same
outputs from the same arrivals, whatever the batch size. The rule (docs/INTERFACE.md):

1. *Admission* (:func:`g25_dynamics.inputs.admit`): an input is applied whole or refused
   whole with one reason; deck samples must come after the last accepted deck stamp (a
   repeated deck stamp is refused as ``stamp_backwards``), joint commands and wind not
   before their own last accepted stamp. A refused input changes nothing.
2. *Order*: a joint command or wind sample takes effect at its stamp: it is held until the
   first deck sample that arrives after it and is stamped at or after it, and applied just
   before that sample (at equal stamps: joint commands, then wind, then in arrival order).
   One that arrives after the deck has passed its stamp is applied before the next deck
   sample.
3. *Records*: a deck sample more than ``max_gap_s`` after the previous accepted one starts a
   new record, as does the first: the dynamics restart from the static equilibrium at the
   pose commanded so far (the joints at their targets, the wind and efforts in force), on a
   clock that counts from that sample. Time inside a record is integer nanoseconds from its
   first sample, so the outputs depend on stamps only through their differences.
"""
from collections import namedtuple

import numpy as np

from g25_dynamics import inputs, kernel
from g25_dynamics.simulator import Simulator

PushResult = namedtuple('PushResult', ['codes', 'columns', 'stamp_ns', 'outputs',
                                       'record_start'])
"""What :meth:`GangwayStream.push` did: per input row the reason code (0 applied, else
``inputs.REASONS[code - 1]``) and the column at fault; per accepted deck sample its stamp
(int ns), its outputs (m, 9) (:meth:`g25_dynamics.simulator.Response.of`) and whether it
started a record."""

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
    """

    def __init__(self, params, config, initial_joints, constant_wind=(0.0, 0.0, 0.0),
                 max_gap_s=5.0, max_future_s=5.0):
        self.params, self.config = params, config
        self.bounds = inputs.input_bounds(params)
        self.max_gap_ns = int(round(max_gap_s * 1e9))
        self.max_future_ns = int(round(max_future_s * 1e9))
        self.last_ns = inputs.last_stamps()
        """Last accepted stamp (int ns) per input kind."""
        self.simulator = Simulator(params, config, initial_joints, wind=constant_wind)
        """The current record's simulator; before the first deck sample, the pose held."""
        self.origin_ns = None
        """Stamp of the current record's first deck sample (int ns); None before it."""
        self.records = 0
        self._held = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64),
                      np.zeros((0, kernel.ROW)))
        """Admitted joint commands and wind samples not yet applied: arrival sequence (< 0,
        before the next push), stamp (ns), kind, row."""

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
        previous_deck_ns = self.last_ns[kernel.DECK]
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
        if (kinds.size == 1 and codes[0] == 0 and kinds[0] == kernel.DECK and self.started
                and not self._held[0].size
                and stamps_ns[0] - previous_deck_ns <= self.max_gap_ns):
            # One deck sample, nothing held, no gap: the rule's order is the sample alone.
            t = (stamps_ns - self.origin_ns) * 1e-9
            return PushResult(codes, columns, stamps_ns, self.simulator.run_rows(
                t, kinds, rows), np.zeros(1, bool))
        accepted = codes == 0
        decks = np.flatnonzero(accepted & (kinds == kernel.DECK))
        others = np.flatnonzero(accepted & (kinds != kernel.DECK))
        seq, held_stamps, held_kinds, held_rows = self._held
        seq = np.concatenate([seq, others])
        held_stamps = np.concatenate([held_stamps, stamps_ns[others]])
        held_kinds = np.concatenate([held_kinds, kinds[others]])
        held_rows = np.concatenate([held_rows, rows[others]])
        deck_ns = stamps_ns[decks]
        # Rule 2: released before the first deck sample arriving after it and stamped at
        # or after it (accepted deck stamps increase, so both sets are suffixes).
        release = np.maximum(np.searchsorted(decks, seq, side='right'),
                             np.searchsorted(deck_ns, held_stamps, side='left'))
        keep = release >= decks.size
        self._held = (seq[keep] - kinds.size, held_stamps[keep], held_kinds[keep],
                      held_rows[keep])
        record_start = np.diff(deck_ns, prepend=deck_ns[:1]) > self.max_gap_ns
        if decks.size:
            record_start[0] = not self.started or deck_ns[0] - previous_deck_ns > self.max_gap_ns
        go = ~keep
        kind = np.concatenate([held_kinds[go], np.full(decks.size, kernel.DECK)])
        stamp = np.concatenate([held_stamps[go], deck_ns])
        group = np.concatenate([release[go], np.arange(decks.size)])
        arrival = np.concatenate([seq[go], decks])
        # Per deck sample: the inputs it releases by stamp, joints before wind, by arrival;
        # then the deck sample itself.
        order = np.lexsort((arrival, kind == kernel.WIND, stamp, kind == kernel.DECK, group))
        outputs = self._run(kind[order], stamp[order],
                            np.concatenate([held_rows[go], rows[decks]])[order], record_start)
        return PushResult(codes, columns, deck_ns, outputs, record_start)

    def _run(self, kinds, stamps_ns, rows, record_start):
        """Apply ordered rows record by record, restarting the simulator where one starts;
        returns the outputs at the deck rows."""
        outputs = np.empty((np.count_nonzero(kinds == kernel.DECK), kernel.OUTPUTS))
        deck_rows = np.flatnonzero(kinds == kernel.DECK)
        starts = deck_rows[record_start]
        bounds = np.concatenate([[0], starts, [kinds.size]])
        written = 0
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            if lo == hi:
                continue
            if lo in starts:
                self.simulator = self.simulator.restarted()
                self.origin_ns = int(stamps_ns[lo])
                self.records += 1
            # Joint and wind rows apply from the time reached: their stamps play no part.
            t = np.where(kinds[lo:hi] == kernel.DECK,
                         (stamps_ns[lo:hi] - (self.origin_ns or 0)) * 1e-9, 0.0)
            out = self.simulator.run_rows(t, kinds[lo:hi], rows[lo:hi])
            mine = kinds[lo:hi] == kernel.DECK
            outputs[written:written + mine.sum()] = out[mine]
            written += mine.sum()
        return outputs
