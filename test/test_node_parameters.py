"""The node parameter tables and config/monitor.yaml (no DDS: the tables are read, no node runs).

Each default is declared once: the simulator's numerical options in ``SimulatorConfig``, the
joint ranges in the gangway parameter file, the rest in the node's ``PARAMETERS`` table.
``config/monitor.yaml`` lists every declared parameter at its default; a value that differs
must say so on its line (a comment with ``override:`` and the reason). Its node keys are
``/**/simulator_node`` and ``/**/fatigue_node``, so that the file applies under any namespace.
"""
import dataclasses
from pathlib import Path
import re

import pytest
import yaml

from g25_dynamics.simulator import SimulatorConfig
from g25_io.params_file import load_params
from g25_monitor.nodes import fatigue_node, simulator_node

CONFIG = Path(__file__).resolve().parents[1] / 'config'
TABLES = {'simulator_node': simulator_node.PARAMETERS, 'fatigue_node': fatigue_node.PARAMETERS}
KEYS = {f'/**/{node}': node for node in TABLES}
"""The node keys of config/monitor.yaml: any namespace, the node's name."""


def monitor_yaml():
    """``{node: {name: (value, comment)}}`` of config/monitor.yaml (its keys are KEYS)."""
    text = (CONFIG / 'monitor.yaml').read_text()
    comments, node = {}, None
    for line in text.splitlines():
        if match := re.match(r'(\S+):\s*$', line):
            node = match.group(1)
        elif match := re.match(r'\s{4}(\w+):.*?(?:#\s*(.*))?$', line):
            comments.setdefault(node, {})[match.group(1)] = match.group(2) or ''
    values = yaml.safe_load(text)
    assert set(values) == set(comments) == set(KEYS), 'node keys: /**/NODE'
    return {KEYS[key]: {name: (value, comments[key][name])
                        for name, value in values[key]['ros__parameters'].items()}
            for key in values}


@pytest.mark.parametrize('node', sorted(TABLES))
def test_monitor_yaml_holds_the_declared_defaults_or_documented_overrides(node):
    table, listed = TABLES[node], monitor_yaml()[node]
    assert set(listed) - set(table) == set(), 'not declared by the node'
    assert set(table) - set(listed) == set(), 'declared but missing from config/monitor.yaml'
    for name, (value, comment) in listed.items():
        default = table[name][0]
        same = value == default and type(value) is type(default)
        if 'override:' in comment:
            assert not same, f'{name}: marked as an override but equals the default {default!r}'
        else:
            assert same, (f'{name}: {value!r} in config/monitor.yaml, declared {default!r} '
                          '(a deliberate override says "override: why" in its comment)')


@pytest.mark.parametrize('params_file', ['g25.yaml', 'g25_literal.yaml'])
@pytest.mark.parametrize('node', sorted(TABLES))
def test_tables_are_well_formed(node, params_file):
    params = load_params(CONFIG / params_file)
    table = simulator_node.declared_table(params) if node == 'simulator_node' else TABLES[node]
    for name, (default, description, bounds) in table.items():
        assert description, name
        assert (bounds is None) == isinstance(default, (str, bool)), name
        if bounds is not None:
            assert bounds[0] <= default <= bounds[1], name


def test_simulator_defaults_are_the_simulator_config_and_the_gangway_ranges():
    config, table = SimulatorConfig(), simulator_node.PARAMETERS
    fields = {f.name for f in dataclasses.fields(SimulatorConfig)}
    assert set(simulator_node.CONFIG_FIELDS.values()) == fields
    for name, field in simulator_node.CONFIG_FIELDS.items():
        assert table[name][0] == getattr(config, field), name
    assert all(default is not simulator_node.FROM_CONFIG for default, _, _ in table.values())
    # params_file is declared first, alone: the ranges of the rest depend on the file it names.
    params = load_params(CONFIG / 'g25.yaml')
    declared = simulator_node.declared_table(params)
    assert list(declared) == [name for name in table if name != 'params_file']
    assert declared['initial_luff_rad'][2] == (params.joints.luff_min_rad,
                                               params.joints.luff_max_rad)
    assert declared['initial_telescope_m'][2] == (params.extension.retracted_length_m,
                                                  params.extension.extended_length_m)
