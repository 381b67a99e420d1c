"""The WSG50 binary protocol (tactile_sim.wsg50_protocol): CRC and framing as wsg_50_driver's checksum.cpp / msg.c."""
import os
import random
import shutil
import struct
import subprocess
import tempfile
import unittest

from tactile_sim import wsg50_protocol as p

VENDOR = os.environ.get('WSG50_VENDOR_DRIVER', os.path.join(
    os.path.dirname(__file__), '..', '..', '..', '..', '..', 'shared', 'vendor', 'wsg50-ros-pkg', 'wsg_50_driver'))

# Known answers, computed with the driver's own checksum.cpp (checksum_crc16, start 0xFFFF) in a C harness.
KNOWN_CRC = {
    'aaaaaa': 0x50F5,
    'aaaaaa20010000': 0x838F,                          # homing, default direction
    'aaaaaa250800000000000000484200': 0x62C2,          # grasp 0 mm at 50 mm/s
    'aaaaaa2109000000004842000000c842': 0x3AE6,      # move header + flags + 50.0 + 100.0 (9 + 1 stray bytes)
    'aaaaaa220000': 0x760E,                            # stop
    'aaaaaa43030000000000': 0x26C3,                    # get opening
    '00': 0x1E0F,
    'ff': 0x00FF,
    '313233343536373839': 0x6EB4,                      # "123456789"
}

HARNESS = r'''
#include <cstdio>
#include "wsg_50/checksum.h"
int main() {
    unsigned char buf[4096]; int n = 0; unsigned int b;
    while (scanf("%2x", &b) == 1) buf[n++] = (unsigned char) b;
    printf("%04x\n", checksum_crc16(buf, n));
    return 0;
}
'''


class CrcTest(unittest.TestCase):

    def test_known_answers(self):
        for data, crc in KNOWN_CRC.items():
            self.assertEqual(p.crc16(bytes.fromhex(data)), crc, data)

    def test_table_is_the_drivers(self):
        # First and last rows of checksum.cpp's CRC_TABLE_CCITT16.
        self.assertEqual(p.CRC_TABLE[:8], (0x0000, 0x1021, 0x2042, 0x3063, 0x4084, 0x50a5, 0x60c6, 0x70e7))
        self.assertEqual(p.CRC_TABLE[-8:], (0x6e17, 0x7e36, 0x4e55, 0x5e74, 0x2e93, 0x3eb2, 0x0ed1, 0x1ef0))
        self.assertEqual(len(p.CRC_TABLE), 256)

    def test_preamble_start_value_continues(self):
        # The driver's receiver starts at 0x50F5 after the preamble: the same as running over it.
        header = bytes.fromhex('430600')
        self.assertEqual(p.crc16_update(header, 0x50F5), p.crc16(p.PREAMBLE + header))

    @unittest.skipUnless(shutil.which('g++') and os.path.isfile(os.path.join(VENDOR, 'src', 'checksum.cpp')),
                         'g++ or the vendor wsg_50_driver sources are missing')
    def test_against_the_drivers_checksum_cpp(self):
        tmp = tempfile.mkdtemp()
        try:
            src = os.path.join(tmp, 'harness.cpp')
            exe = os.path.join(tmp, 'harness')
            with open(src, 'w') as f:
                f.write(HARNESS)
            subprocess.check_call(['g++', '-I', os.path.join(VENDOR, 'include'), src,
                                   os.path.join(VENDOR, 'src', 'checksum.cpp'), '-o', exe])
            rng = random.Random(13)
            for n in (0, 1, 2, 6, 9, 17, 255, 1024):
                data = bytes(rng.randrange(256) for _ in range(n))
                out = subprocess.run([exe], input=data.hex().encode(), stdout=subprocess.PIPE, check=True).stdout
                self.assertEqual(int(out, 16), p.crc16(data), n)
        finally:
            shutil.rmtree(tmp)


class FrameTest(unittest.TestCase):

    def test_encode_layout(self):
        frame = p.encode_frame(p.MOVE, b'\x00' + struct.pack('<ff', 50.0, 100.0))
        self.assertEqual(frame[:3], b'\xaa\xaa\xaa')
        self.assertEqual(frame[3], 0x21)
        self.assertEqual(frame[4:6], b'\x09\x00')
        self.assertEqual(struct.unpack('<ff', frame[7:15]), (50.0, 100.0))
        self.assertEqual(struct.unpack('<H', frame[-2:])[0], p.crc16(frame[:-2]))
        self.assertEqual(p.crc16(frame), 0)  # what msg_receive checks
        self.assertEqual(p.encode_frame(p.HOMING, b'\x00'), bytes.fromhex('aaaaaa200100008f83'))

    def test_reply(self):
        frame = p.encode_reply(p.GET_OPENING, p.E_SUCCESS, p.pack_float(42.5))
        (decoded,) = p.FrameDecoder().feed(frame)
        self.assertEqual(decoded.id, p.GET_OPENING)
        status, data = p.split_reply(decoded.payload)
        self.assertEqual(status, p.E_SUCCESS)
        self.assertEqual(p.unpack_floats(data, 1), (42.5,))
        self.assertRaises(ValueError, p.split_reply, b'\x00')

    def test_decoder_byte_by_byte_and_garbage(self):
        frames = p.encode_frame(p.STOP) + b'\x01\x02\xaa' + p.encode_frame(p.GRASP, b'12345678')
        decoder = p.FrameDecoder()
        out = []
        for i in range(len(frames)):
            out += decoder.feed(frames[i:i + 1])
        self.assertEqual([(f.id, f.payload, f.error) for f in out], [(p.STOP, b'', ''), (p.GRASP, b'12345678', '')])
        self.assertEqual(decoder.skipped, 3)

    def test_bad_checksum(self):
        frame = bytearray(p.encode_frame(p.GET_SPEED, b'\x00\x00\x00'))
        frame[-1] ^= 0xFF
        (bad,) = p.FrameDecoder().feed(bytes(frame) + p.encode_frame(p.STOP))[:1]
        self.assertEqual(bad.id, p.GET_SPEED)
        self.assertIn('checksum', bad.error)
        frames = p.FrameDecoder().feed(bytes(frame) + p.encode_frame(p.STOP))
        self.assertEqual([f.error == '' for f in frames], [False, True])

    def test_oversized_length_resyncs(self):
        bogus = b'\xaa\xaa\xaa\x21\xff\xff'
        frames = p.FrameDecoder().feed(bogus + p.encode_frame(p.STOP))
        self.assertIn('exceeds', frames[0].error)
        self.assertEqual((frames[-1].id, frames[-1].error), (p.STOP, ''))

    def test_encode_rejects(self):
        self.assertRaises(ValueError, p.encode_frame, 256)
        self.assertRaises(ValueError, p.encode_frame, 1, b'x' * 70000)

    def test_names(self):
        self.assertEqual(p.status_name(p.E_CMD_PENDING), 'E_CMD_PENDING')
        self.assertEqual(p.E_AXIS_BLOCKED, 29)
        self.assertEqual(p.E_CMD_ABORTED, 19)
        self.assertEqual(p.status_name(99), 'status 99')
        self.assertEqual(p.command_name(0x25), 'grasp')


if __name__ == '__main__':
    unittest.main()
