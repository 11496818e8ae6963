"""The layers: what each package may import.

g25_dynamics and g25_fatigue (the core) import only the standard library, numpy, scipy, numba
and themselves; g25_io anything but rclpy and g25_monitor; only g25_monitor.nodes uses rclpy
and the ROS message packages. Checked twice: every module but g25_monitor.nodes.* imports in a
process where rclpy cannot be imported, and every module's import statements (parsed with
``ast``, those inside functions too) name only what its layer allows.
"""
import ast
import json
from pathlib import Path
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ('g25_dynamics', 'g25_fatigue', 'g25_io', 'g25_monitor')
NUMERICS = {'numpy', 'scipy', 'numba'}
ROS_PACKAGES = {'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'rosidl_runtime_py',
                'rosbag2_py', 'launch', 'launch_ros', 'ament_index_python'}
"""Top-level ROS 2 Python packages besides the message packages (``*_msgs``, ``*_srvs``)."""


def module_names():
    """Dotted names of every module of PACKAGES (a package by its own name)."""
    names = []
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob('*.py')):
            parts = path.relative_to(REPO).with_suffix('').parts
            names.append('.'.join(parts[:-1] if parts[-1] == '__init__' else parts))
    return names


MODULES = module_names()


def is_node_module(name):
    return name == 'g25_monitor.nodes' or name.startswith('g25_monitor.nodes.')


def is_ros(top):
    return top in ROS_PACKAGES or top.endswith(('_msgs', '_srvs'))


def imported(name):
    """Every module name an import statement of module ``name`` names (relative ones resolved)."""
    path = REPO.joinpath(*name.split('.'))
    path = path / '__init__.py' if path.is_dir() else path.with_suffix('.py')
    package = name if path.name == '__init__.py' else name.rpartition('.')[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')[:len(package.split('.')) - node.level + 1]
                module = '.'.join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            found.add(module)
            # ``from pkg import mod`` may import a module: check it as pkg.mod as well.
            folder = REPO.joinpath(*module.split('.'))
            found.update(f'{module}.{alias.name}' for alias in node.names
                         if (folder / f'{alias.name}.py').is_file()
                         or (folder / alias.name).is_dir())
    return found


def refusal(name, target):
    """Why module ``name`` may not import ``target``, or None if it may."""
    layer, top = name.split('.')[0], target.split('.')[0]
    if is_ros(top):
        return None if is_node_module(name) else 'ROS outside g25_monitor.nodes'
    if top in sys.stdlib_module_names:
        return None
    if layer in ('g25_dynamics', 'g25_fatigue'):
        if top in NUMERICS or top == layer:
            return None
        return f'{layer} imports only the standard library, numpy, scipy, numba and itself'
    if layer == 'g25_io' and top == 'g25_monitor':
        return 'g25_io imports no g25_monitor'
    if is_node_module(target) and not is_node_module(name):
        return 'g25_monitor.nodes (rclpy) imported from outside it'
    return None


@pytest.mark.parametrize('name', MODULES)
def test_imports_respect_the_layers(name):
    bad = sorted(f'{target}: {why}' for target in imported(name)
                 if (why := refusal(name, target)) is not None)
    assert not bad, f'{name} imports ' + '; '.join(bad)


IMPORT_WITHOUT_RCLPY = '''
import importlib, json, sys, traceback

class NoRclpy:
    """Meta-path finder: rclpy and its submodules cannot be imported."""
    def find_spec(self, name, path=None, target=None):
        if name == 'rclpy' or name.startswith('rclpy.'):
            raise ImportError(f'No module named {name!r} (blocked by test_layers)', name=name)
        return None

sys.meta_path.insert(0, NoRclpy())
failed = {}
for name in json.loads(sys.argv[1]):
    try:
        importlib.import_module(name)
    except BaseException as exc:
        failed[name] = ''.join(traceback.format_exception_only(exc)).strip()
print(json.dumps(failed))
'''


def test_every_module_but_the_nodes_imports_without_rclpy():
    names = [name for name in MODULES if not is_node_module(name) or name == 'g25_monitor.nodes']
    assert {'g25_dynamics.params', 'g25_io.params_file', 'g25_monitor.cli'} <= set(names)
    result = subprocess.run([sys.executable, '-c', IMPORT_WITHOUT_RCLPY, json.dumps(names)],
                            cwd=REPO, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    failed = json.loads(result.stdout.splitlines()[-1])
    assert not failed, '\n'.join(f'{name}: {why}' for name, why in failed.items())
