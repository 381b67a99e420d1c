"""Node `wsg50_emulator` (script `wsg50_emulator`): the ROS layer over `tactile_sim.wsg50_emulator.Wsg50Emulator`.

A WSG50 on a TCP port for the real driver (``wsg_50_driver wsg_50_ip``, protocol tcp, com_mode polling): the
protocol subset, the behaviour and the faults are in `tactile_sim.wsg50_emulator`. The gripper's time is the
wall clock (the real driver's too), not /use_sim_time.

Parameters (private, read at start; a bad value stops the node with a message naming it)
- `host` (string, default 127.0.0.1): address to listen on.
- `port` (int, default 0, range [0, 65535]): TCP port; 0 = any free port. The port bound is written to
  `~bound_port` (0 until then: a launch file sets it to 0 and the driver's wrapper
  `wsg50_emulator_port` waits for it).
- `rate` (float, Hz, default 50, range (0, 1000]): publishing rate of `~fingers`.
- `initial_width` (float, mm, default 110, range [0, 110]): finger opening at start.
- `default_force` (float, N, default 40, range [5, 80]): grasping force limit until the driver sets one.
- `no_part_status` (int, default 18 = E_CMD_FAILED, range [0, 30] without 26): what a grasp that found no part
  answers.

Published
- `~fingers` (wsg_50_common/Status) at `~rate`, also while the driver blocks in a motion call: the
  emulated fingers for the simulated world (`sim_world`'s `~wsg_status_topic`): status = the model's word
  ("Idle", "Holding", "No part found", ... `tactile_sim.wsg50`), width mm, speed mm/s (signed), acc mm/s^2,
  force N (grip force, 0 unless holding), force_finger0 = force_finger1 = force.
- `~connected` (std_msgs/Bool, latched): whether a driver is connected.

Subscribed: `/tactile_sim/object_between_fingers` (std_msgs/Float32): the object's width across the fingers,
mm; NaN = none (nothing until the first message; negative or infinite values are ignored with a warning).

Fault services (simulation only; each applies once)
- `~fail_next` (wsg_50_common/Conf, val = a GCL error code 1..30 but 26): the next command that is not a
  query nor the acknowledge is answered that code at once. `~fail_next_fast_stop` (Conf): the same, and the
  gripper enters the fast-stop state: motions are refused (E_ACCESS_DENIED) until the driver's `ack`.
- `~answer_late` (Conf, val = delay in s, [0, 3600]): the replies to the next non-query command leave late.
- `~drop_connection` (std_srvs/SetBool, data: true = RST, false = FIN): close the driver's connection.
A refused request answers error 1 (Conf) or success false (SetBool) with the reason in the log.
"""
import math

import rospy
from std_msgs.msg import Bool, Float32
from std_srvs.srv import SetBool, SetBoolResponse
from wsg_50_common.msg import Status
from wsg_50_common.srv import Conf, ConfResponse

from tactile_sim import wsg50
from tactile_sim import wsg50_emulator
from tactile_sim import wsg50_protocol as p

OBJECT_TOPIC = '/tactile_sim/object_between_fingers'
SHUTDOWN_LINGER = 3.0  # s a connected driver is still served at shutdown
_LOG = {'info': rospy.loginfo, 'warn': rospy.logwarn, 'error': rospy.logerr}


def _param(name, default, valid, range_text, kind=float):
    value = rospy.get_param('~' + name, default)
    try:
        number = kind(value)
    except (TypeError, ValueError):
        raise ValueError('parameter ~%s = %r is not a number (range %s)' % (name, value, range_text))
    if isinstance(value, bool) or (kind is int and number != value) or not (math.isfinite(number) and valid(number)):
        raise ValueError('parameter ~%s = %r is outside %s' % (name, value, range_text))
    return number


class Wsg50EmulatorNode(object):

    def __init__(self):
        host = str(rospy.get_param('~host', '127.0.0.1'))
        port = _param('port', 0, lambda v: 0 <= v <= 65535, '[0, 65535]', int)
        self.rate = _param('rate', 50.0, lambda v: 0.0 < v <= 1000.0, '(0, 1000] Hz')
        width = _param('initial_width', wsg50.WIDTH_MAX, lambda v: wsg50.WIDTH_MIN <= v <= wsg50.WIDTH_MAX,
                       '[0, 110] mm')
        force = _param('default_force', wsg50.FORCE_DEFAULT, lambda v: wsg50.FORCE_MIN <= v <= wsg50.FORCE_MAX,
                       '[5, 80] N')
        no_part = _param('no_part_status', p.E_CMD_FAILED, lambda v: 0 <= v <= 30 and v != p.E_CMD_PENDING,
                         '[0, 30] without 26', int)
        self._object_width = None
        self.emulator = wsg50_emulator.Wsg50Emulator(host=host, port=port, object_width=lambda: self._object_width,
                                                     initial_width=width, force=force, no_part_status=no_part,
                                                     log=lambda level, text: _LOG[level](text))
        self._fingers_pub = rospy.Publisher('~fingers', Status, queue_size=10)
        self._connected_pub = rospy.Publisher('~connected', Bool, queue_size=1, latch=True)
        self._connected = None
        rospy.Subscriber(OBJECT_TOPIC, Float32, self._on_object, queue_size=10)
        self._services = [
            rospy.Service('~fail_next', Conf, lambda req: self._fault(self.emulator.fail_next, int(req.val), req.val)),
            rospy.Service('~fail_next_fast_stop', Conf,
                          lambda req: self._fault(lambda code: self.emulator.fail_next(code, fast_stop=True),
                                                  int(req.val), req.val)),
            rospy.Service('~answer_late', Conf, lambda req: self._fault(self.emulator.answer_late, req.val, req.val)),
            rospy.Service('~drop_connection', SetBool, self._on_drop),
        ]
        bound = self.emulator.start()
        rospy.set_param('~bound_port', bound)

    def _fault(self, inject, value, raw):
        if isinstance(value, int) and float(raw) != value:
            rospy.logerr('fault refused: %r is not a whole number', raw)
            return ConfResponse(error=1)
        try:
            inject(value)
        except ValueError as err:
            rospy.logerr('fault refused: %s', err)
            return ConfResponse(error=1)
        return ConfResponse(error=0)

    def _on_drop(self, req):
        if not self.emulator.drop_connection(reset=req.data):
            rospy.logwarn('drop_connection: no client is connected')
            return SetBoolResponse(success=False, message='no client is connected')
        return SetBoolResponse(success=True, message='connection dropped (%s)' % ('RST' if req.data else 'FIN'))

    def _on_object(self, msg):
        try:
            width = wsg50.object_width(msg.data)
        except ValueError as error:
            rospy.logwarn_throttle(5.0, 'Ignoring the %s on %s' % (error, OBJECT_TOPIC))
            return
        self._object_width = width

    def publish(self):
        f = self.emulator.fingers()
        self._fingers_pub.publish(Status(status=f.status, width=f.width, speed=f.speed, acc=f.acc, force=f.force,
                                         force_finger0=f.force, force_finger1=f.force))
        if f.connected != self._connected:
            self._connected = f.connected
            self._connected_pub.publish(Bool(data=f.connected))

    def spin(self):
        rate = rospy.Rate(self.rate)
        try:
            while not rospy.is_shutdown() and self.emulator.alive:
                try:
                    self.publish()
                    rate.sleep()
                except rospy.ROSInterruptException:
                    break
                except rospy.ROSException as err:
                    if not rospy.is_shutdown():
                        rospy.logwarn('wsg50_emulator: %s', err)
        finally:
            # The driver, on SIGINT, announces its disconnect a second later and hangs without an answer.
            self.emulator.close(linger=SHUTDOWN_LINGER)
        return 0 if rospy.is_shutdown() else 1


def main():
    """Entry point of scripts/wsg50_emulator; returns the process exit code."""
    rospy.init_node('wsg50_emulator')
    try:
        node = Wsg50EmulatorNode()
    except (ValueError, OSError) as err:
        rospy.logfatal('WSG50 emulator not started: %s', err)
        return 1
    return node.spin()
