"""The rotation detector as the regrasp episode sees it: `rotation_state` frames and the `~reset` service.

Interface: ``reset()``, ``wait_frame(after_seq, timeout)`` -> `episode.Frame` or None, ``latest()``,
``health()`` ('' while a frame came within ``blackout_timeout``, else what is wrong), and
``missing()`` for the server's start-up check (ready when `rotation_state` is fresh and the reset service
answers). Threading: the subscriber callback runs in a rospy thread and wakes the goal thread through a
condition variable, so a frame is acted on as soon as it arrives (no polling delay); frames are handed out in order,
and none that arrived before the last successful ``reset()`` (the previous contact's) is handed out after it.
"""
import collections
import threading

import rospy
from tactile_regrasp_msgs.msg import RotationState
from std_srvs.srv import Trigger

from regrasp_actions.episode import DetectorError, Frame


class RotationMonitor(object):

    def __init__(self, topic='rotation_state', reset_service='rotation_detector/reset', reset_timeout=2.0,
                 blackout_timeout=0.5):
        self.topic = rospy.resolve_name(topic)
        self.reset_name = rospy.resolve_name(reset_service)
        self.reset_timeout = reset_timeout
        self.blackout_timeout = blackout_timeout
        self._cond = threading.Condition()
        self._latest = None
        self._recent = collections.deque(maxlen=100)
        self._seq = 0
        self._floor = 0   # frames up to this seq came before the last reset: never handed out after it
        self._reset = rospy.ServiceProxy(self.reset_name, Trigger)
        rospy.Subscriber(self.topic, RotationState, self._on_state, queue_size=50)

    def _on_state(self, msg):
        with self._cond:
            self._seq += 1
            self._latest = Frame(self._seq, rospy.get_time(), int(msg.state), bool(msg.unstable), float(msg.angle),
                                 msg.markers_tracked > 0)
            self._recent.append(self._latest)
            self._cond.notify_all()

    def missing(self):
        out = []
        try:
            rospy.wait_for_service(self.reset_name, timeout=0.05)
        except rospy.ROSException:
            out.append('rotation detector reset service %s' % self.reset_name)
        health = self.health()
        if health:
            out.append('rotation detector frames (%s)' % health)
        return out

    def reset(self):
        try:
            rospy.wait_for_service(self.reset_name, timeout=self.reset_timeout)
            response = self._reset()
        except (rospy.ROSException, rospy.ServiceException) as error:
            raise DetectorError('detector reset %s failed: %s' % (self.reset_name, error))
        if not response.success:
            raise DetectorError('detector reset %s refused: %s' % (self.reset_name, response.message))
        with self._cond:
            self._floor = self._seq

    def health(self):
        with self._cond:
            latest = self._latest
        if latest is None:
            return 'no rotation_state on %s yet' % self.topic
        age = rospy.get_time() - latest.time
        if age > self.blackout_timeout:
            return ('tactile blackout: no rotation_state on %s for %.2f s (limit %.2f s, blackout_timeout); are the '
                    'GelSight driver and the rotation detector running?' % (self.topic, age, self.blackout_timeout))
        return ''

    def latest(self):
        with self._cond:
            return self._latest

    def wait_frame(self, after_seq, timeout):
        with self._cond:
            after_seq = max(after_seq, self._floor)
            if not self._cond.wait_for(lambda: self._latest is not None and self._latest.seq > after_seq,
                                       timeout=max(0.0, timeout)):
                return None
            # The oldest frame not seen yet, so that none is skipped when the goal thread was busy.
            return next(f for f in self._recent if f.seq > after_seq)
