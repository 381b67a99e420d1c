"""sim_trials ends its running trial when it is told to stop (SIGTERM, as from `timeout`, and SIGINT): no roslaunch,
node or client of the trial stays behind. Runs one real trial of the simulated lab (about 30 s)."""
import os
import re
import signal
import subprocess
import tempfile
import time
import unittest


def processes_with(text):
    """PIDs whose environment contains ``text`` (every process of a trial carries its ROS_MASTER_URI)."""
    out = []
    for pid in os.listdir('/proc'):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            with open('/proc/%s/environ' % pid, 'rb') as f:
                if text.encode() in f.read().split(b'\0'):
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
        uri, nodes = None, []
        deadline = time.time() + 60
        while time.time() < deadline and len(nodes) < 5:   # roslaunch and its nodes are up
            time.sleep(0.5)
            if uri is None and os.path.exists(log):
                found = re.search(r'ROS_MASTER_URI=(\S+)', open(log).read())
                uri = found.group(1) if found else None
            if uri is not None:
                nodes = processes_with('ROS_MASTER_URI=' + uri)
        self.assertGreaterEqual(len(nodes), 5, 'the trial did not start within 60 s')
        tool.send_signal(sig)
        out, _ = tool.communicate(timeout=90)
        self.assertEqual(tool.returncode, 130, out)
        self.assertIn('its launch and client are ended', out)
        left = processes_with('ROS_MASTER_URI=' + uri)
        for pid in left:
            os.kill(pid, signal.SIGKILL)
        self.assertEqual(left, [], 'processes of the trial still running after %s' % signal.Signals(sig).name)

    def test_sigterm_ends_the_trial(self):
        self.stop_during_a_trial(signal.SIGTERM)

    def test_sigint_ends_the_trial(self):
        self.stop_during_a_trial(signal.SIGINT)


if __name__ == '__main__':
    unittest.main()
