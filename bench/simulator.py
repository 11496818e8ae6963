"""Simulated seconds per wall second of the Simulator at 200 Hz deck input, on one core.

Three workloads, all planes on: (a) fixed length under deck motion, (b) telescoping between
16 and 25 m under deck motion, (c) every manoeuvre and load at once (luff, slew, telescope,
deck motion, gusty wind). Each runs on the node's path (one call per message) and on the
replay's (the whole stream in one push), both through the stream rule, printed as real-time factor and as a ratio against a naive
baseline measured in the same process: the full finite-element model of both planes with a
full Newmark solve every step (no modal reduction), fed the same loads; and against the
bound of a modal simulator of this size (``bench/reference.py``: a bank of 20 modal filters).

Usage: python bench/simulator.py [--seconds 120]
"""
import os

for _var in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from g25_dynamics import beam, inputs, kernel, reduction  # noqa: E402
from g25_dynamics.newmark import Newmark  # noqa: E402
from g25_dynamics.simulator import Simulator, SimulatorConfig  # noqa: E402
from g25_dynamics.stream import GangwayStream  # noqa: E402
from g25_io.params_file import load_params  # noqa: E402
from reference import modal_filter_bank_rate  # noqa: E402

RATE_HZ = 200.0


def deck_motion(seconds, seed=1):
    """Irregular heave, sway and roll/pitch rates sampled at 200 Hz with timing jitter."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE_HZ)
    t = np.arange(1, n + 1) / RATE_HZ + rng.uniform(-2e-4, 2e-4, n)
    f = np.zeros((n, 3))
    omega = np.zeros((n, 3))
    for period, amplitude, phase in zip((7.0, 9.0, 5.5), (1.2, 0.6, 0.4), rng.uniform(0, 6, 3)):
        w = 2 * np.pi / period
        f[:, 2] += amplitude * np.sin(w * t + phase)
        f[:, 0] += 0.3 * amplitude * np.cos(w * t + phase)
        omega[:, 0] += 0.01 * amplitude * np.sin(w * t + 2 * phase)
    f[:, 2] += 9.81
    return t, f, omega


def rate(run, seconds):
    start = time.perf_counter()
    run()
    return seconds / (time.perf_counter() - start)


def naive_baseline(params, seconds, dt):
    """Full FE, both planes, Newmark ``step`` (a full solve) every internal step."""
    v_model, h_model = beam.gangway_models(params, params.extension.extended_length_m)
    eta = params.damping.kelvin_voigt_eta_s
    integrators, states, shapes = [], [], []
    for model in (v_model, h_model):
        integrators.append(Newmark(model.M, eta * model.K, model.K, dt))
        states.append([np.zeros(model.size)] * 3)
        shapes.append(reduction.load_shapes(model))
    t, f, _ = deck_motion(seconds)
    steps = int(seconds / dt)

    def run():
        for k in range(steps):
            heave = f[min(int(k * dt * RATE_HZ), f.shape[0] - 1)]
            for i, (integrator, shape) in enumerate(zip(integrators, shapes)):
                loads = np.zeros(shape.shape[1])
                loads[0] = -heave[2 if i == 0 else 0]
                states[i] = integrator.step(*states[i], shape @ loads)

    return rate(run, seconds)


def workload(params, seconds, telescope=False, everything=False):
    """Input messages of a workload in arrival order: (kinds, stamps ns, rows) as
    ``GangwayStream.push`` takes them.

    Deck motion at 200 Hz; with ``telescope`` joint commands at 10 Hz run the telescope
    16 -> 25 -> 16 m every 24 s; with ``everything`` they also luff and slew, and a gusty wind
    blows (10 Hz).
    """
    t, f, omega = deck_motion(seconds)
    lo, hi = params.extension.retracted_length_m, params.extension.extended_length_m
    rows = [inputs.deck_rows(f, omega)]
    kinds = [np.full(t.size, kernel.DECK)]
    stamps = [t]
    if telescope or everything:
        tj = t[::20] - 1e-4
        out = (tj % 24.0) < 12.0
        joints = [inputs.joint_command_row(
            {'telescope': hi if o else lo} if not everything else
            {'luff': 0.2 if o else -0.2, 'slew': 1.2 if o else 0.0, 'telescope': hi if o else lo})
            for o in out]
        rows.append(np.array(joints))
        kinds.append(np.full(tj.size, kernel.JOINTS))
        stamps.append(tj)
    if everything:
        tw = t[::20] - 2e-4
        speed = 12.0 + np.cumsum(np.random.default_rng(2).normal(0, 0.05, tw.size))
        rows.append(np.array([inputs.wind_row([v, 3.0, 0.0]) for v in speed]))
        kinds.append(np.full(tw.size, kernel.WIND))
        stamps.append(tw)
    stamps, kinds, rows = np.concatenate(stamps), np.concatenate(kinds), np.vstack(rows)
    order = np.argsort(stamps, kind='stable')
    return kinds[order], np.round(stamps[order] * 1e9).astype(np.int64), rows[order]


def per_message(params, config, messages, seconds, start_length):
    """The node's path: every message pushed alone through the stream rule."""
    stream = GangwayStream(params, config, {'telescope': start_length})
    kinds, stamps, rows = messages

    def run():
        for kind, stamp, row in zip(kinds, stamps, rows):
            stream.push([kind], [stamp], [row])

    return rate(run, seconds)


def whole_stream(params, config, messages, seconds, start_length):
    """The replay's path: every message through the stream rule in one push."""
    stream = GangwayStream(params, config, {'telescope': start_length})
    return rate(lambda: stream.push(*messages), seconds)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=120.0, help='simulated seconds per run')
    args = parser.parse_args()
    params = load_params()
    config = SimulatorConfig()
    Simulator(params, config).advance_deck_samples(*deck_motion(1.0))  # build grid, compile
    baseline = naive_baseline(params, min(args.seconds, 20.0), config.time_step_s)
    bound = modal_filter_bank_rate()
    print(f'internal step {config.time_step_s * 1e3:.2f} ms, 200 Hz input, one core')
    print(f'{"workload":58s} {"x real time":>12s} {"x baseline":>11s} {"of bound":>9s}')
    print(f'{"naive: full FE, full Newmark solve every step":58s} {baseline:12.1f} {1.0:11.1f} '
          f'{baseline / bound:9.4f}')
    print(f'{"bound: 20 modal filters (scipy lfilter)":58s} {bound:12.1f} '
          f'{bound / baseline:11.1f} {1.0:9.4f}')
    lo, hi = params.extension.retracted_length_m, params.extension.extended_length_m
    loads = (('(a) fixed length, deck motion', workload(params, args.seconds), hi),
             ('(b) telescoping 16-25 m, deck motion', workload(params, args.seconds, True), lo),
             ('(c) luff + slew + telescope + deck + wind',
              workload(params, args.seconds, everything=True), lo))
    for name, messages, start in loads:
        for path, measure in (('per message', per_message), ('stream', whole_stream)):
            value = measure(params, config, messages, args.seconds, start)
            print(f'{name + ", " + path:58s} {value:12.1f} {value / baseline:11.1f} '
                  f'{value / bound:9.4f}')


if __name__ == '__main__':
    main()
