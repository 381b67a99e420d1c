"""tactile_regrasp_common.testing: the tests' polling and free port."""
import socket
import threading
import unittest

from tactile_regrasp_common.testing import free_port, wait_for


class FakeClock(object):
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t

    def sleep(self, dt):
        self.t += dt


class WaitForTest(unittest.TestCase):

    def test_returns_the_first_true_value(self):
        values = iter([0, None, '', 7, 8])
        clock = FakeClock()
        self.assertEqual(wait_for(lambda: next(values), 1.0, clock=clock, sleep=clock.sleep, step=0.1), 7)
        self.assertAlmostEqual(clock.t, 0.3)

    def test_timeout_returns_the_last_value_or_names_what_was_awaited(self):
        clock = FakeClock()
        self.assertEqual(wait_for(lambda: 0, 1.0, clock=clock, sleep=clock.sleep, step=0.25), 0)
        self.assertAlmostEqual(clock.t, 1.0)
        with self.assertRaisesRegex(AssertionError, 'timed out after 0.5 s waiting for the gripper'):
            wait_for(lambda: False, 0.5, 'the gripper', clock=clock, sleep=clock.sleep)

    def test_holds_the_lock_and_calls_each_before_every_poll(self):
        lock, calls = threading.Lock(), []

        def condition():
            self.assertTrue(lock.locked())
            return len(calls) >= 3
        clock = FakeClock()
        self.assertTrue(wait_for(condition, 1.0, lock=lock, each=lambda: calls.append(1), clock=clock,
                                 sleep=clock.sleep))
        self.assertEqual(len(calls), 3)


class FreePortTest(unittest.TestCase):

    def test_the_port_can_be_bound(self):
        port = free_port()
        self.assertTrue(1024 <= port <= 65535)
        s = socket.socket()
        try:
            s.bind(('127.0.0.1', port))
        finally:
            s.close()


if __name__ == '__main__':
    unittest.main()
