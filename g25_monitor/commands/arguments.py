"""Argument parsing shared by the ``g25`` sub-commands."""
import math

from g25_io import bags


def parse_length(text, params):
    """``--length`` as a float (m) within the gangway's extension range, else ValueError."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f'--length must be a number in m, got {text!r}') from None
    if not math.isfinite(value):
        raise ValueError(f'--length must be finite, got {text!r}')
    try:
        return params.check_length(value)
    except ValueError as exc:
        raise ValueError(f'--length: {exc}') from None


def add_remap(parser):
    """``--remap FROM:=TO``, repeatable: read contract topic FROM from the recorded topic TO."""
    parser.add_argument('--remap', action='append', default=[], metavar='FROM:=TO',
                        help='read the contract topic FROM (e.g. deck/imu) from the recorded '
                        'topic TO (e.g. /imu/data_raw); repeatable')


def parse_remap(values):
    """``--remap`` arguments as the remap of :func:`g25_io.bags.read_bags` (checked there),
    else ValueError naming the argument at fault."""
    remap = {}
    for text in values:
        source, sep, target = (part.strip() for part in text.partition(':='))
        try:
            if not (sep and source and target):
                raise ValueError('expected FROM:=TO, e.g. deck/imu:=/imu/data_raw')
            if source.lstrip('/') in remap:
                raise ValueError(f'{source.lstrip("/")} remapped twice')
            remap.update(bags.check_remap({source: target}))
        except ValueError as exc:
            raise ValueError(f'--remap {text!r}: {exc}') from None
    return remap
