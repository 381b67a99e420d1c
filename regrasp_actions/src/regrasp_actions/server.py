"""The `regrasp` action server (tactile_regrasp_msgs/Regrasp): the ROS layer over `regrasp_actions.episode`.

It reads the parameters (README: names, types, defaults, ranges), builds the UR5e arm, WSG50 gripper and
rotation-detector adapters, waits until all three answer (logging what is missing, throttled) and only then
starts the SimpleActionServer (``auto_start=False``). Each goal is resolved (object pose into the base frame
with tf2, length, threshold, attempt limit, the direction sign from the GelSight frame in tf or the
`direction_sign` override) and run as one `RegraspEpisode`; its `Outcome` sets exactly one terminal state.

Threading: the goal runs in SimpleActionServer's execute thread; the subscriber callbacks only store the
latest messages (the detector adapter also wakes the goal thread).
"""
import math
import threading
import traceback

import actionlib
import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped
from tactile_regrasp_msgs.msg import ObjectDimensions, RegraspAction, RegraspFeedback, RegraspResult

from regrasp_actions import geometry, trajectory
from regrasp_actions.arm import UR5eArm, load_kinematics
from regrasp_actions.detector import RotationMonitor
from regrasp_actions.episode import PREEMPTED, SUCCEEDED, RegraspEpisode, Settings, Target
from regrasp_actions.gripper import Wsg50Gripper
from tactile_regrasp_common import transforms
from tactile_regrasp_common.ur5e import joint_vector


class ParamError(ValueError):
    pass


class GoalError(Exception):
    pass


def _number(name, default, low=None, high=None, low_open=False, integer=False):
    value = rospy.get_param('~' + name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise ParamError('parameter %s is %r; it must be a finite number' % (rospy.resolve_name('~' + name), value))
    if integer and int(value) != value:
        raise ParamError('parameter %s is %r; it must be an integer' % (rospy.resolve_name('~' + name), value))
    value = int(value) if integer else float(value)
    if (low is not None and (value < low or (low_open and value == low))) or (high is not None and value > high):
        raise ParamError('parameter %s is %r; it must be in %s%s, %s]' % (
            rospy.resolve_name('~' + name), value, '(' if low_open else '[', low, high if high is not None else 'inf'))
    return value


def _string(name, default, choices=None):
    value = rospy.get_param('~' + name, default)
    if not isinstance(value, str) or (choices and value not in choices):
        raise ParamError('parameter %s is %r; it must be %s' % (
            rospy.resolve_name('~' + name), value, 'one of ' + ', '.join(choices) if choices else 'a string'))
    return value


def _vector(name, default, low, high):
    """A list of 6 numbers (one per UR joint, controller order), each in (low, high]; ParamError naming it."""
    try:
        return joint_vector(rospy.get_param('~' + name, list(default)), 'parameter ' + rospy.resolve_name('~' + name),
                            low, high)
    except ValueError as error:
        raise ParamError(str(error))


def read_limits():
    """The arm's limits (trajectory.JointLimits) from the parameters; ParamError naming a bad one."""
    try:
        return trajectory.JointLimits(
            velocity=_vector('joint_velocity_limits', trajectory.UR5E_MAX_JOINT_SPEED, 0.0, 3.1416),
            acceleration=_vector('joint_acceleration_limits', trajectory.UR5E_MAX_JOINT_ACCELERATION, 0.0, 40.0),
            tcp_speed=_number('tcp_speed_limit', trajectory.UR5E_MAX_TCP_SPEED, 0.0, 3.0, low_open=True),
            max_duration=_number('max_motion_duration', 30.0, 0.0, 600.0, low_open=True))
    except ValueError as error:
        raise ParamError(str(error))


def _bool(name, default):
    value = rospy.get_param('~' + name, default)
    if not isinstance(value, bool):
        raise ParamError('parameter %s is %r; it must be true or false' % (rospy.resolve_name('~' + name), value))
    return value


def read_settings():
    """(Settings, other parameters dict); raises ParamError naming the bad parameter."""
    d = Settings()
    s = Settings(
        approach_height=_number('approach_height', d.approach_height, 0.0, 0.5),
        approach_speed=_number('approach_speed', d.approach_speed, 0.0, 0.5, low_open=True),
        descend_speed=_number('descend_speed', d.descend_speed, 0.0, 0.25, low_open=True),
        lift_speed=_number('lift_speed', d.lift_speed, 0.0, 0.25, low_open=True),
        place_speed=_number('place_speed', d.place_speed, 0.0, 0.25, low_open=True),
        lift_height=_number('lift_height', d.lift_height, 0.0, 0.3, low_open=True),
        extra_lift=_number('extra_lift', d.extra_lift, 0.0, 0.3),
        first_hold=_number('first_hold', d.first_hold, 0.0, 60.0),
        final_hold=_number('final_hold', d.final_hold, 0.0, 60.0),
        tcp_offset=_number('tcp_offset', d.tcp_offset, 0.0, 0.5, low_open=True),
        grasp_height=_number('grasp_height', d.grasp_height, -0.2, 0.2),
        closing_axis=_string('closing_axis', d.closing_axis, ('x', 'y')),
        open_width=_number('open_width', d.open_width, 0.0, 110.0, low_open=True),
        force=_number('force', d.force, 5.0, 80.0),
        rotation_threshold=_number('rotation_threshold', d.rotation_threshold, 0.0, math.pi / 2, low_open=True),
        policy=_string('policy', d.policy, ('paper', 'secant')),
        max_attempts=_number('max_attempts', d.max_attempts, 1, 100, integer=True),
        finger_margin=_number('finger_margin', d.finger_margin, 0.0, 0.2),
        censored_ratio=_number('censored_ratio', d.censored_ratio, 0.0, 10.0),
        stop_lead=_number('stop_lead', d.stop_lead, 0.0, 1.0),
        success_margin=_number('success_margin', d.success_margin, 0.0, 0.5),
        judge_time=_number('judge_time', d.judge_time, 0.0, 5.0),
        creep_factor=_number('creep_factor', d.creep_factor, 0.0, 1.0, low_open=True),
        creep_distance=_number('creep_distance', d.creep_distance, 0.0, 0.2),
        settle_timeout=_number('settle_timeout', d.settle_timeout, 0.0, 60.0, low_open=True),
        reset_frames=_number('reset_frames', d.reset_frames, 0, 100, integer=True),
        reset_timeout=_number('reset_timeout', d.reset_timeout, 0.0, 60.0, low_open=True),
        blackout_timeout=_number('blackout_timeout', d.blackout_timeout, 0.0, 10.0, low_open=True),
        placed_tolerance=_number('placed_tolerance', d.placed_tolerance, 0.0, 0.05),
        contact_loss_time=_number('contact_loss_time', d.contact_loss_time, 0.0, 5.0),
        driver_start_timeout=_number('driver_start_timeout', d.driver_start_timeout, 0.0, 60.0),
        min_object_length=_number('min_object_length', d.min_object_length, 0.0, 2.0, low_open=True),
        max_object_length=_number('max_object_length', d.max_object_length, 0.0, 2.0, low_open=True),
    )
    sign = _number('direction_sign', 0, -1, 1, integer=True)
    kin = rospy.get_param('~kinematics_config', '')
    try:
        kinematics = load_kinematics(kin)
    except ValueError as error:
        raise ParamError('parameter %s: %s' % (rospy.resolve_name('~kinematics_config'), error))
    other = dict(
        limits=read_limits(),
        direction_sign=sign,
        kinematics=kinematics,
        base_frame=_string('base_frame', 'base_link'),
        tool_frame=_string('tool_frame', 'tool0'),
        gelsight_frame=_string('gelsight_frame', 'gelsight_optical_frame'),
        trajectory_action=_string('trajectory_action', '/scaled_pos_joint_traj_controller/follow_joint_trajectory'),
        program_running_topic=_string('program_running_topic', '/ur_hardware_interface/robot_program_running'),
        joint_states_topic=_string('joint_states_topic', '/joint_states'),
        gripper_namespace=_string('gripper_namespace', '/wsg_50_driver'),
        detector_reset_service=_string('detector_reset_service', 'rotation_detector/reset'),
        acceleration=_number('acceleration', 0.25, 0.0, 2.0, low_open=True),
        stop_time=_number('stop_time', 0.1, 0.0, 2.0),
        gripper_speed=_number('gripper_speed', 100.0, 0.0, 420.0, low_open=True),
        grasp_speed=_number('grasp_speed', 50.0, 0.0, 420.0, low_open=True),
        grasp_width=_number('grasp_width', 0.0, 0.0, 110.0),
        min_grasp_force=_number('min_grasp_force', 1.0, 0.0, 80.0),
        min_part_width=_number('min_part_width', 2.0, 0.0, 110.0),
        transform_timeout=_number('transform_timeout', 2.0, 0.0, 60.0),
        object_timeout=_number('object_timeout', 2.0, 0.0, 60.0),
        object_max_age=_number('object_max_age', 5.0, 0.0, 3600.0, low_open=True),
        joint_states_timeout=_number('joint_states_timeout', 0.5, 0.0, 10.0, low_open=True),
        gripper_status_timeout=_number('gripper_status_timeout', 0.5, 0.0, 10.0, low_open=True),
        gripper_call_margin=_number('gripper_call_margin', 2.0, 0.0, 60.0, low_open=True),
        gripper_status=_bool('gripper_status', True),
    )
    try:
        s.validate()
    except ValueError as error:
        raise ParamError(str(error))
    return s, other


def transform_matrix(transform):
    """4x4 of a geometry_msgs/Transform."""
    t, q = transform.translation, transform.rotation
    return transforms.pose_matrix((t.x, t.y, t.z), (q.x, q.y, q.z, q.w))


def pose_to_matrix(pose):
    p, q = pose.position, pose.orientation
    return transforms.pose_matrix((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))


def matrix_to_pose_stamped(matrix, frame, stamp):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp = stamp
    position, q = transforms.matrix_to_pose(matrix)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = [float(v) for v in position]
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = [
        float(v) for v in q]
    return msg


class RegraspServer(object):

    def __init__(self, settings, params):
        self.settings = settings
        self.p = params
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.arm = UR5eArm(params['trajectory_action'], params['joint_states_topic'],
                           params['program_running_topic'], params['kinematics'], params['acceleration'],
                           joint_states_timeout=params['joint_states_timeout'], limits=params['limits'],
                           tcp_offset=settings.tcp_offset, stop_time=params['stop_time'])
        self.gripper = Wsg50Gripper(params['gripper_namespace'], params['gripper_speed'], params['grasp_speed'],
                                    params['grasp_width'], params['min_grasp_force'], params['min_part_width'],
                                    status_timeout=params['gripper_status_timeout'],
                                    call_margin=params['gripper_call_margin'],
                                    use_status=params['gripper_status'])
        self.detector = RotationMonitor('rotation_state', params['detector_reset_service'], settings.reset_timeout,
                                        settings.blackout_timeout)
        self._object_lock = threading.Lock()
        self._object = None
        self._object_time = None
        self.object_topic = rospy.resolve_name('object')
        rospy.Subscriber(self.object_topic, ObjectDimensions, self._on_object, queue_size=1)
        self._feedback = RegraspFeedback()
        self._result = RegraspResult()
        self.server = actionlib.SimpleActionServer('regrasp', RegraspAction, execute_cb=self.execute,
                                                   auto_start=False)

    def _on_object(self, msg):
        with self._object_lock:
            self._object, self._object_time = msg, rospy.get_time()

    # ---- start-up ---------------------------------------------------------------------------------------

    def missing(self):
        return self.detector.missing() + self.arm.missing() + self.gripper.missing()

    def wait_and_start(self):
        """Start the action server once the detector, the arm and the gripper answer. False on shutdown."""
        while not rospy.is_shutdown():
            missing = self.missing()
            if not missing:
                self.server.start()
                rospy.loginfo('regrasp: detector, arm and gripper ready; action server %s started',
                              rospy.resolve_name('regrasp'))
                return True
            rospy.logwarn_throttle(5.0, 'regrasp: not starting the action server yet; waiting for: %s'
                                   % '; '.join(missing))
            try:
                rospy.sleep(0.2)
            except rospy.ROSInterruptException:
                break
        return False

    # ---- goal ------------------------------------------------------------------------------------------

    def execute(self, goal):
        try:
            self._execute(goal)
        except Exception as error:  # noqa: B902 - exactly one terminal state whatever happens
            rospy.logerr('regrasp: unexpected error: %s\n%s', error, traceback.format_exc())
            if self.server.is_active():
                self._result = RegraspResult(success=False, message='internal error: %s' % error)
                self.server.set_aborted(self._result, self._result.message)

    def _execute(self, goal):
        self._result = RegraspResult()
        try:
            target = self._target(goal)
        except GoalError as error:
            self._result.message = str(error)
            rospy.logerr('regrasp: goal aborted: %s', error)
            self.server.set_aborted(self._result, self._result.message)
            return
        rospy.loginfo('regrasp: goal: object at (%.3f, %.3f, %.3f) in %s, length %.3f m, threshold %.1f deg, '
                      'up to %d attempts', target.position[0], target.position[1], target.position[2],
                      self.p['base_frame'], target.length, math.degrees(target.rotation_threshold),
                      target.max_attempts)
        episode = RegraspEpisode(self.settings, self.arm, self.gripper, self.detector, _RosClock(),
                                 self.server.is_preempt_requested, self._publish_feedback, _log)
        outcome = episode.run(target)
        r = self._result
        r.success = outcome.success
        r.message = outcome.message
        r.attempts = outcome.attempts
        r.attempt_offsets = [float(v) for v in outcome.offsets]
        r.attempt_angles = [float(v) for v in outcome.angles]
        r.grasp_offset = float(outcome.offsets[-1]) if outcome.offsets else 0.0
        if outcome.grasp_pose is not None:
            r.grasp_pose = matrix_to_pose_stamped(outcome.grasp_pose, self.p['base_frame'], rospy.Time.now())
        if outcome.status == SUCCEEDED:
            rospy.loginfo('regrasp: %s', outcome.message)
            self.server.set_succeeded(r, outcome.message)
        elif outcome.status == PREEMPTED:
            self.server.set_preempted(r, outcome.message)
        else:
            self.server.set_aborted(r, outcome.message)

    def _publish_feedback(self, fb):
        f = self._feedback
        f.attempt, f.phase, f.grasp_offset, f.angle, f.rotation_state = (
            fb.attempt, fb.phase, float(fb.grasp_offset), float(fb.angle), int(fb.rotation_state))
        self.server.publish_feedback(f)

    def _lookup(self, target_frame, source_frame, what):
        try:
            return self.tf_buffer.lookup_transform(target_frame, source_frame, rospy.Time(0),
                                                   rospy.Duration(self.p['transform_timeout']))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException,
                tf2_ros.TransformException) as error:
            known = set()
            try:
                known = set(self.tf_buffer._getFrameStrings())
            except Exception:  # noqa: B902 - only for the message
                pass
            missing = [f for f in (target_frame, source_frame) if f not in known]
            raise GoalError('no transform %s -> %s for %s within %.1f s%s: %s' % (
                target_frame, source_frame, what, self.p['transform_timeout'],
                ' (frames missing from tf: %s)' % ', '.join(missing) if missing else '', error))

    def _latest_object(self):
        """The latest `object` message received within object_max_age s, waiting up to object_timeout s for one;
        GoalError when none comes (an old measurement may describe an object that has moved since)."""
        deadline = rospy.get_time() + self.p['object_timeout']
        while True:
            with self._object_lock:
                msg, stamp = self._object, self._object_time
            now = rospy.get_time()
            if msg is not None and now - stamp <= self.p['object_max_age']:
                return msg
            if now >= deadline or rospy.is_shutdown():
                if msg is None:
                    raise GoalError('the goal needs the `object` message (empty object_pose frame_id or '
                                    'object_length 0) and none arrived on %s within %.1f s; is object_size running?'
                                    % (self.object_topic, self.p['object_timeout']))
                raise GoalError('the latest `object` message on %s is %.1f s old (object_max_age %.1f s) and no newer '
                                'one came within %.1f s; is object_size running?'
                                % (self.object_topic, now - stamp, self.p['object_max_age'],
                                   self.p['object_timeout']))
            rospy.sleep(0.05)

    def _check_goal(self, goal):
        """Refuses goal fields that no planner means (a planner bug): 0 means "the default", nothing else does."""
        length, threshold = goal.object_length, goal.rotation_threshold
        if not (length == 0 or self.settings.length_ok(length)):
            raise GoalError('goal object_length is %r m; it must be 0 (take the measured length) or in [%g, %g] m '
                            '(parameters min_object_length, max_object_length)'
                            % (length, self.settings.min_object_length, self.settings.max_object_length))
        if not (threshold == 0 or (math.isfinite(threshold) and 0 < threshold <= math.pi / 2)):
            raise GoalError('goal rotation_threshold is %r rad; it must be 0 (the server\'s %.4f) or in (0, pi/2]'
                            % (threshold, self.settings.rotation_threshold))
        if goal.max_attempts > 100:
            raise GoalError('goal max_attempts is %d; it must be 0 (the server\'s %d) or in [1, 100]'
                            % (goal.max_attempts, self.settings.max_attempts))
        p, q = goal.object_pose.pose.position, goal.object_pose.pose.orientation
        if goal.object_pose.header.frame_id and not all(
                math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w)):
            raise GoalError('goal object_pose is not finite: position (%r, %r, %r), orientation (%r, %r, %r, %r)'
                            % (p.x, p.y, p.z, q.x, q.y, q.z, q.w))

    def _target(self, goal):
        base = self.p['base_frame']
        self._check_goal(goal)
        obj = None
        if not goal.object_pose.header.frame_id or goal.object_length == 0:
            obj = self._latest_object()
        if goal.object_pose.header.frame_id:
            frame, pose = goal.object_pose.header.frame_id, goal.object_pose.pose
        else:
            if not obj.header.frame_id:
                raise GoalError('the `object` message on %s has no header.frame_id' % self.object_topic)
            frame, pose = obj.header.frame_id, obj.pose
        if goal.object_length > 0:
            length = float(goal.object_length)
        elif math.isfinite(obj.length) and obj.length > 0:
            length = float(obj.length)
        else:
            raise GoalError('object_length is 0 and the `object` message on %s has length %r m; it must be > 0'
                            % (self.object_topic, obj.length))
        try:
            pose_in_frame = pose_to_matrix(pose)
        except ValueError as error:
            raise GoalError('bad object pose: %s' % error)
        if frame != base:
            pose_in_frame = transform_matrix(self._lookup(base, frame, 'the object pose').transform).dot(pose_in_frame)
        position, quaternion = transforms.matrix_to_pose(pose_in_frame)
        threshold = goal.rotation_threshold if goal.rotation_threshold > 0 else self.settings.rotation_threshold
        attempts = int(goal.max_attempts) if goal.max_attempts > 0 else self.settings.max_attempts
        return Target(tuple(position), tuple(quaternion), length, float(threshold), attempts,
                      self._direction_sign_function())

    def _direction_sign_function(self):
        override = self.p['direction_sign']
        if override != 0:
            return lambda grasp, axis: override
        # The sensor is rigid on the finger: its orientation in the tool frame, looked up once per goal.
        gel = transform_matrix(self._lookup(self.p['tool_frame'], self.p['gelsight_frame'],
                                            'the direction sign (or set ~direction_sign to +1 or -1)').transform)

        def sign(grasp, axis):
            sensor_z = np.asarray(grasp)[:3, :3].dot(gel[:3, 2])
            return geometry.direction_sign(axis, sensor_z)
        return sign


class _RosClock(object):
    @staticmethod
    def now():
        return rospy.get_time()

    @staticmethod
    def sleep(seconds):
        rospy.sleep(seconds)


def _log(level, text):
    log = {'info': rospy.loginfo, 'warn': rospy.logwarn, 'error': rospy.logerr}.get(level, rospy.loginfo)
    log('regrasp: %s' % text)


def main():
    rospy.init_node('regrasp_server')
    try:
        settings, params = read_settings()
    except ParamError as error:
        rospy.logfatal('regrasp_server: %s', error)
        return 1
    server = RegraspServer(settings, params)
    if server.wait_and_start():
        rospy.spin()
    return 0
