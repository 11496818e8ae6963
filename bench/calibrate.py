"""Time to calibrate from one hour of measured response, split into its parts.

Generates a one-hour uncompensated sea trial (Hs 2.5 m, 15 m/s wind) whose measured base
strain and tip IMU come from a truth gangway (k_r x0.8, eta x1.5, G x1.3; ``g25 make-bag
--truth``), then times what ``g25 calibrate --fit`` of the three runs on it: reading the
response and lengths from the bag, the
identification per length held (SSI-cov), the fit; printed as wall seconds, as a share and as
the bag's duration over the wall time, with the fitted values against the truth's. The
baseline, run in the same process on the same bag: a replay of it (``g25_io.replay.replay``),
what the monitor spends on an hour anyway.

Usage: python bench/calibrate.py [--duration 3600]
"""
import argparse
import tempfile
import time
from pathlib import Path

from g25_dynamics import calibration
from g25_dynamics.simulator import SimulatorConfig
from g25_fatigue.sn_curve import parse_sn_curve
from g25_io import measured, replay, seatrial
from g25_io.params_file import load_params
from g25_monitor.commands.calibrate import DEFAULT_FIT, measured_response


TRUTH = {DEFAULT_FIT[0]: 0.8, DEFAULT_FIT[1]: 1.5, 'material.shear_modulus_pa': 1.3}
"""The truth's factors on the defaults: the calibrated twin's targets (issue 14)."""


def timed(func):
    start = time.perf_counter()
    result = func()
    return result, time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=3600.0, help='bag length (s)')
    args = parser.parse_args()
    params = load_params()
    truth = calibration.with_values(params, {
        name: factor * calibration.value(params, name) for name, factor in TRUTH.items()})
    spec = seatrial.TrialSpec(duration_s=args.duration, compensation=None, wind_speed=15.0,
                              sea=seatrial.SeaState(2.5, 7.0, heading_deg=135.0))
    with tempfile.TemporaryDirectory() as tmp:
        bag = str(Path(tmp) / 'trial')
        _, made = timed(lambda: measured.write_truth_trial(bag, spec, truth, SimulatorConfig()))
        (stamps, responses, lengths), t_read = timed(lambda: measured_response([bag]))
        (identified, notes), t_identify = timed(
            lambda: calibration.identify_bins(stamps, responses, lengths))
        fit, t_fit = timed(lambda: calibration.fit_parameters(params, identified, list(TRUTH)))
        _, t_replay = timed(lambda: replay.replay(
            [bag], params, SimulatorConfig(), parse_sn_curve('B1'),
            {'luff': 0.0, 'slew': 0.0, 'telescope': 16.0}, progress=False))
    whole = t_read + t_identify + t_fit
    print(f'bag: {args.duration:.0f} s, uncompensated Hs 2.5 m, 15 m/s wind, truth k_r x0.8 '
          f'eta x1.5 G x1.3; generated in {made:.1f} s; {len(identified)} modes identified'
          + ''.join(f'; {n}' for n in notes))
    print(f'{"part":38s} {"wall s":>8s} {"share":>7s} {"x real time":>12s}')
    for name, t in (('calibrate (read + identify + fit)', whole),
                    ('  read the response and lengths', t_read),
                    ('  identify (SSI-cov per length)', t_identify),
                    ('  fit (least squares on the FE model)', t_fit),
                    ('baseline: g25 replay of the same bag', t_replay)):
        print(f'{name:38s} {t:8.2f} {t / whole:7.1%} {args.duration / t:12.0f}')
    print(f'calibrate / replay: {whole / t_replay:.2f}')
    for mode, index in zip(identified, fit.mode_index):
        print(f'identified at {mode.length_m:.2f} m, {mode.plane}: {mode.f_hz:.4f} Hz '
              f'(std {mode.f_std_hz:.4f}), zeta {mode.zeta:.4f} (std {mode.zeta_std:.4f}); '
              f'model mode {index}')
    for name in TRUTH:
        print(f'{name}: fitted {fit.values[name]:.6g} (std {fit.std[name]:.3g}), truth '
              f'{calibration.value(truth, name):.6g}: {fit.values[name] / calibration.value(truth, name) - 1:+.2%}')


if __name__ == '__main__':
    main()
