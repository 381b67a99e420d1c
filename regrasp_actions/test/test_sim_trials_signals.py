"""sim_trials ends its running trial when it is told to stop (SIGTERM, as from `timeout`, and SIGINT): no roslaunch,
node or client of the trial stays behind. Runs one real trial of the simulated lab (about 30 s)."""
import os
import re
import signal
import subprocess
import tempfile
import time
import unittest


def processes_of(port):
    """PIDs whose ROS_MASTER_URI is on ``port`` (every process of a trial: roslaunch gives its nodes the master as
    http://<hostname>:<port>/, sim_trials gives roslaunch and the client http://127.0.0.1:<port>)."""
    pattern = re.compile(rb'^ROS_MASTER_URI=http://[^:/]+:%d/?$' % port)
    out = []
    for pid in os.listdir('/proc'):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            with open('/proc/%s/environ' % pid, 'rb') as f:
                if any(pattern.match(entry) for entry in f.read().split(b'\0')):
                    out.append(int(pid))
        except OSError:
            pass
    return out


class SimTrialsSignalTest(unittest.TestCase):

    def stop_during_a_trial(self, sig):
        logs = tempfile.mkdtemp(prefix='sim_trials_signal_')
        tool = subprocess.Popen(['rosrun', 'regrasp_actions', 'sim_trials', '--n', '3', '--keep-logs', logs],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)
        log = os.path.join(logs, 'trial_000.log')
        port, nodes = None, []
        deadline = time.time() + 60
        while time.time() < deadline and len(nodes) < 10:   # roslaunch and its nodes are up
            time.sleep(0.5)
            if port is None and os.path.exists(log):
                found = re.search(r'ROS_MASTER_URI=http://127.0.0.1:(\d+)', open(log).read())
                port = int(found.group(1)) if found else None
            if port is not None:
                nodes = processes_of(port)
        # master, rosout, roslaunch, the client and the sim.launch nodes (ten of them)
        self.assertGreaterEqual(len(nodes), 10, 'the trial did not start within 60 s (%d processes)' % len(nodes))
        tool.send_signal(sig)
        out, _ = tool.communicate(timeout=90)
        # sim_trials returns once it has signalled them; on a loaded machine they may need a few seconds to go.
        deadline = time.time() + 15.0
        left = processes_of(port)
        while left and time.time() < deadline:
            time.sleep(0.5)
            left = processes_of(port)
        for pid in left:   # never leave them behind, whatever the verdict
            os.kill(pid, signal.SIGKILL)
        self.assertEqual(left, [], 'processes of the trial still running after %s' % signal.Signals(sig).name)
        self.assertEqual(tool.returncode, 130, out)
        self.assertIn('its launch and client are ended', out)

    def test_sigterm_ends_the_trial(self):
        self.stop_during_a_trial(signal.SIGTERM)

    def test_sigint_ends_the_trial(self):
        self.stop_during_a_trial(signal.SIGINT)


if __name__ == '__main__':
    unittest.main()
