"""Arm adapters for the regrasp episode. Another arm is one more class with the same four methods.

Interface (what `regrasp_actions.episode` calls):
- ``health()`` -> '' while the driver is alive (joint states fresher than ``joint_states_timeout``, External
  Control running), else what is wrong.
- ``current_pose()`` -> 4x4 pose of the tool flange (tool0) in the base frame; raises ArmError when unknown
  or stale. ``last_pose()``: the last known one however old (None before the first joint states).
- ``move_line(pose, speed)`` -> a motion along the straight Cartesian line to ``pose`` (TCP speed in m/s);
  its ``poll()`` is None while it runs, '' on arrival, or the error text. Raises ArmError when it cannot start.
- ``stop()``: stop as soon as the arm's limits allow and hold.
- ``missing()`` -> list of what is not ready yet (empty: ready), for the server's start-up check.

`UR5eArm` drives Universal_Robots_ROS_Driver's `scaled_pos_joint_traj_controller` (control_msgs/
FollowJointTrajectory) with the analytic UR5e IK of `regrasp_actions.ur5e_kinematics`. Every trajectory is
brought within the arm's limits (`trajectory.limit_timing`: joint speeds and accelerations, the flange's and
the TCP's speed, joint positions) before it is sent; one that cannot be is refused (ArmError naming the joint
and the limit) and nothing moves. ``stop()`` brakes: it replaces the trajectory by one point, where the arm
comes to rest when it decelerates evenly from its current joint velocities v within ``stop_time`` (longer if
a joint's acceleration limit needs it: T >= |v_i| / a_i), q + v T / 2 at T with zero velocity; the controller
splines from its state to it (joint_trajectory_controller's trajectory replacement). A cancel instead makes
the controller decelerate over its `stop_trajectory_duration` (0.5 s in ur_robot_driver), 5x longer;
``stop_time`` 0 keeps that cancel, which is also the fallback when the joint velocities are unknown or stale
or the brake cannot be sent. Threading: the
joint-state and program-state callbacks run in rospy's threads and only replace whole values; the action
client is used from the goal thread only (``stop`` included).
"""
import math
import threading
import traceback

import actionlib
import numpy as np
import rospy
from actionlib.action_client import CommState
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from regrasp_actions import trajectory
from regrasp_actions.episode import ArmError
from regrasp_actions.ur5e_kinematics import (JOINT_NAMES, KinematicsError, LineTooLong, Ur5eKinematics,
                                             dh_from_joint_origins)

ERROR_CODES = {0: 'SUCCESSFUL', -1: 'INVALID_GOAL', -2: 'INVALID_JOINTS', -3: 'OLD_HEADER_TIMESTAMP',
               -4: 'PATH_TOLERANCE_VIOLATED', -5: 'GOAL_TOLERANCE_VIOLATED'}
STATE_NAMES = {getattr(GoalStatus, n): n for n in ('PENDING', 'ACTIVE', 'PREEMPTED', 'SUCCEEDED', 'ABORTED',
                                                   'REJECTED', 'PREEMPTING', 'RECALLING', 'RECALLED', 'LOST')}


def load_kinematics(value):
    """Ur5eKinematics from the `kinematics_config` parameter: '' (nominal), the path of a YAML file in
    ur_description's default_kinematics.yaml / ur_calibration format (`kinematics:` with per-joint x, y, z,
    roll, pitch, yaw), or a dict: that same per-joint form, or DH overrides (d1, a2, a3, d4, d5, d6 or d, a,
    alpha, theta lists). ValueError on bad input, naming what is wrong."""
    if value in (None, '', {}):
        return Ur5eKinematics()
    if isinstance(value, str):
        import yaml
        try:
            with open(value) as stream:
                data = yaml.safe_load(stream)
        except (IOError, OSError, yaml.YAMLError) as error:
            raise ValueError('cannot read kinematics_config %r: %s' % (value, error))
    else:
        data = value
    if isinstance(data, dict) and isinstance(data.get('kinematics'), dict):
        data = data['kinematics']
    if not isinstance(data, dict):
        raise ValueError('kinematics_config must be a dict or a YAML file of one, got %r' % (data,))
    if any(isinstance(v, dict) for v in data.values()):
        return Ur5eKinematics(dh_from_joint_origins(data))
    return Ur5eKinematics(data)


class _TrajectoryMotion(object):
    """One FollowJointTrajectory goal, tracked through its own goal handle."""

    def __init__(self, arm, handle, duration):
        self.arm = arm
        self.handle = handle
        self.duration = duration
        self.deadline = rospy.get_time() + 3.0 * duration + 5.0
        self.stopped = False
        self.result = None

    def poll(self):
        if self.result is not None:
            return self.result
        if self.stopped:
            self.result = 'stopped'
            return self.result
        if self.handle.get_comm_state() != CommState.DONE:
            if rospy.get_time() > self.deadline:
                self.handle.cancel()
                self.result = 'no result from %s by the expected end of the trajectory (+ margin)' % self.arm.action
            elif not self.arm.program_running:
                self.result = 'robot_program_running turned false (External Control stopped)'
            return self.result
        state = self.handle.get_goal_status()
        result = self.handle.get_result()
        code = result.error_code if result is not None else None
        if state == GoalStatus.SUCCEEDED and (code is None or code == 0):
            self.result = ''
        else:
            self.result = 'trajectory %s%s%s' % (
                STATE_NAMES.get(state, str(state)),
                '' if code is None else ', error_code %d (%s)' % (code, ERROR_CODES.get(code, '?')),
                '' if result is None or not result.error_string else ': %s' % result.error_string)
        return self.result


class UR5eArm(object):
    """UR5e through FollowJointTrajectory; straight lines by analytic IK, nearest solution to the current joints."""

    def __init__(self, action='/scaled_pos_joint_traj_controller/follow_joint_trajectory',
                 joint_states='/joint_states', program_running='/ur_hardware_interface/robot_program_running',
                 kinematics=None, acceleration=0.25, line_step=0.002, max_joint_step=0.1, joint_speed=0.5,
                 joint_states_timeout=0.5, max_samples=2000, limits=None, tcp_offset=0.15, stop_time=0.1):
        self.action = rospy.resolve_name(action)
        self.kin = kinematics or Ur5eKinematics()
        self.acceleration = acceleration
        self.line_step = line_step
        self.max_joint_step = max_joint_step
        self.joint_speed = joint_speed
        self.joint_states_timeout = joint_states_timeout
        self.max_samples = max_samples
        self.limits = limits or trajectory.JointLimits()
        self.tcp_offset = tcp_offset
        self.stop_time = float(stop_time)
        self.last_timing = None
        self.last_stop = None     # (how, duration s) of the last stop: ('brake' | 'cancel', T)
        self._lock = threading.Lock()
        self._positions = {}
        self._velocities = {}
        self._stamp = None
        self.program_running = False
        self._program_seen = False
        self.motion = None
        # A plain ActionClient: each motion keeps its own goal handle (no SimpleActionClient warnings about the
        # transitions of a cancelled goal arriving after the next one was sent).
        self.client = actionlib.ActionClient(self.action, FollowJointTrajectoryAction)
        self.joint_topic = rospy.resolve_name(joint_states)
        self.program_topic = rospy.resolve_name(program_running)
        rospy.Subscriber(self.joint_topic, JointState, self._on_joints, queue_size=50)
        rospy.Subscriber(self.program_topic, Bool, self._on_program, queue_size=1)

    def _on_joints(self, msg):
        # /joint_states comes in alphabetical order, and the WSG publishes its fingers there too: map by name.
        update = {n: p for n, p in zip(msg.name, msg.position) if n in JOINT_NAMES}
        if not update:
            return
        speeds = {n: v for n, v in zip(msg.name, msg.velocity) if n in JOINT_NAMES} if len(msg.velocity) == len(
            msg.name) else {}
        with self._lock:
            self._positions.update(update)
            for name in update:
                if name in speeds:
                    self._velocities[name] = speeds[name]
                else:
                    self._velocities.pop(name, None)
            if len(self._positions) == 6:
                self._stamp = rospy.get_time()

    def _on_program(self, msg):
        self.program_running = bool(msg.data)
        self._program_seen = True

    def missing(self):
        out = []
        if not self.client.wait_for_server(rospy.Duration(0.05)):
            out.append('arm action server %s' % self.action)
        if self._stamp is None:
            out.append('the six UR joints on %s' % self.joint_topic)
        if not self._program_seen:
            out.append('%s (no message yet)' % self.program_topic)
        elif not self.program_running:
            out.append('%s true (start External Control on the robot)' % self.program_topic)
        return out

    def current_joints(self):
        with self._lock:
            stamp = self._stamp
            q = [self._positions.get(n) for n in JOINT_NAMES]
        if stamp is None:
            raise ArmError('no joint states of the six UR joints on %s yet' % self.joint_topic)
        age = rospy.get_time() - stamp
        if age > self.joint_states_timeout:
            raise ArmError('joint states on %s are %.2f s old (limit %.2f s); is the UR driver running?'
                           % (self.joint_topic, age, self.joint_states_timeout))
        return np.array(q, dtype=float)

    def current_pose(self):
        return self.kin.forward(self.current_joints())

    def last_pose(self):
        with self._lock:
            if self._stamp is None:
                return None
            q = [self._positions[n] for n in JOINT_NAMES]
        return self.kin.forward(np.array(q, dtype=float))

    def health(self):
        with self._lock:
            stamp = self._stamp
        if stamp is None:
            return 'no joint states of the six UR joints on %s yet' % self.joint_topic
        age = rospy.get_time() - stamp
        if age > self.joint_states_timeout:
            return ('no joint states on %s for %.2f s (limit %.2f s): is the UR driver running?'
                    % (self.joint_topic, age, self.joint_states_timeout))
        if not self.program_running:
            return '%s is false: External Control stopped on the robot' % self.program_topic
        # One look, no wait (a killed driver drops the result and feedback connections at once).
        if not self.client.wait_for_server(rospy.Duration(1e-6)):
            return 'the arm action server %s is not connected; is the UR driver running?' % self.action
        return ''

    def move_line(self, pose, speed):
        if not self.program_running:
            raise ArmError('%s is false: start External Control on the robot' % self.program_topic)
        q0 = self.current_joints()
        start = self.kin.forward(q0)
        goal = np.asarray(pose, dtype=float)
        try:
            path = self.kin.cartesian_line(q0, goal, step=self.line_step, max_joint_step=self.max_joint_step,
                                           max_samples=self.max_samples)
            distance = float(np.linalg.norm(goal[:3, 3] - start[:3, 3]))
            r = start[:3, :3].T.dot(goal[:3, :3])
            angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))
            # A turn counts as the distance the fingertips sweep (0.15 m from the flange).
            length = max(distance, 0.15 * angle)
            times, _ = trajectory.line_timing(path, length, speed, self.acceleration)
        except LineTooLong as error:
            raise ArmError('no motion to tool0 at (%.3f, %.3f, %.3f): %s' % (goal[0, 3], goal[1, 3], goal[2, 3], error))
        except KinematicsError as error:
            # No straight line (singularity, reach): a joint-space move to the IK solution nearest the current joints.
            q_goal = self.kin.nearest(goal, q0)
            if q_goal is None:
                raise ArmError('no IK solution for tool0 at (%.3f, %.3f, %.3f): %s'
                               % (goal[0, 3], goal[1, 3], goal[2, 3], error))
            rospy.logwarn('regrasp: no straight line (%s); moving in joint space instead', error)
            path, times, _ = trajectory.joint_timing(q0, q_goal, self.joint_speed, self.acceleration * 4)
        times, velocities = self._within_limits(path, times, goal)
        return self._send(path, times, velocities)

    def _within_limits(self, path, times, goal):
        """(times, velocities) of ``path`` within the arm's limits; ArmError (nothing sent) when impossible."""
        tcp = np.array([self.tcp_points(q) for q in path])
        try:
            timing = trajectory.limit_timing(path, times, self.limits, tcp)
        except trajectory.LimitError as error:
            raise ArmError('refused the motion to tool0 at (%.3f, %.3f, %.3f) before sending it: %s (limits: '
                           'parameters joint_velocity_limits, joint_acceleration_limits, tcp_speed_limit, '
                           'max_motion_duration)' % (goal[0, 3], goal[1, 3], goal[2, 3], error))
        self.last_timing = timing
        if timing.scaled:
            rospy.loginfo_throttle(
                1.0, 'regrasp: motion slowed to the arm\'s limits, %.2f s -> %.2f s (%s; peak %s %.2f -> %.2f rad/s); '
                'lower speed or acceleration parameters, or a path further from singularities, avoid it'
                % (timing.nominal_duration, timing.duration, timing.reason, timing.peak_before[0],
                   timing.peak_before[1], timing.peak_after[1]))
        return timing.times, timing.velocities

    def tcp_points(self, q):
        """Positions (2 x 3) of the flange and of the TCP (``tcp_offset`` along tool0 z) at joints ``q``."""
        t = self.kin.forward(q)
        return np.array([t[:3, 3], t[:3, 3] + self.tcp_offset * t[:3, 2]])

    def _send(self, path, times, velocities):
        # A goal sent before the connections to a (re)started controller are up would be lost without a word.
        if not self.client.wait_for_server(rospy.Duration(0.3)):
            raise ArmError('the arm action server %s is not connected; is the UR driver running?' % self.action)
        msg = JointTrajectory()
        msg.joint_names = list(JOINT_NAMES)
        # The first sample is where the arm is now: the controller starts from its own state.
        for q, t, v in zip(path[1:], times[1:], velocities[1:]):
            msg.points.append(JointTrajectoryPoint(positions=[float(x) for x in q], velocities=[float(x) for x in v],
                                                   time_from_start=rospy.Duration.from_sec(float(t))))
        goal = FollowJointTrajectoryGoal(trajectory=msg)  # goal_time_tolerance stays 0: the speed slider may slow us
        self.motion = _TrajectoryMotion(self, self.client.send_goal(goal), float(times[-1]))
        return self.motion

    def stop(self, timeout=0.5):
        """Brake to rest (or cancel, see the module docstring) and hold. Waits (up to ``timeout`` s more than the
        deceleration) for the controller to confirm, so that the next command starts from rest."""
        motion = self.motion
        if motion is None or motion.result is not None or motion.stopped:
            return
        motion.stopped = True
        brake = self._brake()
        if brake is None:
            motion.handle.cancel()
            self.last_stop = ('cancel', None)
            waiting, extra = motion.handle, 0.0
        else:
            waiting, extra = brake.handle, brake.duration
        if self.health():
            return   # a lost driver confirms nothing: do not wait for it
        deadline = rospy.get_time() + extra + timeout
        while waiting.get_comm_state() != CommState.DONE and rospy.get_time() < deadline:
            rospy.sleep(0.002)
        if brake is not None and brake.handle.get_comm_state() == CommState.DONE and \
                brake.handle.get_goal_status() in (GoalStatus.REJECTED, GoalStatus.RECALLED):
            # A refused brake leaves the old trajectory running on the controller: cancel it after all.
            rospy.logwarn('regrasp: the controller refused the braking trajectory; cancelling the motion instead')
            motion.handle.cancel()
            self.last_stop = ('cancel', None)

    def brake_point(self, q, v):
        """(positions, T): where joints at ``q`` moving at ``v`` come to rest decelerating evenly, and when: T =
        max(stop_time, max_i |v_i| / a_i) (a_i the acceleration limits), q + v T / 2."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        needed = float(np.max(np.abs(v) / self.limits.acceleration))
        duration = max(self.stop_time, needed)
        return q + 0.5 * duration * v, duration

    def _brake(self):
        """Sends the braking trajectory; returns its motion (with ``duration``), or None to cancel instead."""
        if self.stop_time <= 0.0:
            return None
        with self._lock:
            stamp = self._stamp
            q = [self._positions.get(n) for n in JOINT_NAMES]
            v = [self._velocities.get(n) for n in JOINT_NAMES]
        if stamp is None or None in v or rospy.get_time() - stamp > self.joint_states_timeout:
            return None
        if not any(v):
            return None   # at rest already: the cancel holds it where it is
        target, duration = self.brake_point(q, v)
        msg = JointTrajectory()
        msg.joint_names = list(JOINT_NAMES)
        msg.points.append(JointTrajectoryPoint(positions=[float(x) for x in target], velocities=[0.0] * 6,
                                               time_from_start=rospy.Duration.from_sec(duration)))
        try:
            handle = self.client.send_goal(FollowJointTrajectoryGoal(trajectory=msg))
        except Exception as error:  # noqa: B902 - a failed brake falls back to the cancel
            rospy.logwarn('regrasp: could not send the braking trajectory (%s); cancelling instead\n%s', error,
                          traceback.format_exc())
            return None
        brake = _TrajectoryMotion(self, handle, duration)
        self.motion = brake
        self.last_stop = ('brake', duration)
        return brake
