"""The disk cache of the length grid and the prepared transitions (g25_dynamics.transitions):
a process that finds them gives what one that builds them gives; a damaged cache is built
again; a cache that cannot be written changes nothing but the time."""
import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from g25_dynamics import transitions

REPO = Path(__file__).resolve().parents[1]
# A child process: prepare the transitions of a coarse configuration and print digests of
# the grid's modal data and of every transition filed.
CHILD = '''
import hashlib, numpy as np
from g25_dynamics import transitions
from g25_dynamics.simulator import SimulatorConfig
from g25_io.params_file import load_params
params, config = load_params(), SimulatorConfig(length_spacing_m=1.0)
transitions.prepare_transitions(params, config)
grid = transitions.length_grid(params, 1.0, config.vertical_modes, config.horizontal_modes)
h = hashlib.sha256()
for plane in grid.vertical + grid.horizontal:
    h.update(plane.omega.tobytes()); h.update(plane.outputs.tobytes())
for system in transitions.plane_systems(params, config):
    h.update(system.slot.tobytes())
    for slot in np.unique(system.slot[system.slot >= 0]):
        h.update(system.A[slot].tobytes()); h.update(system.B[slot].tobytes())
print(h.hexdigest())
'''


def run_child(cache):
    env = dict(os.environ, G25_CACHE_DIR=str(cache),
               PYTHONPATH=os.pathsep.join(filter(None, [str(REPO), os.environ.get('PYTHONPATH')])))
    return subprocess.run([sys.executable, '-c', CHILD], env=env, capture_output=True,
                          text=True, check=True).stdout.strip()


@pytest.mark.slow
def test_a_cached_start_equals_a_built_one_and_damage_is_rebuilt(tmp_path):
    built = run_child(tmp_path / 'cache')
    files = sorted((tmp_path / 'cache').glob('*.pickle'))
    assert [f.name.split('-')[0] for f in files] == ['grid', 'transitions']
    assert run_child(tmp_path / 'cache') == built  # from the cache
    for f in files:  # damaged: cut short
        f.write_bytes(f.read_bytes()[:1000])
    assert run_child(tmp_path / 'cache') == built
    assert all(f.stat().st_size > 1000 for f in files)  # and written whole again
    unwritable = tmp_path / 'file'
    unwritable.write_text('a file where the cache folder should be')
    assert run_child(unwritable) == built


def test_the_key_and_the_source_select_the_entry(tmp_path, monkeypatch):
    monkeypatch.setenv('G25_CACHE_DIR', str(tmp_path))
    calls = []

    def build(value):
        calls.append(value)
        return np.full(3, value)
    assert transitions.disk_cached('x', ('a', 1), lambda: build(1.0))[0] == 1.0
    assert transitions.disk_cached('x', ('a', 1), lambda: build(2.0))[0] == 1.0
    assert transitions.disk_cached('x', ('a', 2), lambda: build(3.0))[0] == 3.0
    monkeypatch.setattr(transitions, 'SOURCE_DIGEST', 'other code')
    assert transitions.disk_cached('x', ('a', 1), lambda: build(4.0))[0] == 4.0
    assert calls == [1.0, 3.0, 4.0]
