"""Reading a gangway parameter file (YAML, the schema of ``config/g25.yaml``).

The schema and every check live in :mod:`g25_dynamics.params` (standard library only); this
module reads the file, parses the YAML and hands the mapping to
:func:`g25_dynamics.params.params_from_dict`. Every refusal is a
:class:`~g25_dynamics.params.ParameterError` naming the file (and the key).
"""
from pathlib import Path
import re

import yaml

from g25_dynamics.params import ParameterError, params_from_dict


def default_params_path():
    """Path of the bundled ``config/g25.yaml``: the source tree's, else the installed share one."""
    here = Path(__file__).resolve().parent
    source_tree = here.parent / 'config' / 'g25.yaml'
    if source_tree.is_file() or len(here.parents) < 4:
        return source_tree
    # Installed: <prefix>/lib/pythonX.Y/site-packages/g25_io -> <prefix>/share/g25_monitor
    return here.parents[3] / 'share' / 'g25_monitor' / 'config' / 'g25.yaml'


def load_params(path=None):
    """Load and validate a gangway parameter file (default: the bundled ``config/g25.yaml``)."""
    path = Path(path) if path is not None else default_params_path()
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParameterError(f'{path}: cannot read parameter file ({exc.strerror})') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        line = f' at line {mark.line + 1}' if mark is not None else ''
        raise ParameterError(f'{path}: not valid YAML{line}') from None
    return params_from_dict(data, str(path))


_LINE = re.compile(r'^(?P<indent> *)(?P<key>[A-Za-z_]\w*):(?P<gap> *)(?P<value>[^#\s][^#]*?)?'
                   r'(?P<comment> *#.*)?$')


def with_values_text(text, values, comments):
    """The text of a parameter file (block-style YAML) with the dotted keys of ``values`` set,
    everything else as it was (comments, order, layout); each changed line's comment becomes
    ``comments[key]``. Raises ValueError naming a key the text does not hold."""
    lines, path, done = text.splitlines(), [], set()
    for i, line in enumerate(lines):
        match = _LINE.match(line)
        if not match:
            continue
        depth = len(match['indent'])
        while path and path[-1][0] >= depth:
            path.pop()
        key = '.'.join([k for _, k in path] + [match['key']])
        if match['value'] is None:
            path.append((depth, match['key']))
        elif key in values:
            lines[i] = (f'{match["indent"]}{match["key"]}:{match["gap"] or " "}'
                        f'{float(values[key])!r}  # {comments[key]}')
            done.add(key)
    missing = sorted(set(values) - done)
    if missing:
        raise ValueError(f'{", ".join(missing)}: not a value line of the parameter file')
    return '\n'.join(lines) + '\n'
