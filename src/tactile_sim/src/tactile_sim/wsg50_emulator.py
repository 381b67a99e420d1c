"""A WSG50 gripper on a TCP port: the binary command protocol (`tactile_sim.wsg50_protocol`) over the physics
of `tactile_sim.wsg50.Wsg50`, in real time. No ROS; `tactile_sim.wsg50_emulator_node` is its ROS layer.

Point the real driver at it (``wsg_50_driver wsg_50_ip _ip:=127.0.0.1 _port:=<port> _protocol:=tcp
_com_mode:=polling``): the fingers move at the commanded speed, a grasp stops on the object between the
fingers (``object_width``: mm, None = nothing, or a callable returning one of these) and holds it with the
force limit, or closes on nothing.

One client at a time (the driver opens one connection); when it goes, the next one is accepted. Each frame is
sent with a single ``sendall`` (the driver reads a frame's payload with one ``recv``).

Commands (status codes `E_*` of wsg50_protocol; a payload of the wrong length: E_CMD_FORMAT_ERROR; a bad
checksum: E_CHECKSUM_ERROR, both answered with the frame's id and logged; an unknown id: E_CMD_UNKNOWN)
- 0x20 homing (1 byte: 0 default / 1 open = to 110 mm, 2 close = to 0 mm, at 100 mm/s), 0x21 move
  (flags: bit 0 relative, bit 1 stop on block; width, speed), 0x25 grasp (width, speed), 0x26 release
  (width, speed): E_CMD_PENDING at once, then the result when the motion ends: E_SUCCESS; E_AXIS_BLOCKED (a
  move/homing/release closed onto the object); E_CMD_ABORTED (stop, fast stop); for a grasp that found no part
  ``no_part_status`` (default E_CMD_FAILED). Refused at once: a width outside [0, 110] (E_RANGE_ERROR), a
  non-finite number (E_INVALID_PARAMETER), a motion while another runs (E_ALREADY_RUNNING), any motion while
  fast-stopped (E_ACCESS_DENIED). Speeds are clamped to [SPEED_MIN, 420] mm/s, as the gripper does.
- 0x22 stop (halts; the motion's own reply E_CMD_ABORTED goes first), 0x23 fast stop (halts and locks motion
  until 0x24), 0x24 acknowledge fast stop / fault (payload "ack", else E_INVALID_PARAMETER).
- 0x30 / 0x31 set / get acceleration (mm/s^2, clamped to [100, 5000]), 0x32 / 0x33 set / get grasping force
  limit (N, clamped to [5, 80]), 0x38 tare (no-op).
- 0x40 system state (uint32 flags: referenced, moving, blocked -, axis stopped, target reached, fast stop,
  command failure), 0x41 grasping state (1 byte, GS_*), 0x43 / 0x44 / 0x45 opening (mm), speed (mm/s, signed:
  + opening), force (N: the grip force, 0 unless holding). These take the driver's 3 payload bytes; automatic
  updates (bit 0 of the first) are not emulated: E_FEATURE_NOT_SUPPORTED.
- 0x06 loop (echo), 0x07 announce disconnect (E_SUCCESS; the connection stays until the client closes it).

Faults (simulation only; each applies once)
- `fail_next(code, fast_stop=False)`: the next command other than a query (0x31, 0x33, 0x40-0x45, 0x06) and
  the acknowledge is answered `code` at once, without moving; with ``fast_stop`` the gripper also enters the
  fast-stop state (motion refused with E_ACCESS_DENIED until acknowledged).
- `answer_late(delay)`: the replies to the next non-query command (both, for a motion) leave ``delay`` s late.
  The driver gives up on a reply after 60 s (its socket timeout) and exits.
- `drop_connection(reset=True)`: close the client's connection now (``reset``: an RST, as a cut cable or a
  rebooting gripper; else an orderly FIN). The emulator then accepts a new connection.

Threads: one, started by `start()`, accepts, reads, advances the model and writes; `close()` stops it and
closes the sockets (after serving a connected client up to ``linger`` s more). Every other method may be
called from any thread.
"""
import collections
import math
import select
import socket
import struct
import threading
import time

from tactile_sim import wsg50
from tactile_sim import wsg50_protocol as p

SPEED_MIN = 0.1
"""mm/s: the driver's documented lower speed limit; slower commands are clamped up to it."""
TICK = 0.002
"""s between looks at the model while a motion runs or a reply waits."""
IDLE_TICK = 0.05
"""s between looks at the sockets otherwise (also how fast `close()` is noticed)."""

_MODEL_CODES = {wsg50.E_SUCCESS: p.E_SUCCESS, wsg50.E_CMD_ABORTED: p.E_CMD_ABORTED,
                wsg50.E_AXIS_BLOCKED: p.E_AXIS_BLOCKED, wsg50.E_CMD_FAILED: p.E_CMD_FAILED,
                wsg50.E_RANGE: p.E_RANGE_ERROR}
_GRASP_STATES = {wsg50.IDLE: p.GS_IDLE, wsg50.GRASPING: p.GS_GRASPING, wsg50.NO_PART_FOUND: p.GS_NO_PART,
                 wsg50.PART_LOST: p.GS_PART_LOST, wsg50.HOLDING: p.GS_HOLDING, wsg50.RELEASING: p.GS_RELEASING,
                 wsg50.POSITIONING: p.GS_POSITIONING}
_PAYLOAD_LEN = {p.HOMING: 1, p.MOVE: 9, p.STOP: 0, p.FAST_STOP: 0, p.ACK_FAST_STOP: 3, p.GRASP: 8, p.RELEASE: 8,
                p.SET_ACCELERATION: 4, p.GET_ACCELERATION: 0, p.SET_FORCE_LIMIT: 4, p.GET_FORCE_LIMIT: 0,
                p.TARE: 0, p.GET_SYSTEM_STATE: 3, p.GET_GRASPING_STATE: 3, p.GET_OPENING: 3, p.GET_SPEED: 3,
                p.GET_FORCE: 3, p.DISCONNECT: 0}

FingerState = collections.namedtuple('FingerState', 'time width speed force holding status moving acc connected')
"""What the fingers do now: width mm, speed mm/s, force N, holding, the model's status word, moving, acc mm/s^2
and whether a client is connected."""


def _finite(*values):
    return all(math.isfinite(v) for v in values)


def _clamp(value, low, high):
    return min(high, max(low, value))


class Wsg50Emulator(object):
    """The emulated gripper. ``port`` 0 binds a free port (see `port` after `start()`)."""

    def __init__(self, host='127.0.0.1', port=0, object_width=None, initial_width=wsg50.WIDTH_MAX,
                 force=wsg50.FORCE_DEFAULT, no_part_status=p.E_CMD_FAILED, clock=time.monotonic, log=None):
        self.host = host
        self.requested_port = int(port)
        if not 0 <= self.requested_port <= 65535:
            raise ValueError('port %r is outside [0, 65535]' % (port,))
        if not 0 <= no_part_status < len(p.STATUS_NAMES) or no_part_status == p.E_CMD_PENDING:
            raise ValueError('no_part_status %r is not a final GCL status code' % (no_part_status,))
        self.no_part_status = no_part_status
        self._clock = clock
        self._log = log or (lambda level, text: None)
        self._lock = threading.RLock()
        self.model = wsg50.Wsg50(width=initial_width, force=force, object_width=object_width, time=clock())
        self._fast_stop = False
        self._cmd_failure = False
        self._last_code = p.E_SUCCESS
        self._pending = None          # (cmd id, wsg50.Command, extra delay s) of the motion in progress
        self._fail_next = None        # (code, fast_stop)
        self._late = 0.0
        self._drop = None             # None or reset (bool)
        self._connected = False
        self._running = False
        self._linger_until = 0.0
        self._listener = None
        self._port = None
        self._thread = None
        self.counts = collections.Counter()   # command id -> frames received (bad ones included)
        self.errors = []              # (time, text) of malformed frames and failed sends, most recent last
        self.connections = 0

    # ---- lifecycle ---------------------------------------------------------------------------------------

    @property
    def port(self):
        return self._port

    def start(self):
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            listener.bind((self.host, self.requested_port))
            listener.listen(1)
        except OSError:
            listener.close()
            raise
        self._listener = listener
        self._port = listener.getsockname()[1]
        self._running = True
        self._thread = threading.Thread(target=self._serve, name='wsg50_emulator', daemon=True)
        self._thread.start()
        self._log('info', 'WSG50 emulator listening on %s:%d' % (self.host, self.port))
        return self.port

    def close(self, timeout=2.0, linger=0.0):
        """Stop the thread, close the client and the listening socket.

        ``linger`` s: a connected client is still served that long, or until it goes (the driver, on SIGINT,
        announces its disconnect after a second; without an answer it spins until killed).
        """
        self._linger_until = self._clock() + max(0.0, linger)
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout + max(0.0, linger))
        if self._listener is not None:
            self._listener.close()

    @property
    def alive(self):
        return self._thread is not None and self._thread.is_alive()

    # ---- faults and state ----------------------------------------------------------------------------------

    def fail_next(self, code, fast_stop=False):
        code = int(code)
        if not 1 <= code < len(p.STATUS_NAMES) or code == p.E_CMD_PENDING:
            raise ValueError('error code %r is not a GCL error code (1..30, not 26 E_CMD_PENDING)' % (code,))
        with self._lock:
            self._fail_next = (code, bool(fast_stop))
        self._log('warn', 'fault: the next command fails with %s%s' % (p.status_name(code),
                                                                       ' and a fast stop' if fast_stop else ''))

    def answer_late(self, delay):
        delay = float(delay)
        if not (math.isfinite(delay) and 0.0 <= delay <= 3600.0):
            raise ValueError('delay %r s is outside [0, 3600]' % (delay,))
        with self._lock:
            self._late = delay
        self._log('warn', 'fault: the next command is answered %.3f s late' % delay)

    def drop_connection(self, reset=True):
        """Close the client's connection (at the next tick); False if no client is connected."""
        with self._lock:
            if not self._connected:
                return False
            self._drop = bool(reset)
        return True

    def set_object_width(self, object_width):
        with self._lock:
            self.model.advance_to(self._clock())
            self.model.object_width = object_width

    def fingers(self):
        """The fingers now (`FingerState`)."""
        with self._lock:
            m = self.model
            m.advance_to(self._clock())
            return FingerState(m.time, m.width, m.speed, m.force, m.holding, m.status, m.moving, m.acc,
                               self._connected)

    def system_flags(self):
        with self._lock:
            self.model.advance_to(self._clock())
            return self._flags()

    # ---- the server thread --------------------------------------------------------------------------------

    def _serve(self):
        try:
            while self._running:
                ready, _, _ = select.select([self._listener], [], [], IDLE_TICK)
                if not ready:
                    continue
                try:
                    conn, addr = self._listener.accept()
                except OSError as err:
                    self._error('accept failed: %s' % err)
                    continue
                self.connections += 1
                self._log('info', 'client %s:%d connected' % addr)
                try:
                    self._session(conn)
                finally:
                    with self._lock:
                        self._connected = False
                        self._drop = None
                        self._stop_pending_reply()
                    conn.close()
                    self._log('info', 'client %s:%d gone' % addr)
        except Exception as err:  # noqa: B902 -- a bug here must be seen, and must not hang close()
            self._error('emulator thread died: %r' % (err,))
            raise

    def _session(self, conn):
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        decoder = p.FrameDecoder()
        out = collections.deque()   # (send time, frame bytes), sent in order
        with self._lock:
            self._connected = True
        while self._running or self._clock() < self._linger_until:
            with self._lock:
                drop = self._drop
                busy = self._pending is not None
            if drop is not None:
                if drop:
                    conn.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack('ii', 1, 0))
                self._log('warn', 'fault: connection dropped (%s)' % ('RST' if drop else 'FIN'))
                return
            ready, _, _ = select.select([conn], [], [], TICK if (busy or out) else IDLE_TICK)
            if ready:
                try:
                    data = conn.recv(4096)
                except OSError as err:
                    self._log('warn', 'client connection error: %s' % err)
                    return
                if not data:
                    return
                for frame in decoder.feed(data):
                    self._handle(frame, out)
            self._finish_motion(out)
            now = self._clock()
            while out and out[0][0] <= now:
                _, raw = out.popleft()
                try:
                    conn.sendall(raw)
                except OSError as err:
                    self._error('send failed: %s' % err)
                    return

    def _error(self, text):
        self.errors.append((self._clock(), text))
        del self.errors[:-100]
        self._log('error', text)

    # ---- commands -----------------------------------------------------------------------------------------

    def _reply(self, out, cmd_id, status, data=b'', delay=0.0):
        at = self._clock() + delay
        if out:
            at = max(at, out[-1][0])
        out.append((at, p.encode_reply(cmd_id, status, data)))
        if cmd_id not in p.QUERY_COMMANDS:
            self._last_code = status if status != p.E_CMD_PENDING else self._last_code

    def _handle(self, frame, out):
        self.counts[frame.id] += 1
        with self._lock:
            self.model.advance_to(self._clock())
            if frame.error:
                status = p.E_CHECKSUM_ERROR if frame.error.startswith('checksum') else p.E_CMD_FORMAT_ERROR
                self._error('bad frame for %s: %s; answered %s' % (p.command_name(frame.id), frame.error,
                                                                   p.status_name(status)))
                self._reply(out, frame.id, status)
                return
            delay = 0.0
            if frame.id not in p.QUERY_COMMANDS:
                delay, self._late = self._late, 0.0
                if self._fail_next is not None and frame.id != p.ACK_FAST_STOP:
                    code, fast_stop = self._fail_next
                    self._fail_next = None
                    self._cmd_failure = True
                    if fast_stop:
                        self._halt()
                        self._fast_stop = True
                    self._log('warn', 'fault: %s answered %s' % (p.command_name(frame.id), p.status_name(code)))
                    self._reply(out, frame.id, code, delay=delay)
                    return
            expected = _PAYLOAD_LEN.get(frame.id)
            if expected is not None and len(frame.payload) != expected:
                self._error('%s with %d payload bytes (expected %d); answered E_CMD_FORMAT_ERROR' % (
                    p.command_name(frame.id), len(frame.payload), expected))
                self._reply(out, frame.id, p.E_CMD_FORMAT_ERROR, delay=delay)
                return
            handler = self._HANDLERS.get(frame.id)
            if handler is None:
                self._error('unknown command 0x%02X; answered E_CMD_UNKNOWN' % frame.id)
                self._reply(out, frame.id, p.E_CMD_UNKNOWN, delay=delay)
                return
            handler(self, frame, out, delay)

    def _start_motion(self, frame, out, delay, start):
        if self._fast_stop:
            self._reply(out, frame.id, p.E_ACCESS_DENIED, delay=delay)
            return
        if self._pending is not None:
            self._reply(out, frame.id, p.E_ALREADY_RUNNING, delay=delay)
            return
        cmd = start()
        if cmd.done and cmd.code not in (wsg50.E_SUCCESS, wsg50.E_AXIS_BLOCKED):
            self._reply(out, frame.id, _MODEL_CODES.get(cmd.code, p.E_CMD_FAILED), delay=delay)
            return
        self._reply(out, frame.id, p.E_CMD_PENDING, delay=delay)
        self._pending = (frame.id, cmd, delay)
        self._finish_motion(out)

    def _finish_motion(self, out):
        with self._lock:
            if self._pending is None:
                return
            cmd_id, cmd, delay = self._pending
            self.model.advance_to(self._clock())
            if not cmd.done:
                return
            self._pending = None
            code = _MODEL_CODES.get(cmd.code, p.E_CMD_FAILED)
            if cmd_id == p.GRASP and code == p.E_SUCCESS and self.model.status == wsg50.NO_PART_FOUND:
                code = self.no_part_status
            self._cmd_failure = self._cmd_failure or code not in (p.E_SUCCESS, p.E_AXIS_BLOCKED)
            self._reply(out, cmd_id, code, delay=delay)

    def _stop_pending_reply(self):
        """The client is gone: halt a motion whose reply no one will read."""
        if self._pending is not None:
            self.model.advance_to(self._clock())
            self.model.stop()
            self._pending = None

    def _halt(self):
        self.model.stop()

    def _floats(self, frame, offset, count):
        values = p.unpack_floats(frame.payload, count, offset)
        return values if _finite(*values) else None

    def _on_homing(self, frame, out, delay):
        direction = frame.payload[0]
        if direction not in (0, 1, 2):
            self._reply(out, frame.id, p.E_INVALID_PARAMETER, delay=delay)
            return
        if direction == 2:
            self._start_motion(frame, out, delay, lambda: self.model.move(wsg50.WIDTH_MIN, wsg50.HOMING_SPEED))
        else:
            self._start_motion(frame, out, delay, self.model.homing)

    def _on_move(self, frame, out, delay):
        values = self._floats(frame, 1, 2)
        if values is None:
            self._reply(out, frame.id, p.E_INVALID_PARAMETER, delay=delay)
            return
        width, speed = values
        if frame.payload[0] & 0x01:
            width += self.model.width
        self._motion_to(frame, out, delay, 'move', width, speed)

    def _on_grasp_release(self, frame, out, delay):
        values = self._floats(frame, 0, 2)
        if values is None:
            self._reply(out, frame.id, p.E_INVALID_PARAMETER, delay=delay)
            return
        self._motion_to(frame, out, delay, 'grasp' if frame.id == p.GRASP else 'release', *values)

    def _motion_to(self, frame, out, delay, name, width, speed):
        if not wsg50.WIDTH_MIN <= width <= wsg50.WIDTH_MAX:
            self._reply(out, frame.id, p.E_RANGE_ERROR, delay=delay)
            return
        speed = _clamp(speed, SPEED_MIN, wsg50.SPEED_MAX)
        self._start_motion(frame, out, delay, lambda: getattr(self.model, name)(width, speed))

    def _on_stop(self, frame, out, delay):
        self._halt()
        self._finish_motion(out)
        if frame.id == p.FAST_STOP:
            self._fast_stop = True
        self._reply(out, frame.id, p.E_SUCCESS, delay=delay)

    def _on_ack(self, frame, out, delay):
        if bytes(frame.payload) != b'ack':
            self._reply(out, frame.id, p.E_INVALID_PARAMETER, delay=delay)
            return
        self._fast_stop = False
        self._cmd_failure = False
        self._reply(out, frame.id, p.E_SUCCESS, delay=delay)

    def _on_set(self, frame, out, delay):
        values = self._floats(frame, 0, 1)
        if values is None:
            self._reply(out, frame.id, p.E_INVALID_PARAMETER, delay=delay)
            return
        if frame.id == p.SET_ACCELERATION:
            self.model.set_acceleration(_clamp(values[0], wsg50.ACC_MIN, wsg50.ACC_MAX))
        else:
            self.model.set_force(_clamp(values[0], wsg50.FORCE_MIN, wsg50.FORCE_MAX))
        self._reply(out, frame.id, p.E_SUCCESS, delay=delay)

    def _on_get_setting(self, frame, out, delay):
        value = self.model.acc if frame.id == p.GET_ACCELERATION else self.model.force_setting
        self._reply(out, frame.id, p.E_SUCCESS, p.pack_float(value), delay=delay)

    def _on_query(self, frame, out, delay):
        if frame.payload[0] & 0x01:
            self._reply(out, frame.id, p.E_FEATURE_NOT_SUPPORTED, delay=delay)
            return
        m = self.model
        if frame.id == p.GET_SYSTEM_STATE:
            data = struct.pack('<I', self._flags())
        elif frame.id == p.GET_GRASPING_STATE:
            data = struct.pack('<B', _GRASP_STATES.get(m.status, p.GS_ERROR))
        else:
            data = p.pack_float({p.GET_OPENING: m.width, p.GET_SPEED: m.speed, p.GET_FORCE: m.force}[frame.id])
        self._reply(out, frame.id, p.E_SUCCESS, data, delay=delay)

    def _on_simple(self, frame, out, delay):
        data = frame.payload if frame.id == p.LOOP else b''
        self._reply(out, frame.id, p.E_SUCCESS, data, delay=delay)

    def _flags(self):
        m = self.model
        flags = p.SF_REFERENCED
        if m.moving:
            flags |= p.SF_MOVING
        else:
            flags |= p.SF_AXIS_STOPPED
            if self._last_code == p.E_SUCCESS:
                flags |= p.SF_TARGET_POS_REACHED
        if m.holding or self._last_code == p.E_AXIS_BLOCKED:
            flags |= p.SF_BLOCKED_MINUS
        if self._fast_stop:
            flags |= p.SF_FAST_STOP
        if self._cmd_failure:
            flags |= p.SF_CMD_FAILURE
        return flags

    _HANDLERS = {
        p.HOMING: _on_homing, p.MOVE: _on_move, p.GRASP: _on_grasp_release, p.RELEASE: _on_grasp_release,
        p.STOP: _on_stop, p.FAST_STOP: _on_stop, p.ACK_FAST_STOP: _on_ack, p.SET_ACCELERATION: _on_set,
        p.SET_FORCE_LIMIT: _on_set, p.GET_ACCELERATION: _on_get_setting, p.GET_FORCE_LIMIT: _on_get_setting,
        p.GET_SYSTEM_STATE: _on_query, p.GET_GRASPING_STATE: _on_query, p.GET_OPENING: _on_query,
        p.GET_SPEED: _on_query, p.GET_FORCE: _on_query, p.TARE: _on_simple, p.LOOP: _on_simple,
        p.DISCONNECT: _on_simple,
    }
