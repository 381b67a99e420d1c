"""The WSG50 emulator (tactile_sim.wsg50_emulator) over TCP, without ROS, with a client that talks like the
driver's cmd_submit (send one frame; read replies, again while E_CMD_PENDING)."""
import socket
import struct
import threading
import time
import unittest

from tactile_sim import wsg50
from tactile_sim import wsg50_protocol as p
from tactile_sim.wsg50_emulator import Wsg50Emulator


class DriverClient(object):
    """cmd_submit of wsg_50_driver's cmd.c, over a socket."""

    def __init__(self, port):
        self.sock = socket.create_connection(('127.0.0.1', port), timeout=5.0)
        self.decoder = p.FrameDecoder()
        self.frames = []

    def receive(self):
        while not self.frames:
            data = self.sock.recv(4096)
            if not data:
                raise EOFError('emulator closed the connection')
            self.frames += self.decoder.feed(data)
        return self.frames.pop(0)

    def submit(self, cmd_id, payload=b'', pending=True):
        """[(status, data), ...] of every reply, the final one last; and the seconds it took."""
        start = time.monotonic()
        self.sock.sendall(p.encode_frame(cmd_id, payload))
        replies = []
        while True:
            frame = self.receive()
            assert frame.id == cmd_id, 'reply id 0x%02X to command 0x%02X' % (frame.id, cmd_id)
            assert not frame.error, frame.error
            replies.append(p.split_reply(frame.payload))
            if not (pending and replies[-1][0] == p.E_CMD_PENDING):
                return replies, time.monotonic() - start

    def status(self, cmd_id, payload=b'', pending=True):
        return self.submit(cmd_id, payload, pending)[0][-1][0]

    def query_float(self, cmd_id):
        (status, data), = self.submit(cmd_id, b'\x00\x00\x00', pending=False)[0]
        assert status == p.E_SUCCESS, p.status_name(status)
        return p.unpack_floats(data, 1)[0]

    def close(self):
        self.sock.close()


def wait_connected(emu, timeout=2.0):
    deadline = time.monotonic() + timeout
    while not emu.fingers().connected:
        assert time.monotonic() < deadline, 'the emulator did not accept the client'
        time.sleep(0.005)


def move_payload(width, speed, flags=0):
    return struct.pack('<Bff', flags, width, speed)


def width_speed(width, speed):
    return struct.pack('<ff', width, speed)


class EmulatorCase(unittest.TestCase):
    object_width = None

    def setUp(self):
        self.logs = []
        self.emu = Wsg50Emulator(object_width=lambda: self.object_width,
                                 log=lambda level, text: self.logs.append((level, text)))
        self.emu.start()
        self.client = DriverClient(self.emu.port)
        wait_connected(self.emu)

    def tearDown(self):
        self.client.close()
        self.emu.close()
        self.assertFalse(self.emu.alive)


class CommandTest(EmulatorCase):

    def test_startup_sequence_of_the_driver(self):
        # main.cpp: homing, tare, then the timer's system state / opening / acceleration / force polls.
        replies, _ = self.client.submit(p.HOMING, b'\x00')
        self.assertEqual([r[0] for r in replies], [p.E_CMD_PENDING, p.E_SUCCESS])
        self.assertEqual(self.client.status(p.TARE), p.E_SUCCESS)
        (status, data), = self.client.submit(p.GET_SYSTEM_STATE, b'\x00\x00\x00', pending=False)[0]
        self.assertEqual(status, p.E_SUCCESS)
        self.assertEqual(len(data), 4)  # the driver wants exactly 6 payload bytes
        flags = struct.unpack('<I', data)[0]
        self.assertTrue(flags & p.SF_REFERENCED)
        self.assertFalse(flags & p.SF_MOVING)
        self.assertAlmostEqual(self.client.query_float(p.GET_OPENING), 110.0)
        (status, data), = self.client.submit(p.GET_ACCELERATION, pending=False)[0]
        self.assertEqual((status, p.unpack_floats(data, 1)[0]), (p.E_SUCCESS, wsg50.ACC_DEFAULT))
        self.assertEqual(self.client.query_float(p.GET_FORCE), 0.0)

    def test_move_takes_the_motion_time(self):
        replies, took = self.client.submit(p.MOVE, move_payload(50.0, 100.0))
        self.assertEqual([r[0] for r in replies], [p.E_CMD_PENDING, p.E_SUCCESS])
        self.assertAlmostEqual(took, 0.62, delta=0.08)  # 60 mm at 100 mm/s, 5000 mm/s^2
        self.assertAlmostEqual(self.client.query_float(p.GET_OPENING), 50.0, places=3)
        # Relative: +10 mm.
        self.assertEqual(self.client.status(p.MOVE, move_payload(10.0, 100.0, flags=1)), p.E_SUCCESS)
        self.assertAlmostEqual(self.client.query_float(p.GET_OPENING), 60.0, places=3)

    def test_fingers_move_during_the_motion(self):
        self.client.sock.sendall(p.encode_frame(p.MOVE, move_payload(10.0, 100.0)))
        self.assertEqual(p.split_reply(self.client.receive().payload)[0], p.E_CMD_PENDING)
        time.sleep(0.5)
        fingers = self.emu.fingers()
        self.assertTrue(fingers.moving)
        self.assertLess(fingers.speed, -50.0)
        self.assertTrue(55.0 < fingers.width < 70.0, fingers.width)
        self.assertEqual(p.split_reply(self.client.receive().payload)[0], p.E_SUCCESS)

    def test_move_out_of_range_and_second_motion(self):
        self.assertEqual(self.client.status(p.MOVE, move_payload(120.0, 100.0)), p.E_RANGE_ERROR)
        self.assertEqual(self.client.status(p.MOVE, move_payload(float('nan'), 100.0)), p.E_INVALID_PARAMETER)
        self.client.sock.sendall(p.encode_frame(p.MOVE, move_payload(0.0, 100.0)))
        self.client.sock.sendall(p.encode_frame(p.GRASP, width_speed(0.0, 100.0)))
        got = [self.client.receive() for _ in range(3)]
        self.assertEqual([(f.id, p.split_reply(f.payload)[0]) for f in got],
                         [(p.MOVE, p.E_CMD_PENDING), (p.GRASP, p.E_ALREADY_RUNNING), (p.MOVE, p.E_SUCCESS)])

    def test_stop_aborts_the_motion(self):
        self.client.sock.sendall(p.encode_frame(p.MOVE, move_payload(0.0, 50.0)))
        self.assertEqual(p.split_reply(self.client.receive().payload)[0], p.E_CMD_PENDING)
        time.sleep(0.3)
        self.client.sock.sendall(p.encode_frame(p.STOP))
        got = [self.client.receive() for _ in range(2)]
        self.assertEqual([(f.id, p.split_reply(f.payload)[0]) for f in got],
                         [(p.MOVE, p.E_CMD_ABORTED), (p.STOP, p.E_SUCCESS)])
        width = self.client.query_float(p.GET_OPENING)
        self.assertTrue(80.0 < width < 100.0, width)
        time.sleep(0.1)
        self.assertEqual(self.client.query_float(p.GET_OPENING), width)

    def test_fast_stop_locks_until_ack(self):
        self.assertEqual(self.client.status(p.FAST_STOP), p.E_SUCCESS)
        self.assertEqual(self.client.status(p.MOVE, move_payload(50.0, 100.0)), p.E_ACCESS_DENIED)
        flags = struct.unpack('<I', self.client.submit(p.GET_SYSTEM_STATE, b'\0\0\0', False)[0][0][1])[0]
        self.assertTrue(flags & p.SF_FAST_STOP)
        self.assertEqual(self.client.status(p.ACK_FAST_STOP, b'kca'), p.E_INVALID_PARAMETER)
        self.assertEqual(self.client.status(p.ACK_FAST_STOP, b'ack'), p.E_SUCCESS)  # what ack_fault() sends
        self.assertEqual(self.client.status(p.MOVE, move_payload(50.0, 100.0)), p.E_SUCCESS)

    def test_grasp_with_nothing(self):
        replies, took = self.client.submit(p.GRASP, width_speed(0.0, 100.0))
        self.assertEqual([r[0] for r in replies], [p.E_CMD_PENDING, p.E_CMD_FAILED])
        self.assertAlmostEqual(took, 1.12, delta=0.1)
        self.assertAlmostEqual(self.client.query_float(p.GET_OPENING), 0.0, places=3)
        (status, data), = self.client.submit(p.GET_GRASPING_STATE, b'\0\0\0', False)[0]
        self.assertEqual((status, data), (p.E_SUCCESS, bytes([p.GS_NO_PART])))

    def test_set_force_acceleration_clamped(self):
        self.assertEqual(self.client.status(p.SET_FORCE_LIMIT, p.pack_float(25.0)), p.E_SUCCESS)
        (status, data), = self.client.submit(p.GET_FORCE_LIMIT, pending=False)[0]
        self.assertEqual(p.unpack_floats(data, 1)[0], 25.0)
        self.assertEqual(self.client.status(p.SET_FORCE_LIMIT, p.pack_float(500.0)), p.E_SUCCESS)
        self.assertEqual(self.emu.model.force_setting, wsg50.FORCE_MAX)
        self.assertEqual(self.client.status(p.SET_ACCELERATION, p.pack_float(1000.0)), p.E_SUCCESS)
        self.assertEqual(self.emu.model.acc, 1000.0)
        self.assertEqual(self.client.status(p.SET_ACCELERATION, p.pack_float(float('inf'))), p.E_INVALID_PARAMETER)

    def test_bad_frames_answered_never_fatal(self):
        frame = bytearray(p.encode_frame(p.GET_OPENING, b'\0\0\0'))
        frame[-2] ^= 0x55
        self.client.sock.sendall(bytes(frame))
        bad = self.client.receive()
        self.assertEqual((bad.id, p.split_reply(bad.payload)[0]), (p.GET_OPENING, p.E_CHECKSUM_ERROR))
        self.assertEqual(self.client.status(p.MOVE, b'\x00\x01'), p.E_CMD_FORMAT_ERROR)
        self.assertEqual(self.client.status(0x99), p.E_CMD_UNKNOWN)
        self.assertEqual(self.client.status(p.HOMING, b'\x07'), p.E_INVALID_PARAMETER)
        self.assertEqual(self.client.status(p.GET_OPENING, b'\x01\x0a\x00', pending=False), p.E_FEATURE_NOT_SUPPORTED)
        self.client.sock.sendall(b'garbage without a preamble')
        self.assertEqual(self.client.submit(p.LOOP, b'hi', pending=False)[0], [(p.E_SUCCESS, b'hi')])
        self.assertTrue(any('checksum' in text for _, text in self.emu.errors))
        self.assertTrue(self.emu.alive)


class ObjectTest(EmulatorCase):
    object_width = 30.0

    def test_grasp_holds_the_part(self):
        self.assertEqual(self.client.status(p.SET_FORCE_LIMIT, p.pack_float(20.0)), p.E_SUCCESS)
        replies, took = self.client.submit(p.GRASP, width_speed(0.0, 100.0))
        self.assertEqual([r[0] for r in replies], [p.E_CMD_PENDING, p.E_SUCCESS])
        self.assertAlmostEqual(took, 0.8, delta=0.1)  # 80 mm to the part
        self.assertAlmostEqual(self.client.query_float(p.GET_OPENING), 30.0, places=3)
        self.assertEqual(self.client.query_float(p.GET_FORCE), 20.0)
        fingers = self.emu.fingers()
        self.assertTrue(fingers.holding)
        self.assertEqual(fingers.status, wsg50.HOLDING)
        self.assertEqual(self.client.status(p.RELEASE, width_speed(80.0, 100.0)), p.E_SUCCESS)
        self.assertEqual(self.client.query_float(p.GET_FORCE), 0.0)
        self.assertAlmostEqual(self.client.query_float(p.GET_OPENING), 80.0, places=3)

    def test_move_onto_the_part_is_blocked(self):
        self.assertEqual(self.client.status(p.MOVE, move_payload(10.0, 100.0, flags=2)), p.E_AXIS_BLOCKED)
        self.assertAlmostEqual(self.client.query_float(p.GET_OPENING), 30.0, places=3)


class FaultTest(EmulatorCase):

    def test_fail_next(self):
        self.emu.fail_next(p.E_CMD_FAILED)
        self.assertEqual(self.client.query_float(p.GET_OPENING), 110.0)  # queries are not hit
        self.assertEqual(self.client.status(p.MOVE, move_payload(50.0, 100.0)), p.E_CMD_FAILED)
        self.assertEqual(self.emu.fingers().width, 110.0)
        self.assertEqual(self.client.status(p.MOVE, move_payload(50.0, 100.0)), p.E_SUCCESS)
        self.assertRaises(ValueError, self.emu.fail_next, 0)
        self.assertRaises(ValueError, self.emu.fail_next, p.E_CMD_PENDING)

    def test_fail_next_with_fast_stop_needs_ack(self):
        self.emu.fail_next(p.E_TIMEOUT, fast_stop=True)
        self.assertEqual(self.client.status(p.GRASP, width_speed(0.0, 100.0)), p.E_TIMEOUT)
        self.assertEqual(self.client.status(p.GRASP, width_speed(0.0, 100.0)), p.E_ACCESS_DENIED)
        self.assertEqual(self.client.status(p.ACK_FAST_STOP, b'ack'), p.E_SUCCESS)
        self.assertEqual(self.client.status(p.MOVE, move_payload(100.0, 100.0)), p.E_SUCCESS)

    def test_answer_late(self):
        self.emu.answer_late(0.4)
        replies, took = self.client.submit(p.SET_FORCE_LIMIT, p.pack_float(30.0))
        self.assertEqual(replies, [(p.E_SUCCESS, b'')])
        self.assertAlmostEqual(took, 0.4, delta=0.08)
        _, took = self.client.submit(p.SET_FORCE_LIMIT, p.pack_float(30.0))
        self.assertLess(took, 0.1)
        self.emu.answer_late(0.3)
        replies, took = self.client.submit(p.MOVE, move_payload(50.0, 100.0))
        self.assertEqual([r[0] for r in replies], [p.E_CMD_PENDING, p.E_SUCCESS])
        self.assertAlmostEqual(took, 0.62 + 0.3, delta=0.1)
        self.assertRaises(ValueError, self.emu.answer_late, -1.0)

    def test_drop_connection_and_reconnect(self):
        self.assertTrue(self.emu.drop_connection(reset=True))
        deadline = time.monotonic() + 2.0
        while self.emu.fingers().connected and time.monotonic() < deadline:
            time.sleep(0.01)
        with self.assertRaises(ConnectionResetError):  # an RST: the driver's recv fails (it quits)
            self.client.query_float(p.GET_OPENING)
        self.assertFalse(self.emu.drop_connection())  # nobody to drop
        self.client.close()
        self.client = DriverClient(self.emu.port)
        self.assertEqual(self.client.query_float(p.GET_OPENING), 110.0)
        wait_connected(self.emu)
        self.assertTrue(self.emu.drop_connection(reset=False))
        self.assertRaises(EOFError, self.client.receive)  # an orderly close: recv returns 0
        self.assertEqual(self.emu.connections, 2)

    def test_dropped_client_mid_motion_stops_the_fingers(self):
        self.client.sock.sendall(p.encode_frame(p.MOVE, move_payload(0.0, 50.0)))
        self.assertEqual(p.split_reply(self.client.receive().payload)[0], p.E_CMD_PENDING)
        self.client.close()
        time.sleep(0.3)
        self.assertFalse(self.emu.fingers().moving)
        self.client = DriverClient(self.emu.port)
        self.assertEqual(self.client.status(p.MOVE, move_payload(100.0, 100.0)), p.E_SUCCESS)

    def test_close_stops_the_thread_with_a_client(self):
        self.emu.close()
        self.assertFalse(self.emu.alive)
        self.assertRaises(OSError, socket.create_connection, ('127.0.0.1', self.emu.port), 0.5)


class LingerTest(EmulatorCase):

    def test_close_serves_the_client_until_it_goes(self):
        closer = threading.Thread(target=self.emu.close, kwargs={'linger': 2.0})
        start = time.monotonic()
        closer.start()
        time.sleep(0.2)
        self.assertEqual(self.client.status(p.DISCONNECT, pending=False), p.E_SUCCESS)  # the driver's goodbye
        self.client.close()
        closer.join(3.0)
        self.assertFalse(self.emu.alive)
        self.assertLess(time.monotonic() - start, 1.0)


class ConfigTest(unittest.TestCase):

    def test_bad_arguments(self):
        self.assertRaises(ValueError, Wsg50Emulator, port=70000)
        self.assertRaises(ValueError, Wsg50Emulator, no_part_status=p.E_CMD_PENDING)
        emu = Wsg50Emulator(no_part_status=p.E_SUCCESS)
        emu.start()
        try:
            client = DriverClient(emu.port)
            self.assertEqual(client.status(p.GRASP, width_speed(0.0, 420.0)), p.E_SUCCESS)
            client.close()
            taken = socket.socket()
            self.assertRaises(OSError, taken.bind, ('127.0.0.1', emu.port))
            taken.close()
        finally:
            emu.close()


if __name__ == '__main__':
    unittest.main()
