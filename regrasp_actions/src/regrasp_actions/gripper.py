"""Gripper adapters for the regrasp episode. Another gripper is one more class with the same methods.

Interface (what `regrasp_actions.episode` calls; widths in mm): ``open(width)``, ``release(width)``,
``grasp(force)`` -> (holding, text), ``is_holding()``, ``ack()``, ``stop()``, ``health()`` ('' while the
driver is alive, else what is wrong), and ``missing()`` (what is not ready yet) for the server's start-up
check. Errors raise `GripperError` with the driver's code.

Liveness: the real driver (polling mode, one ROS thread) publishes no status while a motion call blocks. So
between calls the driver is alive while `status` is fresher than ``status_timeout``; during a call, while the
call has not outlived the motion it commands (110 mm at the call's speed) plus ``call_margin``. A killed driver
breaks the call's connection at once. Calls are serialised (a lock): one that comes while an abandoned call
still runs waits for it, up to that call's limit. A missing service fails after ``service_timeout``, not later.

`Wsg50Gripper` uses the services of nalt's wsg_50_driver (polling mode: a motion call blocks until the motion
ends): `move`, `grasp`, `release` (wsg_50_common/Move, mm and mm/s), `set_force` (Conf, N), `ack`, `stop`
(std_srvs/Empty), and its `status` topic. A grasp is judged from the reported width and force (the driver
answers error 0 also when the fingers closed on nothing), not from the service's error code alone.

The real wsg_50_driver (tested against tactile_sim's WSG50 emulator, tactile_sim/README.md) differs from our fake:
its Move/Incr `error` is 0 or 255 (its own -1 for any GCL status but E_SUCCESS: no part found, axis blocked,
aborted, a refused command; the GCL code only goes to its stderr), a width outside [0, 110] makes the call fail
(no code); an empty grasp answers 255. So a grasp answering 255 is judged "not holding" (with the status, if
any), not raised. Built with GCC >= 5 it publishes no `status` at all in polling mode (its getStateValues
returns the address of a local array, which GCC turns into NULL, and the timer then skips the publication):
``use_status=False`` (server parameter ``gripper_status``) runs without the topic: liveness from the calls
and, between them, every PROBE_PERIOD s, from whether its service still accepts connections and, once a grasp
force is set, from a `set_force` call with that same force (in a thread of its own): a driver whose gripper
connection was closed (FIN) hangs in its read loop with its services still registered, and only a call that
does not return within ``call_margin`` tells. A grasp holds when the driver answered 0 (the gripper found a
part), until the next move/release.
"""
import threading
import time

import rospy
from std_srvs.srv import Empty
from wsg_50_common.msg import Status
from wsg_50_common.srv import Conf, Move

from regrasp_actions.episode import GripperError

# Weiss GCL status_t codes the driver passes through (WSG command set reference); 255 is wsg_50_driver's own
# answer to an out-of-range width.
_GCL = ('E_SUCCESS E_NOT_AVAILABLE E_NO_SENSOR E_NOT_INITIALIZED E_ALREADY_RUNNING E_FEATURE_NOT_SUPPORTED '
        'E_INCONSISTENT_DATA E_TIMEOUT E_READ_ERROR E_WRITE_ERROR E_INSUFFICIENT_RESOURCES E_CHECKSUM_ERROR '
        'E_NO_PARAM_EXPECTED E_NOT_ENOUGH_PARAMS E_CMD_UNKNOWN E_CMD_FORMAT_ERROR E_ACCESS_DENIED E_ALREADY_OPEN '
        'E_CMD_FAILED E_CMD_ABORTED E_INVALID_HANDLE E_NOT_FOUND E_NOT_OPEN E_IO_ERROR E_INVALID_PARAMETER '
        'E_INDEX_OUT_OF_BOUNDS E_CMD_PENDING E_OVERRUN E_RANGE_ERROR E_AXIS_BLOCKED E_FILE_EXISTS').split()
ERROR_NAMES = dict(enumerate(_GCL))
ERROR_NAMES[255] = ('refused or failed: wsg_50_driver answers 255 for any gripper status but E_SUCCESS (no part '
                    'found, axis blocked, aborted, ...); the gripper\'s code is in the driver\'s log')
REFUSED = 255
PROBE_PERIOD = 0.5  # s between probes of the driver's service when it publishes no status
HOLD_SETTLE = 0.5  # s the status may take after `grasp` returns to show the part held


class Wsg50Gripper(object):
    """WSG50 through wsg_50_driver's services; ``namespace`` is the driver node's name."""

    def __init__(self, namespace='/wsg_50_driver', speed=100.0, grasp_speed=50.0, grasp_width=0.0,
                 min_force=1.0, min_part_width=2.0, service_timeout=0.3, status_timeout=0.5, call_margin=2.0,
                 use_status=True):
        self.ns = rospy.resolve_name(namespace).rstrip('/')
        self.speed = speed
        self.grasp_speed = grasp_speed
        self.grasp_width = grasp_width
        self.min_force = min_force
        self.min_part_width = min_part_width
        self.service_timeout = service_timeout
        self.status_timeout = status_timeout
        self.call_margin = call_margin
        self.use_status = use_status
        self._held = False           # without status: the last grasp answered 0 and nothing opened since
        self._probed = None          # without status: (time, health text) of the last probe of the driver
        self._force = None           # the grasp force last set (N): what a probe sets again
        self._probe_call = None      # without status: the thread of the set_force probe in flight
        self._cond = threading.Condition()
        self._status = None
        self._status_count = 0
        self._status_time = None     # rospy time of the last status, or of the end of the last call if later
        self._busy = None            # (service name, start, limit) of the call in progress
        self._broken = ''            # why the last call found the driver gone; cleared by the next status
        self._call_lock = threading.Lock()
        self.names = {name: '%s/%s' % (self.ns, name) for name in ('move', 'grasp', 'release', 'set_force', 'ack',
                                                                   'stop')}
        self.status_topic = '%s/status' % self.ns
        types = {'move': Move, 'grasp': Move, 'release': Move, 'set_force': Conf, 'ack': Empty, 'stop': Empty}
        self.proxies = {name: rospy.ServiceProxy(self.names[name], types[name]) for name in self.names}
        rospy.Subscriber(self.status_topic, Status, self._on_status, queue_size=10)

    def _on_status(self, msg):
        with self._cond:
            self._status = msg
            self._status_count += 1
            self._status_time = rospy.get_time()
            self._broken = ''
            self._cond.notify_all()

    def health(self):
        now = rospy.get_time()
        with self._cond:
            busy, since, broken = self._busy, self._status_time, self._broken
        if broken:
            return broken
        if busy is not None:
            name, start, limit = busy
            if now - start > limit:
                return ('%s has not returned after %.1f s (limit %.1f s: the motion plus call_margin); is '
                        'wsg_50_driver hung?' % (name, now - start, limit))
            return ''
        if not self.use_status:
            return self._probe(now)
        if since is None:
            return 'no gripper status on %s yet' % self.status_topic
        if now - since > self.status_timeout:
            return ('no gripper status on %s for %.2f s (limit %.2f s): is wsg_50_driver running (status at '
                    '>= 5 Hz: its `rate`)?' % (self.status_topic, now - since, self.status_timeout))
        return ''

    def _probe(self, now):
        """Without status: every PROBE_PERIOD s, whether the driver's stop service still accepts a connection
        (the real driver exits when its gripper connection is reset, without unregistering its services)."""
        if self._probed is not None and now - self._probed[0] < PROBE_PERIOD:
            return self._probed[1]
        try:
            rospy.wait_for_service(self.names['stop'], timeout=self.service_timeout)
            text = ''
        except rospy.ROSException as error:
            text = '%s does not answer (is wsg_50_driver running?): %s' % (self.names['stop'], error)
        self._probed = (rospy.get_time(), text)
        if not text and self._force is not None and (self._probe_call is None or not self._probe_call.is_alive()):
            # A hung call shows as busy past its limit in health(); a failed one breaks the state (_call).
            self._probe_call = threading.Thread(target=self._probe_set_force, name='wsg_probe', daemon=True)
            self._probe_call.start()
        return text

    def _probe_set_force(self):
        try:
            self._call('set_force', float(self._force), wait=False)
        except GripperError as error:
            rospy.logdebug('wsg probe: %s', error)

    def _limit(self, args):
        """s a call may take: the longest motion at its speed (Move: width, speed) plus the margin."""
        speed = args[1] if len(args) == 2 and args[1] > 0 else None
        return (110.0 / speed if speed else 0.0) + self.call_margin

    def missing(self):
        out = []
        for name in ('move', 'grasp', 'release', 'set_force', 'ack', 'stop'):
            try:
                rospy.wait_for_service(self.names[name], timeout=0.05)
            except rospy.ROSException:
                out.append('gripper service %s' % self.names[name])
        if self._status is None and self.use_status:
            out.append('gripper status on %s' % self.status_topic)
        return out

    def _call(self, name, *args, **kwargs):
        accept = kwargs.get('accept', (0,))
        service = self.names[name]
        limit = self._limit(args)
        with self._cond:
            busy = self._busy
        wait = max(0.0, busy[2] - (rospy.get_time() - busy[1])) if busy is not None else 0.0
        # A probe (wait=False) never queues behind a real call.
        timeout = wait + self.service_timeout if kwargs.get('wait', True) else 0.0
        if not self._call_lock.acquire(timeout=timeout):
            raise GripperError('%s%s not sent: the gripper is still busy with %s' % (
                service, _args(args), busy[0] if busy else 'another call'))
        try:
            with self._cond:
                self._busy = (service, rospy.get_time(), limit)
            try:
                rospy.wait_for_service(service, timeout=self.service_timeout)
                response = self.proxies[name](*args)
            except rospy.ROSException as error:
                text = '%s is not available (is wsg_50_driver running?): %s' % (service, error)
                self._set_broken(text)
                raise GripperError(text)
            except rospy.ServiceException as error:
                # The driver returns false on a rejected command (its code is in its log and the text, if any);
                # a driver that dies during the call breaks its connection ("transport error").
                text = '%s%s failed: %s' % (service, _args(args), error)
                if 'transport error' in str(error) or 'unable to connect' in str(error):
                    self._set_broken(text)
                raise GripperError(text)
        finally:
            with self._cond:
                self._busy = None
                if self._status_time is not None:
                    self._status_time = max(self._status_time, rospy.get_time())
            self._call_lock.release()
        if not self.use_status:
            self._set_broken('')     # the driver answered: whatever broke before is over (a respawned driver)
        code = getattr(response, 'error', 0)
        if code not in accept:
            raise GripperError('%s%s answered error %d (%s)' % (self.names[name], _args(args), code,
                                                                ERROR_NAMES.get(code, 'unknown')))
        return response

    def _set_broken(self, text):
        with self._cond:
            self._broken = text

    def _fresh_status(self):
        """The first status message received after now (the motion call has returned), or the latest one."""
        with self._cond:
            count = self._status_count
            self._cond.wait_for(lambda: self._status_count > count, timeout=self.status_timeout)
            if self._status is None:
                raise GripperError('no gripper status on %s' % self.status_topic)
            return self._status

    def open(self, width):
        self._held = False
        self._call('move', float(width), float(self.speed))

    def release(self, width):
        self._held = False
        self._call('release', float(width), float(self.speed))

    def grasp(self, force):
        self._held = False
        self._call('set_force', float(force))
        self._force = float(force)
        code = self._call('grasp', float(self.grasp_width), float(self.grasp_speed), accept=(0, REFUSED)).error
        answer = 'grasp answered %d%s' % (code, ' (no part found, or refused: see the driver\'s log)'
                                          if code == REFUSED else '')
        if not self.use_status:
            self._held = code == 0
            return self._held, answer
        # The status may lag the service's return by a cycle or two (force still 0 while "Grasping"): give it
        # HOLD_SETTLE seconds to show the grip before calling the grasp empty.
        status = self._fresh_status()
        deadline = time.monotonic() + HOLD_SETTLE
        while not self._holds(status) and time.monotonic() < deadline:
            status = self._fresh_status()
        text = '%s; width %.1f mm, force %.1f N, status %r' % (answer, status.width, status.force, status.status)
        return self._holds(status), text

    def _holds(self, status):
        return status.force >= self.min_force and status.width >= self.grasp_width + self.min_part_width

    def is_holding(self):
        if not self.use_status:
            return self._held
        with self._cond:
            status = self._status
        return status is not None and self._holds(status)

    def ack(self):
        self._call('ack')

    def stop(self):
        self._call('stop')


def _args(args):
    return '(%s)' % ', '.join('%.1f' % a for a in args) if args else ''
