"""The gangway's modes against the stiffness of the overlap's wheel interfaces (VALIDATION §1.5).

One family of interfaces: a translational stiffness k per overlap end in both planes, no
moment through the wheels (k_θ = 0), torsion through the wheels left and right of a track
b: k_β = k (b/2)^2. For each k and each length, the lowest vertical and horizontal natural
frequencies (rad/s) and the base stress per unit tip deflection (MPa/m) of the first
vertical mode and of a static tip force in each plane, beside the summed overlap (today's model)
and two booms tied rigidly at the overlap ends. Prints Markdown tables.

Usage: python scripts/overlap_sweep.py [--params FILE] [--track 1.0]
"""
import argparse

import numpy as np

from g25_dynamics import beam, reduction
from g25_dynamics.params import RIGID_OVERLAP, Overlap
from g25_io.params_file import load_params

LENGTHS = (16.0, 20.5, 25.0)
STIFFNESSES = (1e10, 1e9, 1e8, 5e7, 2e7, 1e7)


def models(params, length, overlap, two_beams=None):
    mesh = beam.stepped_mesh(params, length, overlap=overlap, two_beams=two_beams)
    return (beam.vertical_model(mesh, params.base.rotational_stiffness_n_m_rad),
            beam.horizontal_model(mesh))


def stress_per_tip(model, chords, shapes):
    """Base stress (Pa) per unit tip deflection (m) of each column of ``shapes``."""
    rows = reduction.output_rows(model, chords)
    base = 2 if model.plane == 'horizontal' else 1
    return (rows[base] @ shapes) / (rows[0] @ shapes)


def row(params, length, overlap, two_beams=None):
    vertical, horizontal = models(params, length, overlap, two_beams)
    wv, modes = beam.natural_frequencies(vertical, 4)
    wh = beam.natural_frequencies(horizontal, 5)[0]
    v_chords = (params.main_boom.chord_vertical_m, params.t_boom.chord_vertical_m)
    h_chords = (params.main_boom.chord_lateral_m, params.t_boom.chord_lateral_m)
    static = [stress_per_tip(m, c, beam.static_deflection(m, beam.tip_load(m, 1.0)))
              for m, c in ((vertical, v_chords), (horizontal, h_chords))]
    return wv, wh, stress_per_tip(vertical, v_chords, modes[:, 0]), *static


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--params', default=None)
    parser.add_argument('--track', type=float, default=1.0, help='wheel track b (m)')
    args = parser.parse_args()
    params = load_params(args.params) if args.params else load_params()
    print('| L (m) | interface | vertical ω1..ω4 (rad/s) | horizontal ω1..ω5 (rad/s) | '
          'σ_base/w_tip, vertical mode 1 | σ_base/w_tip, vertical tip force | '
          'σ_base/v_tip, lateral tip force (MPa/m) |')
    print('|---|---|---|---|---|---|---|')
    for length in LENGTHS:
        cases = [('summed (today)', RIGID_OVERLAP, False), ('rigid ties', RIGID_OVERLAP, True)]
        cases += [(f'k = {k:.0e}', Overlap(k, k, 0.0, 0.0, k * (args.track / 2) ** 2), None)
                  for k in STIFFNESSES]
        for name, overlap, two in cases:
            wv, wh, mode, static_v, static_h = row(params, length, overlap, two)
            print(f'| {length:g} | {name} | {" ".join(f"{w:.2f}" for w in wv)} | '
                  f'{" ".join(f"{w:.2f}" for w in wh)} | {abs(mode) / 1e6:.0f} | '
                  f'{abs(static_v) / 1e6:.0f} | {abs(static_h) / 1e6:.0f} |')


if __name__ == '__main__':
    main()
