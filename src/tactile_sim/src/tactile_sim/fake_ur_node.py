"""Fake UR5e driver: the ROS names and types of Universal_Robots_ROS_Driver, on a perfectly tracking arm.

Run as node `fake_ur_driver` (script `fake_ur_driver`). The arithmetic is in `tactile_sim.ur5e`.

Provides (absolute names, as the real driver):
- Action `/scaled_pos_joint_traj_controller/follow_joint_trajectory` (control_msgs/FollowJointTrajectory),
  an actionlib ActionServer behaving like joint_trajectory_controller: one goal at a time, a new valid
  goal preempts the active one (which ends PREEMPTED), invalid goals are rejected with the result's
  error_code (INVALID_JOINTS -2, INVALID_GOAL -1) and an error_string saying what is wrong. The arm
  follows the trajectory exactly (actual = desired) at `~rate`, time-scaled by `~speed_scaling`, from
  where it is when the goal arrives (or at header.stamp, if that is in the future; a stamp in the past
  counts as now). A goal whose point velocities, or the velocities implied by its positions and times (from
  where the arm is), exceed `~joint_velocity_limits` is rejected (INVALID_GOAL, the error_string naming the
  joint and its limit) and the arm does not move: the real arm would protective-stop. Feedback every cycle;
  SUCCESSFUL (0) at the end. Cancel ends the goal PREEMPTED at once and brings the arm to rest as
  joint_trajectory_controller's `setHoldPosition` does: a cubic from where it is, at its velocity v, to the
  position p + v T / 2 with zero velocity at T = `~stop_duration` (its `stop_trajectory_duration`, 0.5 s in
  ur_robot_driver's controllers.yaml), time-scaled as any trajectory; T = 0 stops at once. A new goal
  during that deceleration takes over from the arm's state, as on the real controller.
  path/goal tolerances and goal_time_tolerance are accepted but never violated.
- `/joint_states` (sensor_msgs/JointState) at `~rate`, alphabetical joint order as the real driver
  (elbow, shoulder_lift, shoulder_pan, wrist_1..3), positions, velocities, zero efforts.
- tf: static `base_link` -> `base` (pi about z); at `~rate` `base_link` -> `tool0` and
  `base` -> `tool0_controller` (the same pose expressed in `base`), from forward kinematics.
- `/ur_hardware_interface/robot_program_running` (std_msgs/Bool, latched). While false, goals are
  rejected (INVALID_GOAL, "External Control is not running"); when it turns false, an active goal ends
  PREEMPTED and the arm holds (the real driver's controller_stopper stops the controller).
- `/ur_hardware_interface/script_command` (std_msgs/String, subscribed): as on the real robot, sending a
  script there ends External Control (robot_program_running turns false). The script is not executed.
- `/speed_scaling_factor` (std_msgs/Float64) at `~rate`: the `~speed_scaling` value.

Sim knobs (private services):
- `~set_program_running` (std_srvs/SetBool): start or stop "External Control".
- `~inject_abort` (std_srvs/Trigger): the next accepted goal aborts halfway through its trajectory with
  PATH_TOLERANCE_VIOLATED (-4); the arm stops where it is.

Parameters (private):
- `rate` (float, Hz, default 125, range (0, 1000]): control, feedback, joint_states and tf rate.
- `initial_positions` (list of 6 floats, rad, controller order shoulder_pan .. wrist_3; default
  [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]: tool0 pointing down at about (0.492, 0.133, 0.488) m in
  base_link, above a table in front of the robot).
- `speed_scaling` (float, default 1.0, range (0, 1]): the speed slider; 0.5 takes twice as long.
- `stop_duration` (float, s, default 0.5, range [0, 5]): the deceleration of a cancel (above).
- `joint_velocity_limits` (list of 6 floats, rad/s, controller order, default pi each (the UR5e's 180 deg/s,
  ur_description's joint_limits.yaml), each in (0, 3.1416]): goals faster than these are rejected.
- `program_running` (bool, default true): initial state of robot_program_running.
- `kinematics` (dict, optional): DH overrides, keys `d`, `a`, `alpha` (6 floats each) and `theta`
  (6 joint offsets), as from a calibration YAML; default the UR5e nominal values.
Invalid parameters end the node with a fatal log message saying which.
"""
import math
import sys

import actionlib
import numpy as np
import rospy
import tf2_ros
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryFeedback, FollowJointTrajectoryResult
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import SetBool, SetBoolResponse, Trigger, TriggerResponse
from trajectory_msgs.msg import JointTrajectoryPoint

from tactile_regrasp_common import transforms
from tactile_regrasp_common.ur5e import joint_vector
from tactile_sim import ur5e

ACTION_NAME = '/scaled_pos_joint_traj_controller/follow_joint_trajectory'
PROGRAM_RUNNING_TOPIC = '/ur_hardware_interface/robot_program_running'
SCRIPT_COMMAND_TOPIC = '/ur_hardware_interface/script_command'
DEFAULT_INITIAL_POSITIONS = [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
NOT_RUNNING_TEXT = ('External Control is not running on the robot (robot_program_running is false): '
                    'start the External Control program')


def _transform(parent, child, matrix, stamp):
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = matrix[:3, 3]
    q = transforms.matrix_to_quaternion(matrix)
    msg.transform.rotation.x, msg.transform.rotation.y, msg.transform.rotation.z, msg.transform.rotation.w = q
    return msg


def _result(code, text):
    result = FollowJointTrajectoryResult()
    result.error_code = code
    result.error_string = text
    return result


class _ActiveGoal(object):
    """The goal being executed: its handle, sampler, start time and optional injected fault time."""

    def __init__(self, handle, sampler, start, abort_at=None):
        self.handle = handle
        self.sampler = sampler
        self.start = start
        self.abort_at = abort_at  # trajectory (nominal) time at which to abort, or None


class FakeURDriver(object):
    """The ROS side of the fake driver; all state is guarded by the action server's (re-entrant) lock."""

    def __init__(self, rate, initial_positions, speed_scaling, program_running, kinematics,
                 velocity_limits=ur5e.UR5E_MAX_JOINT_SPEED, stop_duration=0.5):
        self.rate = rate
        self.stop_duration = float(stop_duration)
        self.braking = None   # (sampler, start) of a cancel's deceleration, or None
        self.velocity_limits = np.array(velocity_limits, dtype=float)
        self.speed_scaling = speed_scaling
        self.kinematics = kinematics
        self.positions = np.array(initial_positions, dtype=float)
        self.velocities = np.zeros(6)
        self.program_running = program_running
        self.active = None
        self.abort_next = False
        self._state_index = [ur5e.JOINT_NAMES.index(name) for name in ur5e.JOINT_STATES_ORDER]

        self.joint_pub = rospy.Publisher('/joint_states', JointState, queue_size=10)
        self.speed_pub = rospy.Publisher('/speed_scaling_factor', Float64, queue_size=10)
        self.running_pub = rospy.Publisher(PROGRAM_RUNNING_TOPIC, Bool, queue_size=1, latch=True)
        self.tf_pub = tf2_ros.TransformBroadcaster()
        self.static_tf_pub = tf2_ros.StaticTransformBroadcaster()
        self.server = actionlib.ActionServer(ACTION_NAME, FollowJointTrajectoryAction, self._on_goal,
                                             self._on_cancel, auto_start=False)
        self.lock = self.server.lock
        self.static_tf_pub.sendTransform(_transform('base_link', 'base', ur5e.T_BASE_LINK_BASE, rospy.Time.now()))
        self.running_pub.publish(Bool(data=program_running))
        rospy.Service('~set_program_running', SetBool, self._on_set_program_running)
        rospy.Service('~inject_abort', Trigger, self._on_inject_abort)
        rospy.Subscriber(SCRIPT_COMMAND_TOPIC, String, self._on_script_command, queue_size=10)
        self.server.start()

    # ---- action server callbacks (called with self.lock held) ----

    def _on_goal(self, handle):
        try:
            self._handle_goal(handle)
        except Exception as error:  # a bad goal must never take the node down
            text = 'goal could not be processed: %s' % error
            rospy.logwarn('fake_ur_driver: rejecting goal: %s', text)
            handle.set_rejected(_result(ur5e.INVALID_GOAL, text), text)

    def _handle_goal(self, handle):
        goal = handle.get_goal()
        if not self.program_running:
            rospy.logwarn('fake_ur_driver: rejecting goal: %s', NOT_RUNNING_TEXT)
            handle.set_rejected(_result(ur5e.INVALID_GOAL, NOT_RUNNING_TEXT), NOT_RUNNING_TEXT)
            return
        trajectory = goal.trajectory
        names = list(trajectory.joint_names)
        points = [(p.positions, p.velocities, p.time_from_start.to_sec(), p.accelerations)
                  for p in trajectory.points]
        code, text = ur5e.validate_trajectory(names, points)
        if code != ur5e.SUCCESSFUL:
            rospy.logwarn('fake_ur_driver: rejecting goal (error_code %d): %s', code, text)
            handle.set_rejected(_result(code, text), text)
            return
        ordered = ur5e.reorder_points(names, points)
        code, text = ur5e.check_velocity_limits(self.positions, ordered, self.velocity_limits)
        if code != ur5e.SUCCESSFUL:
            rospy.logwarn_throttle(1.0, 'fake_ur_driver: rejecting goal (error_code %d): %s' % (code, text))
            handle.set_rejected(_result(code, text), text)
            return
        now = rospy.Time.now()
        start = trajectory.header.stamp if trajectory.header.stamp > now else now
        sampler = ur5e.TrajectorySampler(self.positions, ordered, self.speed_scaling, self.velocities)
        self.braking = None   # the new goal takes over from the arm's state
        abort_at = None
        if self.abort_next:
            self.abort_next = False
            abort_at = 0.5 * sampler.nominal_duration
            rospy.loginfo('fake_ur_driver: this goal will abort (injected fault) at %.3f s trajectory time',
                          abort_at)
        self._preempt_active('preempted by a new goal')
        handle.set_accepted()
        self.active = _ActiveGoal(handle, sampler, start, abort_at)
        rospy.logdebug('fake_ur_driver: accepted a goal of %d points, %.3f s', len(points), sampler.duration)

    def _on_cancel(self, handle):
        if self.active is not None and self.active.handle == handle:
            self._brake()
            self.active = None
            handle.set_canceled(_result(ur5e.SUCCESSFUL, 'canceled; holding position'), 'canceled')
        else:
            handle.set_canceled(None, 'canceled before execution')

    # ---- helpers (self.lock held) ----

    def _hold(self):
        self.velocities = np.zeros(6)
        self.braking = None

    def _brake(self):
        """A cancel: decelerate to rest in stop_duration (the controller's hold trajectory), or at once."""
        if self.stop_duration <= 0.0 or not np.any(self.velocities):
            self._hold()
            return
        v = self.velocities.copy()
        stop = self.positions + 0.5 * self.stop_duration * v
        sampler = ur5e.TrajectorySampler(self.positions, [(stop, np.zeros(6), self.stop_duration)],
                                         self.speed_scaling, v)
        self.braking = (sampler, rospy.Time.now())

    def _preempt_active(self, text):
        if self.active is not None:
            handle = self.active.handle
            self.active = None
            self._hold()
            handle.set_canceled(_result(ur5e.SUCCESSFUL, text), text)

    def _set_program_running(self, running):
        with self.lock:
            changed = running != self.program_running
            self.program_running = running
            if not running:
                self._preempt_active('External Control stopped; the controller was stopped')
                self._hold()
            if changed:
                self.running_pub.publish(Bool(data=running))
        if changed:
            rospy.loginfo('fake_ur_driver: robot_program_running is now %s', running)

    # ---- sim knobs ----

    def _on_set_program_running(self, request):
        self._set_program_running(bool(request.data))
        return SetBoolResponse(success=True, message='robot_program_running is %s' % bool(request.data))

    def _on_inject_abort(self, _request):
        with self.lock:
            self.abort_next = True
        rospy.loginfo('fake_ur_driver: the next goal will abort halfway with PATH_TOLERANCE_VIOLATED')
        return TriggerResponse(success=True, message='the next goal aborts halfway with PATH_TOLERANCE_VIOLATED')

    def _on_script_command(self, msg):
        rospy.logwarn('fake_ur_driver: script_command received (%d characters, not executed); '
                      'External Control stops, as on the real robot', len(msg.data))
        self._set_program_running(False)

    # ---- control cycle ----

    def step(self):
        """One control cycle: advance the active goal, then publish joint states and tf."""
        with self.lock:
            now = rospy.Time.now()
            if self.active is not None:
                self._advance(now)
            elif self.braking is not None:
                self._decelerate(now)
            positions = self.positions.copy()
            velocities = self.velocities.copy()
        self._publish_state(now, positions, velocities)

    def _advance(self, now):
        goal = self.active
        elapsed = (now - goal.start).to_sec()
        if elapsed < 0.0:  # header.stamp in the future: wait for it
            return
        tau = elapsed * goal.sampler.speed_scaling
        if goal.abort_at is not None and tau >= goal.abort_at:
            self.positions, _ = goal.sampler.sample_nominal(goal.abort_at)
            self._hold()
            self.active = None
            text = 'path tolerance violated (injected fault in the fake driver); the arm stopped'
            rospy.logwarn('fake_ur_driver: aborting goal: %s', text)
            goal.handle.set_aborted(_result(ur5e.PATH_TOLERANCE_VIOLATED, text), text)
            return
        desired, desired_v = goal.sampler.sample(elapsed)
        self.positions, self.velocities = desired, desired_v
        self._publish_feedback(now, tau, desired, desired_v)
        if elapsed >= goal.sampler.duration:
            self.positions = goal.sampler.final_positions.copy()
            self._hold()
            self.active = None
            goal.handle.set_succeeded(_result(ur5e.SUCCESSFUL, ''), 'trajectory executed')

    def _decelerate(self, now):
        sampler, start = self.braking
        elapsed = (now - start).to_sec()
        self.positions, self.velocities = sampler.sample(elapsed)
        if elapsed >= sampler.duration:
            self.positions = sampler.final_positions.copy()
            self._hold()

    def _publish_feedback(self, now, tau, positions, velocities):
        feedback = FollowJointTrajectoryFeedback()
        feedback.header.stamp = now
        feedback.joint_names = list(ur5e.JOINT_NAMES)
        stamp = rospy.Duration.from_sec(tau)
        feedback.desired = JointTrajectoryPoint(positions=positions.tolist(), velocities=velocities.tolist(),
                                                time_from_start=stamp)
        feedback.actual = JointTrajectoryPoint(positions=positions.tolist(), velocities=velocities.tolist(),
                                               time_from_start=stamp)
        feedback.error = JointTrajectoryPoint(positions=[0.0] * 6, velocities=[0.0] * 6, time_from_start=stamp)
        self.active.handle.publish_feedback(feedback)

    def _publish_state(self, now, positions, velocities):
        state = JointState()
        state.header.stamp = now
        state.name = list(ur5e.JOINT_STATES_ORDER)
        state.position = [float(positions[i]) for i in self._state_index]
        state.velocity = [float(velocities[i]) for i in self._state_index]
        state.effort = [0.0] * 6
        self.joint_pub.publish(state)
        self.speed_pub.publish(Float64(data=self.speed_scaling))
        tool_in_base = self.kinematics.forward(positions)
        self.tf_pub.sendTransform([
            _transform('base_link', 'tool0', ur5e.T_BASE_LINK_BASE.dot(tool_in_base), now),
            _transform('base', 'tool0_controller', tool_in_base, now),
        ])

    def shutdown(self):
        with self.lock:
            if self.active is not None:
                handle, self.active = self.active.handle, None
                try:
                    handle.set_aborted(_result(ur5e.INVALID_GOAL, 'driver shut down'), 'driver shut down')
                except Exception:  # publishers may already be gone
                    pass


def _read_parameters():
    """The private parameters, checked; raises ValueError naming the bad one."""
    rate = rospy.get_param('~rate', 125.0)
    try:
        rate = float(rate)
    except (TypeError, ValueError):
        raise ValueError('~rate must be a number, got %r' % (rate,))
    if not (0.0 < rate <= 1000.0):
        raise ValueError('~rate must be in (0, 1000] Hz, got %r' % rate)
    raw = rospy.get_param('~initial_positions', DEFAULT_INITIAL_POSITIONS)
    try:
        initial = [float(v) for v in raw]
    except (TypeError, ValueError):
        raise ValueError('~initial_positions must be a list of 6 numbers, got %r' % (raw,))
    if len(initial) != 6 or not all(math.isfinite(v) for v in initial):
        raise ValueError('~initial_positions must be 6 finite numbers, got %r' % (raw,))
    scaling = rospy.get_param('~speed_scaling', 1.0)
    try:
        scaling = float(scaling)
    except (TypeError, ValueError):
        raise ValueError('~speed_scaling must be a number, got %r' % (scaling,))
    if not (0.0 < scaling <= 1.0):
        raise ValueError('~speed_scaling must be in (0, 1], got %r' % scaling)
    running = rospy.get_param('~program_running', True)
    if not isinstance(running, bool):
        raise ValueError('~program_running must be a bool, got %r' % (running,))
    kinematics = ur5e.UR5eKinematics(rospy.get_param('~kinematics', None))
    limits = joint_vector(rospy.get_param('~joint_velocity_limits', list(ur5e.UR5E_MAX_JOINT_SPEED)),
                          '~joint_velocity_limits (rad/s)', 0.0, 3.1416)
    stop_duration = rospy.get_param('~stop_duration', 0.5)
    if isinstance(stop_duration, bool) or not isinstance(stop_duration, (int, float)) or \
            not 0.0 <= stop_duration <= 5.0:
        raise ValueError('~stop_duration must be a number in [0, 5] s, got %r' % (stop_duration,))
    return rate, initial, scaling, running, kinematics, limits, float(stop_duration)


def main(argv=None):
    rospy.init_node('fake_ur_driver', argv=argv)
    try:
        rate, initial, scaling, running, kinematics, limits, stop_duration = _read_parameters()
    except ValueError as error:
        rospy.logfatal('fake_ur_driver: %s', error)
        return 1
    driver = FakeURDriver(rate, initial, scaling, running, kinematics, limits, stop_duration)
    rospy.on_shutdown(driver.shutdown)
    rospy.loginfo('fake_ur_driver: running at %.0f Hz, speed scaling %.2f, a cancel decelerates over %.2f s, '
                  'External Control %s', rate, scaling, stop_duration, 'running' if running else 'stopped')
    timer = rospy.Rate(rate)
    while not rospy.is_shutdown():
        driver.step()
        try:
            timer.sleep()
        except rospy.ROSTimeMovedBackwardsException:
            continue
        except rospy.ROSInterruptException:
            break
    return 0


if __name__ == '__main__':
    sys.exit(main())
