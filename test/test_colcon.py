"""``colcon build`` of the package (default isolated layout) installs the three executables,
the params files and the launch file."""
import os
from pathlib import Path
import py_compile
import shutil
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_colcon_build_installs_the_executables(tmp_path):
    source = tmp_path / 'src' / 'g25_monitor'
    shutil.copytree(REPO, source, ignore=shutil.ignore_patterns('.git', 'bags', '__pycache__',
                                                                 '*.egg-info', 'build', 'install'))
    env = {**os.environ, 'AMENT_PREFIX_PATH': sys.prefix}
    result = subprocess.run(
        [sys.executable, '-m', 'colcon', 'build', '--base-paths', str(tmp_path / 'src'),
         '--build-base', str(tmp_path / 'build'), '--install-base', str(tmp_path / 'install')],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    prefix = tmp_path / 'install' / 'g25_monitor'
    site = next(prefix.glob('lib/python3*/site-packages'))
    (entry_points,) = site.glob('*.egg-info/entry_points.txt')
    for name, target in (('simulator_node', 'g25_monitor.nodes.simulator_node:main'),
                         ('fatigue_node', 'g25_monitor.nodes.fatigue_node:main'),
                         ('monitor', 'g25_monitor.nodes.monitor:main')):
        script = prefix / 'lib' / 'g25_monitor' / name
        assert os.access(script, os.X_OK), script
        assert f"'console_scripts', '{name}'" in script.read_text()
        assert f'{name} = {target}' in entry_points.read_text()
    share = prefix / 'share' / 'g25_monitor'
    assert (share / 'config' / 'monitor.yaml').read_text() == \
        (REPO / 'config' / 'monitor.yaml').read_text()
    assert (share / 'package.xml').is_file()
    assert (tmp_path / 'install' / 'g25_monitor' / 'share' / 'ament_index' / 'resource_index' /
            'packages' / 'g25_monitor').is_file()
    py_compile.compile(str(share / 'launch' / 'monitor.launch.py'), doraise=True,
                       cfile=str(tmp_path / 'launch.pyc'))
    # The installed modules import from the install prefix (not the source tree).
    check = subprocess.run(
        [sys.executable, '-c', 'import g25_monitor.nodes.simulator_node as s, '
         'g25_monitor.nodes.fatigue_node as f, g25_monitor.nodes.monitor as m; '
         'print(s.__file__, f.__file__, m.__file__)'],
        cwd=tmp_path, env={**env, 'PYTHONPATH': str(site)}, capture_output=True, text=True,
        timeout=120)
    assert check.returncode == 0, check.stderr
    assert all(path.startswith(str(site)) for path in check.stdout.split())
