"""The WSG50's binary command protocol (Weiss GCL over TCP), as nalt's wsg_50_driver sends and parses it. No ROS.

Frame (both directions), see the driver's msg.c::

    0xAA 0xAA 0xAA | id (1 byte) | payload length (uint16, little-endian) | payload | CRC16 (little-endian)

The CRC is the driver's checksum.cpp: table-driven, polynomial 0x1021 in the table, but shifted right
(``crc = T[(crc ^ byte) & 0xFF] ^ (crc >> 8)``, "NOT according to CCITT"), start value 0xFFFF, over
preamble + id + length + payload. Running it over a whole frame, CRC included, gives 0 (what the driver's
msg_receive checks). The CRC over the preamble alone is 0x50F5 (the driver's start value when it receives).

A reply carries the command's id; its payload starts with a status code (uint16 LE, `E_*`), then the
command's data (floats are IEEE 754 single, little-endian; the system state flags a uint32 LE).
Motion commands (homing, move, grasp, release) are answered twice: E_CMD_PENDING at once, then the result
when the motion ends (the driver's cmd_submit waits for the second one).
"""
import struct

PREAMBLE = b'\xaa\xaa\xaa'
HEADER_LEN = 6  # preamble, id, length
MAX_PAYLOAD = 1024
"""Longest payload the emulator accepts (the driver's longest command is 9 bytes)."""

# ---- command ids (the ones wsg_50_driver sends, and a few more) ----------------------------------------
LOOP = 0x06
DISCONNECT = 0x07
HOMING = 0x20
MOVE = 0x21
STOP = 0x22
FAST_STOP = 0x23
ACK_FAST_STOP = 0x24
GRASP = 0x25
RELEASE = 0x26
SET_ACCELERATION = 0x30
GET_ACCELERATION = 0x31
SET_FORCE_LIMIT = 0x32
GET_FORCE_LIMIT = 0x33
TARE = 0x38
GET_SYSTEM_STATE = 0x40
GET_GRASPING_STATE = 0x41
GET_OPENING = 0x43
GET_SPEED = 0x44
GET_FORCE = 0x45

COMMAND_NAMES = {
    LOOP: 'loop', DISCONNECT: 'disconnect', HOMING: 'homing', MOVE: 'move', STOP: 'stop', FAST_STOP: 'fast stop',
    ACK_FAST_STOP: 'ack fast stop', GRASP: 'grasp', RELEASE: 'release', SET_ACCELERATION: 'set acceleration',
    GET_ACCELERATION: 'get acceleration', SET_FORCE_LIMIT: 'set force limit', GET_FORCE_LIMIT: 'get force limit',
    TARE: 'tare', GET_SYSTEM_STATE: 'get system state', GET_GRASPING_STATE: 'get grasping state',
    GET_OPENING: 'get opening', GET_SPEED: 'get speed', GET_FORCE: 'get force',
}
MOTION_COMMANDS = (HOMING, MOVE, GRASP, RELEASE)
QUERY_COMMANDS = (GET_ACCELERATION, GET_FORCE_LIMIT, GET_SYSTEM_STATE, GET_GRASPING_STATE, GET_OPENING, GET_SPEED,
                  GET_FORCE, LOOP)

# ---- status codes (status_t in the driver's common.h) ---------------------------------------------------
STATUS_NAMES = ('E_SUCCESS E_NOT_AVAILABLE E_NO_SENSOR E_NOT_INITIALIZED E_ALREADY_RUNNING E_FEATURE_NOT_SUPPORTED '
                'E_INCONSISTENT_DATA E_TIMEOUT E_READ_ERROR E_WRITE_ERROR E_INSUFFICIENT_RESOURCES E_CHECKSUM_ERROR '
                'E_NO_PARAM_EXPECTED E_NOT_ENOUGH_PARAMS E_CMD_UNKNOWN E_CMD_FORMAT_ERROR E_ACCESS_DENIED '
                'E_ALREADY_OPEN E_CMD_FAILED E_CMD_ABORTED E_INVALID_HANDLE E_NOT_FOUND E_NOT_OPEN E_IO_ERROR '
                'E_INVALID_PARAMETER E_INDEX_OUT_OF_BOUNDS E_CMD_PENDING E_OVERRUN E_RANGE_ERROR E_AXIS_BLOCKED '
                'E_FILE_EXISTS').split()
(E_SUCCESS, E_NOT_AVAILABLE, E_NO_SENSOR, E_NOT_INITIALIZED, E_ALREADY_RUNNING, E_FEATURE_NOT_SUPPORTED,
 E_INCONSISTENT_DATA, E_TIMEOUT, E_READ_ERROR, E_WRITE_ERROR, E_INSUFFICIENT_RESOURCES, E_CHECKSUM_ERROR,
 E_NO_PARAM_EXPECTED, E_NOT_ENOUGH_PARAMS, E_CMD_UNKNOWN, E_CMD_FORMAT_ERROR, E_ACCESS_DENIED, E_ALREADY_OPEN,
 E_CMD_FAILED, E_CMD_ABORTED, E_INVALID_HANDLE, E_NOT_FOUND, E_NOT_OPEN, E_IO_ERROR, E_INVALID_PARAMETER,
 E_INDEX_OUT_OF_BOUNDS, E_CMD_PENDING, E_OVERRUN, E_RANGE_ERROR, E_AXIS_BLOCKED, E_FILE_EXISTS) = range(31)

# ---- system state flags (GET_SYSTEM_STATE, the driver's getStateValues) ----------------------------------
SF_REFERENCED = 1 << 0
SF_MOVING = 1 << 1
SF_BLOCKED_MINUS = 1 << 2
SF_BLOCKED_PLUS = 1 << 3
SF_SOFT_LIMIT_MINUS = 1 << 4
SF_SOFT_LIMIT_PLUS = 1 << 5
SF_AXIS_STOPPED = 1 << 6
SF_TARGET_POS_REACHED = 1 << 7
SF_OVERDRIVE = 1 << 8
SF_FAST_STOP = 1 << 12
SF_TEMP_WARNING = 1 << 13
SF_TEMP_FAULT = 1 << 14
SF_POWER_FAULT = 1 << 15
SF_CURR_FAULT = 1 << 16
SF_FINGER_FAULT = 1 << 17
SF_CMD_FAILURE = 1 << 18
SF_SCRIPT_RUNNING = 1 << 19
SF_SCRIPT_FAILURE = 1 << 20

# ---- grasping states (GET_GRASPING_STATE) ----------------------------------------------------------------
GS_IDLE, GS_GRASPING, GS_NO_PART, GS_PART_LOST, GS_HOLDING, GS_RELEASING, GS_POSITIONING, GS_ERROR = range(8)


def status_name(code):
    """'E_...' for a status code, else 'status <code>'."""
    return STATUS_NAMES[code] if 0 <= code < len(STATUS_NAMES) else 'status %d' % code


def command_name(cmd_id):
    return COMMAND_NAMES.get(cmd_id, 'command 0x%02X' % cmd_id)


def _crc_table():
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


CRC_TABLE = _crc_table()
"""checksum.cpp's CRC_TABLE_CCITT16 (polynomial 0x1021, MSB first)."""


def crc16_update(data, crc):
    """checksum_update_crc16: the CRC of `data` (bytes) continuing from `crc`."""
    for byte in bytearray(data):
        crc = CRC_TABLE[(crc ^ byte) & 0xFF] ^ (crc >> 8)
    return crc


def crc16(data):
    """checksum_crc16: start value 0xFFFF."""
    return crc16_update(data, 0xFFFF)


def encode_frame(cmd_id, payload=b''):
    """One frame as msg_send builds it."""
    payload = bytes(payload)
    if not 0 <= cmd_id <= 0xFF:
        raise ValueError('command id %r is not a byte' % (cmd_id,))
    if len(payload) > 0xFFFF:
        raise ValueError('payload of %d bytes does not fit a 16-bit length' % len(payload))
    header = PREAMBLE + struct.pack('<BH', cmd_id, len(payload))
    crc = crc16_update(payload, crc16(header))
    return header + payload + struct.pack('<H', crc)


def encode_reply(cmd_id, status, data=b''):
    """A reply frame: status code then data."""
    return encode_frame(cmd_id, struct.pack('<H', status) + bytes(data))


def pack_float(value):
    return struct.pack('<f', value)


def unpack_floats(payload, count, offset=0):
    return struct.unpack_from('<%df' % count, payload, offset)


def split_reply(payload):
    """(status, data) of a reply payload; ValueError if it has no status code."""
    if len(payload) < 2:
        raise ValueError('reply payload of %d bytes has no status code' % len(payload))
    return struct.unpack_from('<H', payload)[0], bytes(payload[2:])


class Frame(object):
    """A received frame: `id`, `payload` (bytes) and `error` ('' or why it is bad: a checksum or length error)."""

    def __init__(self, cmd_id, payload, error=''):
        self.id = cmd_id
        self.payload = payload
        self.error = error

    def __repr__(self):
        return 'Frame(0x%02X, %r%s)' % (self.id, self.payload, ', error=%r' % self.error if self.error else '')


class FrameDecoder(object):
    """Cuts a byte stream into frames. `feed(data)` -> list of `Frame` (complete ones, in order).

    Bytes before a preamble are skipped (and counted in `skipped`), so is an 0xAA before one. A frame whose
    CRC does not match comes out with `error` set (its id is the header's), and so does a header announcing
    more than `max_payload` bytes (then the decoder drops that header and looks for the next preamble).
    """

    def __init__(self, max_payload=MAX_PAYLOAD):
        self.max_payload = max_payload
        self._buf = bytearray()
        self.skipped = 0

    @property
    def buffered(self):
        return len(self._buf)

    def feed(self, data):
        self._buf.extend(data)
        frames = []
        while True:
            start = self._buf.find(PREAMBLE)
            if start < 0:
                # Keep a trailing partial preamble.
                keep = 2 if self._buf.endswith(b'\xaa\xaa') else 1 if self._buf.endswith(b'\xaa') else 0
                self.skipped += len(self._buf) - keep
                del self._buf[:len(self._buf) - keep]
                return frames
            if start:
                self.skipped += start
                del self._buf[:start]
            if len(self._buf) > 3 and self._buf[3] == 0xAA:
                # A run of more than three 0xAA: the preamble is the last three (no command id is 0xAA).
                self.skipped += 1
                del self._buf[:1]
                continue
            if len(self._buf) < HEADER_LEN:
                return frames
            cmd_id, length = struct.unpack_from('<BH', self._buf, 3)
            if length > self.max_payload:
                frames.append(Frame(cmd_id, b'', 'payload length %d exceeds %d bytes' % (length, self.max_payload)))
                del self._buf[:3]
                continue
            total = HEADER_LEN + length + 2
            if len(self._buf) < total:
                return frames
            raw = bytes(self._buf[:total])
            del self._buf[:total]
            payload = raw[HEADER_LEN:HEADER_LEN + length]
            if crc16(raw) != 0:
                frames.append(Frame(cmd_id, payload, 'checksum error (got 0x%04X, expected 0x%04X)' % (
                    struct.unpack_from('<H', raw, total - 2)[0], crc16(raw[:total - 2]))))
            else:
                frames.append(Frame(cmd_id, payload))
