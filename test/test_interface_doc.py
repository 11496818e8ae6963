"""docs/INTERFACE.md against the code's own tables.

The page's tables are read as Markdown and compared with what the code declares: the topic
table with ``g25_io.contract``, the refusal reasons with the pipeline's ``REASONS``, the node
parameter tables with the nodes' ``PARAMETERS`` (names, defaults, ranges, integer or float),
the executables with ``setup.py``, the launch arguments with ``launch/monitor.launch.py``, the
``g25`` sub-commands and their options with the argparse parser of ``g25_monitor.cli``, the
``simulate`` cases with the parser's choices and the ``timeseries.csv`` header with the
command's columns. A row or heading marked **planned** names something the code does not have
yet: it must not be in the code either (once it is, the page is out of date).
"""
import argparse
import ast
import importlib
import math
from pathlib import Path
import re

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / 'docs' / 'INTERFACE.md'
PLANNED = re.compile(r'\bplanned\b', re.IGNORECASE)


# -- reading the page -----------------------------------------------------------------------

def doc_text():
    return DOC.read_text(encoding='utf-8')


def section(heading_pattern):
    """The text under the first heading matching ``heading_pattern`` up to the next heading of
    the same or a higher level."""
    lines = doc_text().splitlines()
    for i, line in enumerate(lines):
        m = re.match(r'(#+)\s+(.*)', line)
        if m and re.search(heading_pattern, m.group(2)):
            level = len(m.group(1))
            body = []
            for other in lines[i + 1:]:
                n = re.match(r'(#+)\s', other)
                if n and len(n.group(1)) <= level:
                    break
                body.append(other)
            return '\n'.join(body)
    raise AssertionError(f'docs/INTERFACE.md has no heading matching {heading_pattern!r}')


def split_row(line):
    """Cells of a Markdown table row; ``|`` inside backticks (``a\\|b``) stays in its cell."""
    cells, cell, code = [], '', False
    body = line.strip()[1:-1] if line.strip().endswith('|') else line.strip()[1:]
    i = 0
    while i < len(body):
        c = body[i]
        if c == '\\' and i + 1 < len(body) and body[i + 1] == '|':
            cell += '|'
            i += 2
            continue
        if c == '`':
            code = not code
        if c == '|' and not code:
            cells.append(cell.strip())
            cell = ''
        else:
            cell += c
        i += 1
    cells.append(cell.strip())
    return cells


def tables(text):
    """Every table of ``text`` as a list of ``{header: cell}`` rows."""
    found, lines = [], text.splitlines()
    i = 0
    while i < len(lines):
        if (lines[i].lstrip().startswith('|') and i + 1 < len(lines)
                and re.match(r'\s*\|[\s:|-]+\|\s*$', lines[i + 1])):
            header = [h.lower() for h in split_row(lines[i])]
            rows = []
            i += 2
            while i < len(lines) and lines[i].lstrip().startswith('|'):
                rows.append(dict(zip(header, split_row(lines[i]))))
                i += 1
            found.append(rows)
        else:
            i += 1
    return found


def table(text, first_column):
    """The table of ``text`` whose first header is ``first_column``."""
    for rows in tables(text):
        if rows and next(iter(rows[0])) == first_column:
            return rows
    raise AssertionError(f'no table with a first column {first_column!r}')


def code(cell):
    """The first backticked text of a cell."""
    m = re.search(r'`([^`]*)`', cell)
    assert m, f'expected a `name` in {cell!r}'
    return m.group(1)


def is_planned(row):
    """A row names a planned item when one of its cells begins with **planned**; a cell that
    only mentions a planned extension further on describes something that exists."""
    return any(cell.lstrip().lower().startswith('**planned**') for cell in row.values())


def split_planned(rows, key):
    """(names documented as existing, names documented as planned) of a table's rows."""
    present, planned = {}, {}
    for row in rows:
        name = code(row[key])
        (planned if is_planned(row) else present)[name] = row
    return present, planned


# -- topics -----------------------------------------------------------------------------------

def parse_qos(text):
    text = text.lower()
    reliable = 'best effort' not in text
    assert reliable == ('reliable' in text), f'QoS {text!r}: say reliable or best effort'
    transient_local = 'transient local' in text
    assert transient_local or 'volatile' in text, f'QoS {text!r}: say volatile or transient local'
    depth = re.search(r'keep last (\d+)', text)
    assert depth, f'QoS {text!r}: give the depth as "keep last N"'
    return reliable, transient_local, int(depth.group(1))


def test_topic_table_is_the_contract_module():
    from g25_io import contract

    present, planned = split_planned(table(section(r'^2\. Topics'), 'topic'), 'topic')
    code_topics = {t.name: t for t in contract.ALL}
    assert set(present) == set(code_topics), 'topics in the page and in g25_io.contract differ'
    assert not set(planned) & set(code_topics), \
        'a topic marked planned exists in g25_io.contract: update docs/INTERFACE.md'
    for name, row in present.items():
        topic = code_topics[name]
        assert row['type'] == topic.type, name
        assert parse_qos(row['qos']) == (topic.qos.reliable, topic.qos.transient_local,
                                         topic.qos.depth), name
    for row in planned.values():
        assert re.fullmatch(r'\w+/msg/\w+', row['type']), row['type']
        parse_qos(row['qos'])


def test_inputs_and_outputs_are_as_the_direction_column_says():
    from g25_io import contract

    present, _ = split_planned(table(section(r'^2\. Topics'), 'topic'), 'topic')
    for topic in contract.INPUTS:
        assert ' in' in present[topic.name]['direction'], topic.name
    for topic in contract.OUTPUTS:
        assert ' out' in present[topic.name]['direction'], topic.name


# -- input rules ----------------------------------------------------------------------------

def code_reasons():
    """The reasons the nodes count in ``/diagnostics`` (``g25_monitor.nodes.common``), else the
    ``REASONS`` of the module that classifies refusals."""
    for module in ('g25_monitor.nodes.common', 'g25_dynamics.inputs', 'g25_monitor.pipeline'):
        try:
            reasons = getattr(importlib.import_module(module), 'REASONS', None)
        except ImportError:
            continue
        if reasons is not None:
            return tuple(reasons)
    pytest.fail('no REASONS table found')


def test_refusal_reasons_are_the_codes():
    present, planned = split_planned(table(section(r'^3\. Input rules'), 'reason'), 'reason')
    reasons = set(code_reasons())
    assert set(present) == reasons
    assert not set(planned) & reasons, 'a reason marked planned exists: update docs/INTERFACE.md'


# -- services ---------------------------------------------------------------------------------

def test_services_not_marked_planned_are_created_by_a_node():
    sources = '\n'.join(p.read_text() for p in (ROOT / 'g25_monitor' / 'nodes').glob('*.py'))
    created = set(re.findall(r"create_service\([^)]*?'([^']+)'", sources, re.S))
    present, planned = split_planned(table(section(r'^4\. Services'), 'service'), 'service')
    assert set(present) <= created
    assert not set(planned) & created, 'a service marked planned exists: update the page'


# -- node parameters --------------------------------------------------------------------------

def parse_value(text):
    """A default or range bound as the page writes it: 'str', true/false, int or float."""
    text = text.strip()
    if text[:1] in '\'"':
        assert text[-1:] == text[0], text
        return text[1:-1]
    if text in ('true', 'false', 'True', 'False'):
        return text.lower() == 'true'
    if re.fullmatch(r'[+-]?\d+', text):
        return int(text)
    return float(text)


def same_number(doc, value):
    return math.isclose(doc, value, rel_tol=1e-4, abs_tol=1e-12)


def load_default_params():
    """The bundled gangway parameter file (``g25_io.params_file``, or its former home)."""
    for module in ('g25_io.params_file', 'g25_dynamics.params'):
        load = getattr(importlib.import_module(module), 'load_params', None)
        if load is not None:
            return load()
    pytest.fail('no load_params found')


def joint_ranges(params):
    for module in ('g25_dynamics.inputs', 'g25_dynamics.simulator'):
        try:
            ranges = getattr(importlib.import_module(module), 'joint_ranges', None)
        except ImportError:
            continue
        if ranges is not None:
            return ranges(params)
    pytest.fail('no joint_ranges found')


def declared_parameters(module):
    """``{name: (default, bounds or None)}`` as ``module``'s node declares them with the bundled
    gangway file: a default taken from ``SimulatorConfig`` is resolved, and a range given as a
    joint name is that joint's range in the gangway file."""
    sentinel = getattr(module, 'FROM_CONFIG', None)
    params = None
    declared = {}
    for name, entry in module.PARAMETERS.items():
        default = entry[0]
        bounds = entry[2] if len(entry) > 2 else None
        if sentinel is not None and default is sentinel:
            from g25_dynamics.simulator import SimulatorConfig
            default = getattr(SimulatorConfig(), module.CONFIG_FIELDS[name])
        if isinstance(bounds, str):
            params = params or load_default_params()
            bounds = joint_ranges(params)[bounds]
        declared[name] = (default, bounds)
    return declared


def check_parameter_table(heading, module):
    parameters = declared_parameters(module)
    rows = table(section(heading), 'name')
    documented = {code(r['name']): r for r in rows}
    assert set(documented) == set(parameters), \
        f'{heading}: documented and declared parameters differ'
    for name, (default, bounds) in parameters.items():
        row = documented[name]
        doc_default = parse_value(code(row['default']))
        if isinstance(default, bool):
            assert doc_default is default, name
        elif isinstance(default, str):
            assert doc_default == default, name
        else:
            # A ROS 2 parameter's type is fixed by its default: 6 is an integer, 6.0 a double.
            kind = 'an integer' if isinstance(default, int) else 'a float'
            assert not isinstance(doc_default, (bool, str)), f'{name}: write {kind}'
            assert isinstance(doc_default, int) == isinstance(default, int), \
                f'{name}: write the default as {kind}'
            assert same_number(doc_default, default), f'{name}: {doc_default} != {default}'
        if bounds is None:
            assert row['range'].strip() in ('-', ''), f'{name}: the code declares no range'
        else:
            m = re.match(r'\s*(\S+) to (\S+)', row['range'])
            assert m, f'{name}: range {row["range"]!r} does not begin "LOW to HIGH"'
            low, high = (float(parse_value(v)) for v in m.groups())
            assert same_number(low, bounds[0]) and same_number(high, bounds[1]), \
                f'{name}: range {low} to {high} != {tuple(bounds)}'


def test_simulator_node_parameters():
    # Read at test time: defaults may come from g25_dynamics' SimulatorConfig and the
    # joints' ranges from the gangway parameter file.
    from g25_monitor.nodes import simulator_node

    check_parameter_table(r'`simulator_node` parameters', simulator_node)


def test_fatigue_node_parameters():
    from g25_monitor.nodes import fatigue_node

    check_parameter_table(r'`fatigue_node` parameters', fatigue_node)


def test_planned_parameters_are_not_declared():
    from g25_monitor.nodes import fatigue_node, simulator_node

    text = section(r'^7\. Node parameters')
    m = re.search(r'\*\*Planned parameters:\*\*(.*?)(\n\n|$)', text, re.S)
    planned = set(re.findall(r'`(\w+)`', m.group(1))) if m else set()
    declared = set(simulator_node.PARAMETERS) | set(fatigue_node.PARAMETERS)
    assert not planned & declared, 'a parameter marked planned is declared: update the page'


# -- executables and launch -------------------------------------------------------------------

def test_executables_are_the_console_scripts():
    scripts = set(re.findall(r"'([\w-]+)\s*=\s*[\w.]+:\w+'", (ROOT / 'setup.py').read_text()))
    rows = table(section(r'^6\. Executables'), 'executable')
    assert {code(r['executable']) for r in rows} == scripts


def test_launch_arguments():
    tree = ast.parse((ROOT / 'launch' / 'monitor.launch.py').read_text())
    declared = {node.args[0].value for node in ast.walk(tree)
                if isinstance(node, ast.Call) and getattr(node.func, 'id', None)
                == 'DeclareLaunchArgument'}
    present, planned = split_planned(table(section(r'^6\. Executables'), 'launch argument'),
                                     'launch argument')
    assert set(present) == declared
    assert not set(planned) & declared


# -- the g25 command line ---------------------------------------------------------------------

def parser_commands():
    """``{sub-command: {option or positional metavar, ...}}`` of the ``g25`` parser."""
    from g25_monitor.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    commands = {}
    for name, p in sub.choices.items():
        names = set()
        for action in p._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            if action.option_strings:
                names.update(o for o in action.option_strings if o.startswith('--'))
            else:
                names.add(action.metavar or action.dest)
        commands[name] = names
    return commands, sub


def documented_commands():
    """``{sub-command: (planned?, {option: row})}`` from the ``### g25 NAME`` sections."""
    text = section(r'^8\. The `g25` command line')
    found = {}
    for m in re.finditer(r'^### g25 (\S+)(.*)$', text, re.M):
        found[m.group(1)] = bool(PLANNED.search(m.group(2)))
    return found


def option_rows(command):
    """(options documented as existing, options documented as planned) of ``g25 command``;
    a positional argument is named by its metavar."""
    present, planned = {}, {}
    for row in table(section(rf'^g25 {re.escape(command)}\b'), 'option'):
        first = code(row['option']).split()[0]
        (planned if is_planned(row) else present)[first] = row
    return present, planned


def test_sub_commands_are_the_parsers():
    commands, _ = parser_commands()
    documented = documented_commands()
    present = {name for name, planned in documented.items() if not planned}
    planned = {name for name, planned in documented.items() if planned}
    assert present == set(commands)
    assert not planned & set(commands), 'a sub-command marked planned exists: update the page'


def test_options_of_every_sub_command():
    commands, _ = parser_commands()
    common = {code(r['option']).split()[0]
              for r in table(section(r'^Options of every sub-command'), 'option')}
    for name, names in commands.items():
        present, planned = option_rows(name)
        assert set(present) | common == names, f'g25 {name}: documented and parsed options differ'
        assert not set(planned) & names, f'g25 {name}: an option marked planned exists'


def test_simulate_cases_are_the_parsers_choices():
    _, sub = parser_commands()
    case = next(a for a in sub.choices['simulate']._actions if a.dest == 'case')
    rows = table(section(r'^g25 simulate'), 'case')
    present, planned = split_planned(rows, 'case')
    assert set(present) == set(case.choices)
    assert not set(planned) & set(case.choices)


def test_timeseries_csv_header():
    simulate = importlib.import_module('g25_monitor.commands.simulate')
    columns = getattr(simulate, 'CSV_COLUMNS', None)
    if columns is None:
        pytest.skip('g25_monitor.commands.simulate has no CSV_COLUMNS any more')
    headers = re.findall(r'^(time_s,[\w,]+)$', section(r'^9\. File formats'), re.M)
    assert headers == [','.join(columns)]


# -- the page itself --------------------------------------------------------------------------

def test_page_stays_inside_the_repository():
    text = doc_text()
    assert '../shared' not in text and '/work/' not in text
    for target in re.findall(r'\]\(([^)#]+)', text):
        if '://' not in target:
            assert (DOC.parent / target).exists(), f'broken link {target}'
