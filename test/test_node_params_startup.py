"""Start-up parameters of the three executables: a value out of range, of the wrong type or a
parameter unknown to the node is one FATAL line naming it and exit status 2, no traceback;
SIGINT ends each with status 0 (over DDS on loopback: the nodes run as subprocesses)."""
import subprocess
import sys
import time

import pytest

from ros_streams import stop, wait_until

pytestmark = pytest.mark.ros

MODULES = {'simulator_node': 'g25_monitor.nodes.simulator_node',
           'fatigue_node': 'g25_monitor.nodes.fatigue_node',
           'monitor': 'g25_monitor.nodes.monitor'}
BAD = {  # executable: [(arguments, the parameter the one fatal line names)]
    'simulator_node': [(['-p', 'initial_telescope_m:=30.0'], 'initial_telescope_m'),
                       (['-p', 'vertical_modes:=six'], 'vertical_modes'),
                       (['-p', 'simulator_node:no_such_parameter:=1'], 'no_such_parameter')],
    'fatigue_node': [(['-p', 'checkpoint_interval_s:=0.0'], 'checkpoint_interval_s'),
                     (['-p', 'publish_period_s:=1'], 'publish_period_s'),
                     (['-p', 'fatigue_node:state_file:=x.json'], 'state_file')],
    'monitor': [(['-p', 'simulator_node:max_gap_s:=-1.0'], 'max_gap_s'),
                (['-p', 'fatigue_node:log_enabled:=3'], 'log_enabled'),
                (['-p', 'simulator_node:state_path:=x.json'], 'state_path'),
                (['-p', 'no_node_declares_this:=1'], 'no_node_declares_this')],
}


def run(env, executable, args, tmp_path):
    """The command line of ``executable`` with its own test parameters and ``args``."""
    sim = ['-p', 'length_spacing_m:=1.0']
    fat = ['-p', f'state_path:={tmp_path}/state.json', '-p', f'log_dir:={tmp_path}/logs']
    own = {'simulator_node': sim, 'fatigue_node': fat, 'monitor': sim + fat}[executable]
    return [sys.executable, '-m', MODULES[executable], '--ros-args', *own, *args]


@pytest.mark.parametrize('executable,args,name',
                         [(e, a, n) for e, cases in BAD.items() for a, n in cases])
def test_bad_start_up_parameter_is_one_fatal_line(ros_env, tmp_path, executable, args, name):
    result = subprocess.run(run(ros_env, executable, args, tmp_path), env=ros_env,
                            capture_output=True, text=True, timeout=120)
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    assert 'Traceback' not in output, output
    fatal = [line for line in output.splitlines() if '[FATAL]' in line]
    assert len(fatal) == 1, output
    assert f"'{name}'" in fatal[0], output


@pytest.mark.parametrize('executable', sorted(MODULES))
def test_sigint_exits_0(ros_env, tmp_path, executable):
    """SIGINT at several moments of the spin (the node has logged its start), its timers
    publishing every 0.1 s: status 0, no traceback and no FATAL or ERROR line each time (it
    was 1 with an EventsExecutor RuntimeError now and then, and then a FATAL 'publisher's
    context is invalid' from a timer that the signal caught publishing, 1 stop in 11)."""
    fast = ['-p', 'diagnostics_period_s:=0.1']
    if executable != 'simulator_node':
        fast += ['-p', 'publish_period_s:=0.1']
    for n, delay in enumerate((1.5, 1.8, 2.6, 3.3, 4.1)):  # construction over by then
        log = tmp_path / f'{executable}_{n}.log'
        with open(log, 'wb') as out:
            process = subprocess.Popen(
                run(ros_env, executable, fast, tmp_path),
                env=ros_env, stdout=out, stderr=subprocess.STDOUT)
            wait_until(lambda: '[INFO]' in log.read_text() or process.poll() is not None,
                       60.0, 'the node to start')
            time.sleep(delay)
            status = stop(process)
        text = log.read_text()
        assert status == 0, f'after {delay} s: {text}'
        assert 'Traceback' not in text, text
        assert '[FATAL]' not in text and '[ERROR]' not in text, text
