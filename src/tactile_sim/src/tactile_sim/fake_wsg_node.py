"""Fake wsg_50_driver: the ROS layer over `tactile_sim.wsg50.Wsg50`, on the real driver's names and types.

Run it as node `wsg_50_driver` (script `fake_wsg_driver`), so that the private names below resolve to the
real ones (`/wsg_50_driver/move`, ...). Units: mm, mm/s, mm/s^2, N, as the real driver. Time is the ROS
clock (`rospy.get_time()`, so /use_sim_time works).

Services (polling mode of the real driver: a motion call blocks until the motion ends)
- `~move`, `~grasp`, `~release` (wsg_50_common/Move: width mm [0, 110], speed mm/s (0, 420]).
- `~homing` (std_srvs/Empty): open to 110 mm at 100 mm/s. `~stop` (std_srvs/Empty): halt at once; the
  motion call in progress then returns with error 19 (E_CMD_ABORTED). `~ack` (std_srvs/Empty): no-op.
- `~set_force` (wsg_50_common/Conf, N [5, 80]), `~set_acceleration` (wsg_50_common/Conf, mm/s^2 [100, 5000]).
- `~move_incrementally` (wsg_50_common/Incr: direction "open" | "close", increment mm >= 0, at 20 mm/s).
- `~inject_failure` (std_srvs/Trigger, simulation only): the next move/grasp/release call fails with
  error 18 (E_CMD_FAILED) without moving; the one after works again.
A rejected command (error 255 for a width, speed, force, acceleration, direction or increment out of
range; 18 for an injected failure) is logged with its code and the call fails (rospy.ServiceException),
as the real driver's `return false`. A finished motion answers `error`: 0, 19 (stopped) or 29
(E_AXIS_BLOCKED: a move/release closed onto the object). A grasp that found nothing succeeds with
error 0; the status then says "No part found" with force 0 (see `tactile_sim.wsg50`). Motion calls are
served one at a time (a second one waits for the first); stop, set_* and inject_failure never wait.

Published topics, at `~rate` Hz
- `~status` (wsg_50_common/Status): status word (`tactile_sim.wsg50`: "Idle", "Positioning", "Grasping",
  "Holding", "No part found", "Part lost", "Releasing"), width mm, speed mm/s (signed, + opening), acc
  mm/s^2 (the setting), force N (grip force, 0 unless holding), force_finger0 = force_finger1 = force.
- `~moving` (std_msgs/Bool): true while the fingers move.
- `/joint_states` (sensor_msgs/JointState, absolute as in the real driver: remap it), frame
  `wsg50_base_link`: `wsg50_finger_left_joint` at -width/2 and `wsg50_finger_right_joint` at +width/2, in
  metres; velocities likewise (m/s); efforts = grip force (N) on both.

Subscribed topics
- `/tactile_sim/object_between_fingers` (std_msgs/Float32): width of the object across the fingers, mm;
  NaN = nothing between them. Nothing until the first message. Negative or infinite values are ignored
  with a throttled warning.

Parameters (private, read at start; a bad value stops the node with a message naming it)
- `rate` (float, Hz, default 50, range (0, 1000]): publishing rate.
- `initial_width` (float, mm, default 110, range [0, 110]): finger opening at start.
- `default_force` (float, N, default 40, range [5, 80]): grasping force until `~set_force`.
- `status_during_motion` (bool, default true): publish the topics while a motion call blocks. The real driver in
  polling mode (one ROS thread, a timer) publishes nothing until the call returns: false behaves like it.
- `nalt_codes` (bool, default false): answer as nalt's real driver does (measured on tactile_sim's WSG50 emulator,
  README.md): a move/grasp/release/incremental move that does not end E_SUCCESS answers error 255 (stopped,
  blocked, an injected failure; a grasp that found no part too: the gripper answers E_CMD_FAILED), instead of
  the code; only an out-of-range request still fails the call.
- `publish_status` (bool, default true): false publishes nothing at all (no `~status`, `~moving`,
  `/joint_states`), as nalt's driver built with GCC >= 5 in polling mode.

Threading: rospy serves every service call in its own thread and the publishing loop runs in the main
thread; one lock guards the model, another serialises motion calls.
"""
import math
import threading
import time

import rospy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float32
from std_srvs.srv import Empty, EmptyResponse, Trigger, TriggerResponse
from wsg_50_common.msg import Status
from wsg_50_common.srv import Conf, ConfResponse, Incr, IncrResponse, Move, MoveResponse

from tactile_sim import wsg50

OBJECT_TOPIC = '/tactile_sim/object_between_fingers'
JOINT_NAMES = ('wsg50_finger_left_joint', 'wsg50_finger_right_joint')
POLL_PERIOD = 0.002  # s, how often a blocked motion call looks at the model


class FakeWsg50Node(object):
    """Services, publishers and the subscriber of the fake driver around one `Wsg50` model."""

    def __init__(self):
        self.rate = self._param('rate', 50.0, lambda v: 0.0 < v <= 1000.0, '(0, 1000] Hz')
        initial_width = self._param('initial_width', wsg50.WIDTH_MAX,
                                    lambda v: wsg50.WIDTH_MIN <= v <= wsg50.WIDTH_MAX, '[0, 110] mm')
        default_force = self._param('default_force', wsg50.FORCE_DEFAULT,
                                    lambda v: wsg50.FORCE_MIN <= v <= wsg50.FORCE_MAX, '[5, 80] N')
        self.status_during_motion = rospy.get_param('~status_during_motion', True)
        if not isinstance(self.status_during_motion, bool):
            raise ValueError('parameter ~status_during_motion = %r is not a bool' % (self.status_during_motion,))
        self.nalt_codes = self._bool_param('nalt_codes', False)
        self.publish_status = self._bool_param('publish_status', True)
        self._in_call = False
        self._lock = threading.Lock()
        self._motion_lock = threading.Lock()
        self._object_width = None
        self._model = wsg50.Wsg50(width=initial_width, force=default_force,
                                  object_width=lambda: self._object_width, time=rospy.get_time())

        self._status_pub = rospy.Publisher('~status', Status, queue_size=10)
        self._moving_pub = rospy.Publisher('~moving', Bool, queue_size=10)
        self._joint_pub = rospy.Publisher('/joint_states', JointState, queue_size=10)
        self._object_sub = rospy.Subscriber(OBJECT_TOPIC, Float32, self._on_object, queue_size=10)
        self._services = [
            rospy.Service('~move', Move, lambda req: self._motion_call('move', req.width, req.speed)),
            rospy.Service('~grasp', Move, lambda req: self._motion_call('grasp', req.width, req.speed)),
            rospy.Service('~release', Move, lambda req: self._motion_call('release', req.width, req.speed)),
            rospy.Service('~homing', Empty, self._on_homing),
            rospy.Service('~stop', Empty, self._on_stop),
            rospy.Service('~ack', Empty, self._on_ack),
            rospy.Service('~set_force', Conf, lambda req: self._conf_call('set_force', req.val)),
            rospy.Service('~set_acceleration', Conf, lambda req: self._conf_call('set_acceleration', req.val)),
            rospy.Service('~move_incrementally', Incr, self._on_incr),
            rospy.Service('~inject_failure', Trigger, self._on_inject_failure),
        ]
        rospy.loginfo('Fake WSG50 ready: width %.1f mm, force %.1f N, publishing at %.1f Hz on %s',
                      initial_width, default_force, self.rate, rospy.resolve_name('~status'))

    @staticmethod
    def _bool_param(name, default):
        value = rospy.get_param('~' + name, default)
        if not isinstance(value, bool):
            raise ValueError('parameter ~%s = %r is not a bool' % (name, value))
        return value

    @staticmethod
    def _param(name, default, valid, range_text):
        value = rospy.get_param('~' + name, default)
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError('parameter ~%s = %r is not a number (range %s)' % (name, value, range_text))
        if not (math.isfinite(value) and valid(value)):
            raise ValueError('parameter ~%s = %r is outside %s' % (name, value, range_text))
        return value

    # ---- model access ------------------------------------------------------------------------------

    def _advance(self):
        """Bring the model to the current ROS time; call with self._lock held."""
        self._model.advance_to(rospy.get_time())

    def _run(self, name, start):
        """Start a command (`start(model)` -> Command) and block until it is done; its final Command."""
        # Motion calls are served one at a time, as by a driver that talks to one gripper.
        while not self._motion_lock.acquire(timeout=0.1):
            if rospy.is_shutdown():
                raise rospy.ServiceException('%s: node is shutting down' % name)
        try:
            with self._lock:
                self._advance()
                cmd = start(self._model)
                self._in_call = True
            while not cmd.done:
                if rospy.is_shutdown():
                    raise rospy.ServiceException('%s: node is shutting down' % name)
                time.sleep(POLL_PERIOD)
                with self._lock:
                    self._advance()
            return cmd
        finally:
            with self._lock:
                self._in_call = False
            self._motion_lock.release()

    def _reject_if_failed(self, name, args, cmd, rejected_codes):
        if cmd.code in rejected_codes:
            rospy.logerr('%s(%s) failed: error %d (%s)', name, args, cmd.code, cmd.message)
            raise rospy.ServiceException('%s failed: error %d (%s)' % (name, cmd.code, cmd.message))
        if cmd.code != wsg50.E_SUCCESS:
            rospy.logwarn('%s(%s) ended with error %d (%s)', name, args, cmd.code, cmd.message)

    # ---- service handlers --------------------------------------------------------------------------

    def _answer(self, cmd):
        """The response's error for a finished command: its code, or nalt's 0 / 255."""
        if not self.nalt_codes:
            return cmd.code
        with self._lock:
            empty = cmd.kind == 'grasp' and cmd.code == wsg50.E_SUCCESS and not self._model.holding
        return 255 if cmd.code != wsg50.E_SUCCESS or empty else 0

    def _motion_call(self, name, width, speed):
        args = '%.2f mm, %.2f mm/s' % (width, speed)
        cmd = self._run(name, lambda model: getattr(model, name)(width, speed))
        rejected = (wsg50.E_RANGE,) if self.nalt_codes else (wsg50.E_RANGE, wsg50.E_CMD_FAILED)
        self._reject_if_failed(name, args, cmd, rejected)
        return MoveResponse(error=self._answer(cmd))

    def _on_homing(self, _req):
        cmd = self._run('homing', lambda model: model.homing())
        self._reject_if_failed('homing', '', cmd, (wsg50.E_RANGE, wsg50.E_CMD_FAILED))
        return EmptyResponse()

    def _on_incr(self, req):
        args = '%r, %.2f mm' % (req.direction, req.increment)
        cmd = self._run('move_incrementally', lambda model: model.move_incrementally(req.direction, req.increment))
        self._reject_if_failed('move_incrementally', args, cmd, (wsg50.E_RANGE, wsg50.E_CMD_FAILED))
        return IncrResponse(error=self._answer(cmd))

    def _on_stop(self, _req):
        with self._lock:
            self._advance()
            self._model.stop()
        rospy.logwarn('Stop: fingers halted at %.2f mm', self._model.width)
        return EmptyResponse()

    def _on_ack(self, _req):
        with self._lock:
            self._model.ack()
        return EmptyResponse()

    def _conf_call(self, name, value):
        with self._lock:
            self._advance()
            cmd = getattr(self._model, name)(value)
        self._reject_if_failed(name, '%.2f' % value, cmd, (wsg50.E_RANGE,))
        rospy.loginfo('%s: %.2f', name, value)
        return ConfResponse(error=cmd.code)

    def _on_inject_failure(self, _req):
        with self._lock:
            self._model.inject_failure()
        rospy.logwarn('Injected failure: the next move/grasp/release fails with error %d', wsg50.E_CMD_FAILED)
        return TriggerResponse(success=True, message='the next move/grasp/release call fails with error %d (%s)'
                               % (wsg50.E_CMD_FAILED, wsg50.ERROR_TEXT[wsg50.E_CMD_FAILED]))

    # ---- topics ------------------------------------------------------------------------------------

    def _on_object(self, msg):
        try:
            width = wsg50.object_width(msg.data)
        except ValueError as error:
            rospy.logwarn_throttle(5.0, 'Ignoring the %s on %s' % (error, OBJECT_TOPIC))
            return
        with self._lock:
            self._advance()
            self._object_width = width

    def publish(self):
        """Advance the model and publish status, moving and joint states once."""
        with self._lock:
            self._advance()
            if (self._in_call and not self.status_during_motion) or not self.publish_status:
                return
            m = self._model
            status = Status(status=m.status, width=m.width, speed=m.speed, acc=m.acc, force=m.force,
                            force_finger0=m.force_finger0, force_finger1=m.force_finger1)
            moving = m.moving
        joints = JointState()
        joints.header.stamp = rospy.Time.now()
        joints.header.frame_id = 'wsg50_base_link'
        joints.name = list(JOINT_NAMES)
        joints.position = [-status.width / 2000.0, status.width / 2000.0]
        joints.velocity = [0.0 - status.speed / 2000.0, status.speed / 2000.0]
        joints.effort = [status.force, status.force]
        self._status_pub.publish(status)
        self._moving_pub.publish(Bool(data=moving))
        self._joint_pub.publish(joints)

    def spin(self):
        rate = rospy.Rate(self.rate)
        while not rospy.is_shutdown():
            self.publish()
            try:
                rate.sleep()
            except rospy.ROSTimeMovedBackwardsException:
                rospy.logwarn('ROS time moved backwards; the gripper model waits for it to catch up')
            except rospy.ROSInterruptException:
                break


def main():
    """Entry point of scripts/fake_wsg_driver; returns the process exit code."""
    rospy.init_node('wsg_50_driver')
    try:
        node = FakeWsg50Node()
    except ValueError as err:
        rospy.logfatal('Fake WSG50 not started: %s', err)
        return 1
    node.spin()
    return 0
