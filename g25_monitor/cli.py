"""``g25``: the command line for offline work (modes, rainflow, simulate, replay, bags, calibration, fleets).

Each sub-command lives in ``g25_monitor/commands/<name>.py`` and exposes
``add_parser(subparsers)``, which registers its arguments and sets ``func(args) -> dict``.
With ``--json`` the returned dict is printed as one JSON object; without it, as text: by
the command's ``format_text(result) -> str`` if it sets one as a default, else as
indented ``key: value`` lines.
Bad input raises ValueError or OSError: one line on stderr and exit status 2.
"""
import argparse
import json
import sys

from threadpoolctl import threadpool_limits

from g25_io.params_file import default_params_path
from g25_monitor.commands import calibrate, fleet, make_bag, modes, rainflow, replay, simulate

COMMANDS = (modes, rainflow, simulate, replay, make_bag, calibrate, fleet)


def build_parser():
    parser = argparse.ArgumentParser(prog='g25', description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest='command', required=True)
    for command in COMMANDS:
        p = command.add_parser(sub)
        p.add_argument('--params', default=str(default_params_path()), metavar='FILE',
                       help='gangway parameter file in the schema of config/g25.yaml')
        p.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    return parser


def print_text(result, indent=''):
    """Print a result dict as indented ``key: value`` lines."""
    for key, value in result.items():
        if isinstance(value, dict):
            print(f'{indent}{key}:')
            print_text(value, indent + '  ')
        elif isinstance(value, list) and value and isinstance(value[0], (int, float)):
            print(f'{indent}{key}: ' + ', '.join(f'{v:.6g}' for v in value))
        else:
            print(f'{indent}{key}: {value}')


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        # The simulator's matrices are small: BLAS threads only contend with each other.
        with threadpool_limits(limits=1, user_api='blas'):
            result = args.func(args)
    except (ValueError, OSError) as exc:
        print(f'g25 {args.command}: error: {exc}', file=sys.stderr)
        return 2
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write('\n')
    elif getattr(args, 'format_text', None) is not None:
        print(args.format_text(result))
    else:
        print_text(result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
