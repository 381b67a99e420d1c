"""Plumbing for the stack's tests and tools (no ROS imports): polling for a condition, a free TCP port.

Every package's rostest checks, sim_trials and the demos use these, so that a wait has one meaning: poll,
give up at a deadline, name what was awaited.
"""
import socket
import sys
import time


def free_port(host='127.0.0.1'):
    """A TCP port that was free on ``host`` a moment ago (bound, read and closed)."""
    s = socket.socket()
    try:
        s.bind((host, 0))
        return s.getsockname()[1]
    finally:
        s.close()


def wait_for(condition, timeout, what=None, step=0.02, lock=None, each=None, clock=None, sleep=None):
    """Polls ``condition()`` every ``step`` s until it returns a true value, and returns that value.

    ``lock``: held while ``condition`` runs (a test's callbacks fill what it reads). ``each``: called before every
    poll (e.g. to nudge a simulation). ``clock`` / ``sleep``: time.monotonic / time.sleep by default; pass
    rospy.get_time / rospy.sleep to wait in ROS (simulated) time. When rospy is already imported, a ROS
    shutdown ends the wait as a timeout does. After ``timeout`` s: with ``what``, AssertionError('timed out
    after T s waiting for WHAT'); without it, the last value (false).
    """
    clock = clock or time.monotonic
    sleep = sleep or time.sleep
    rospy = sys.modules.get('rospy')
    deadline = clock() + timeout

    def poll():
        if each is not None:
            each()
        if lock is None:
            return condition()
        with lock:
            return condition()

    value = poll()
    while not value and clock() < deadline and not (rospy is not None and rospy.is_shutdown()):
        sleep(step)
        value = poll()
    if not value and what is not None:
        raise AssertionError('timed out after %.1f s waiting for %s' % (timeout, what))
    return value
