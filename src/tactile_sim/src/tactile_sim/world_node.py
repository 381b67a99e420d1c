"""Node `sim_world` (script `sim_world`): the ROS layer over `tactile_sim.world.World`.

It closes the loop between the fake UR5e, the fake WSG50 and the simulated GelSight: the arm's joint
states give the gripper's grasp point, the WSG status says whether it holds, the world says what lies
between the fingers, moves the grasped object and renders the GelSight.

Parameters
- `/tactile_sim/object` (dict, shared with the fake Kinect): `shape` (bar), `length` (0.25 m), `width`
  (0.03 m), `height` (0.03 m), `x` (0.4919 m), `y` (0.1333 m), `yaw` (0 rad: the axis along base_link x,
  the Kinect's convention), `mass` (0.3 kg), `cog_offset` (0.04 m along the axis), `friction` (0.9).
  The defaults put the object's centre right below the default UR pose's grasp point (tool0 at about
  (0.4918, 0.1333, 0.4879) pointing down, so the grasp point is at (0.4918, 0.1333, 0.3379)); the fingers
  straddle it at its centre when the table is at z 0.3229 (``~table_height``), 4 cm off its centre of gravity.
- Private: `physics` ('gel' | 'pivot', default 'gel': the grasp physics, `tactile_sim.physics.MODELS`; the
  README gives each model's equations), `sensor` ('mini' | 'r15', default 'mini'), `tcp_length` (m, 0.15,
  (0, 1]), `table_height` (m, 0.0), `rate` (physics Hz, 200, (0, 2000]), `seed` (int, 0); the GelSight's
  mount on the tool:
  `gel_mount_xyz` (m, [0, -0.015, 0.15]) and `gel_mount_quaternion` ([x, y, z, w], [0, 0.7071068, 0.7071068,
  0]: z along tool0's +y, y along tool0's z), published as the static tf tool0 -> gelsight_optical_frame
  (with `publish_gel_tf`, true) and used for the sign of the rendered rotation (`tactile_sim.world`).
Bad parameters: a fatal log naming them, exit status 1.

Subscribed: `/joint_states` (only the six UR joints, by name; the WSG's finger joints are ignored), the
fingers on `~wsg_status_topic` (wsg_50_common/Status; default `/wsg_50_driver/status`, the fake driver's; with
the real driver and the WSG50 emulator `/wsg50_emulator/fingers`: the real driver publishes no status while a
motion call blocks, and its status text is not the model's words).

Published
- `/tactile_sim/object_between_fingers` (std_msgs/Float32, mm, NaN = nothing) at 50 Hz.
- `/tactile_sim/truth/object_pose` (geometry_msgs/PoseStamped, base_link, geometric centre) at 50 Hz.
- `/gelsight/image_raw` (sensor_msgs/Image bgr8, frame `gelsight_optical_frame`) and `/gelsight/camera_info`
  at the sensor's fps, as the GelSight driver.
- `/tactile_sim/truth/gelsight` (std_msgs/String, JSON per frame: time, gel_angle, object_angle, phase,
  attached, lift, grasp_offset, center_of_rotation, image_sign, ...; angles in rad, physics sign: + = the
  object's +axis side goes down; the GelSight images show image_sign x these angles, the sign from its mount).

Fault knobs: `~blackout` (std_srvs/SetBool): while true, no GelSight frames (image, camera_info, truth);
`~drop_fraction`, `~duplicate_fraction` (double, 0, [0, 1]): share of GelSight frames dropped, or published twice.

Threading: the physics runs in the main loop, the GelSight frames and the 50 Hz topics in rospy timers;
one lock guards the world and the latest inputs.
"""
import json
import math
import sys
import threading

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped, TransformStamped
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Float32, String
from std_srvs.srv import SetBool, SetBoolResponse
from wsg_50_common.msg import Status

from tactile_regrasp_common import transforms
from tactile_regrasp_common.transforms import quaternion_to_matrix
from tactile_sim import ur5e
from tactile_sim.dataset import image_message
from tactile_sim.physics import MODELS, ObjectSpec
from tactile_sim.renderer import PRESETS
from tactile_sim.world import DEFAULT_GEL_QUATERNION, DEFAULT_GEL_XYZ, World, frame_copies

OBJECT_PARAM = '/tactile_sim/object'
DEFAULT_OBJECT = {'shape': 'bar', 'length': 0.25, 'width': 0.03, 'height': 0.03, 'x': 0.4919, 'y': 0.1333,
                  'yaw': 0.0, 'mass': 0.3, 'cog_offset': 0.04, 'friction': 0.9}
BETWEEN_TOPIC = '/tactile_sim/object_between_fingers'
POSE_TOPIC = '/tactile_sim/truth/object_pose'
TRUTH_TOPIC = '/tactile_sim/truth/gelsight'
IMAGE_TOPIC = '/gelsight/image_raw'
INFO_TOPIC = '/gelsight/camera_info'
STATUS_TOPIC = '/wsg_50_driver/status'
GEL_FRAME = 'gelsight_optical_frame'
PUBLISH_RATE = 50.0


class ParamError(ValueError):
    pass


def _number(name, value, check=None, rule=''):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise ParamError('parameter %s is %r; it must be a finite number %s' % (name, value, rule))
    if check is not None and not check(float(value)):
        raise ParamError('parameter %s is %r; it must be %s' % (name, value, rule))
    return float(value)


def read_params():
    """(World keyword arguments, rate). Raises ParamError naming the bad parameter."""
    raw = rospy.get_param(OBJECT_PARAM, {})
    if not isinstance(raw, dict):
        raise ParamError('parameter %s is %r; it must be a dict' % (OBJECT_PARAM, raw))
    values = dict(DEFAULT_OBJECT)
    values.update({k: v for k, v in raw.items() if k in DEFAULT_OBJECT})
    for key in DEFAULT_OBJECT:
        if key != 'shape':
            values[key] = _number('%s/%s' % (OBJECT_PARAM, key), values[key])
    obj = ObjectSpec(shape=values['shape'], length=values['length'], width=values['width'],
                     height=values['height'], mass=values['mass'], cog_offset=values['cog_offset'],
                     friction=values['friction'])
    try:
        obj.validate()
    except ValueError as err:
        raise ParamError('parameter %s: %s' % (OBJECT_PARAM, err))
    sensor = rospy.get_param('~sensor', 'mini')
    if sensor not in PRESETS:
        raise ParamError('parameter %s is %r; it must be one of %s'
                         % (rospy.resolve_name('~sensor'), sensor, ', '.join(sorted(PRESETS))))
    physics = rospy.get_param('~physics', 'gel')
    if physics not in MODELS:
        raise ParamError('parameter %s is %r; it must be one of %s'
                         % (rospy.resolve_name('~physics'), physics, ', '.join(MODELS)))
    tcp = _number(rospy.resolve_name('~tcp_length'), rospy.get_param('~tcp_length', 0.15),
                  lambda v: 0.0 < v <= 1.0, 'in (0, 1] m')
    table = _number(rospy.resolve_name('~table_height'), rospy.get_param('~table_height', 0.0))
    rate = _number(rospy.resolve_name('~rate'), rospy.get_param('~rate', 200.0),
                   lambda v: 0.0 < v <= 2000.0, 'in (0, 2000] Hz')
    seed = rospy.get_param('~seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ParamError('parameter %s is %r; it must be an integer' % (rospy.resolve_name('~seed'), seed))
    xyz = rospy.get_param('~gel_mount_xyz', list(DEFAULT_GEL_XYZ))
    quat = rospy.get_param('~gel_mount_quaternion', list(DEFAULT_GEL_QUATERNION))
    for name, value, size in (('~gel_mount_xyz', xyz, 3), ('~gel_mount_quaternion', quat, 4)):
        if not isinstance(value, (list, tuple)) or len(value) != size or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
            raise ParamError('parameter %s is %r; it must be a list of %d finite numbers'
                             % (rospy.resolve_name(name), value, size))
    try:
        mount = quaternion_to_matrix(quat)
    except ValueError as err:
        raise ParamError('parameter %s: %s; it must be a non-zero quaternion [x, y, z, w]'
                         % (rospy.resolve_name('~gel_mount_quaternion'), err))
    norm = math.sqrt(sum(v * v for v in quat))
    quat = [v / norm for v in quat]
    kwargs = dict(obj=obj, x=values['x'], y=values['y'], yaw=values['yaw'], table_height=table,
                  tcp_length=tcp, sensor=sensor, seed=seed, gel_mount=mount, physics=physics)
    return kwargs, rate, (xyz, quat)


def gel_transform(xyz, quat):
    """The static tf tool0 -> gelsight_optical_frame of the mount."""
    t = TransformStamped()
    t.header.stamp = rospy.Time.now()
    t.header.frame_id = 'tool0'
    t.child_frame_id = GEL_FRAME
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = xyz
    (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w) = quat
    return t


def pose_message(position, rotation, stamp):
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = 'base_link'
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = [float(v) for v in position]
    m = np.eye(4)
    m[:3, :3] = rotation
    x, y, z, w = transforms.matrix_to_quaternion(m)
    msg.pose.orientation.x, msg.pose.orientation.y = float(x), float(y)
    msg.pose.orientation.z, msg.pose.orientation.w = float(z), float(w)
    return msg


def camera_info(config, stamp):
    """A pinhole model of the gel camera (focal length guessed for a ~70 degree field of view)."""
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = GEL_FRAME
    msg.width, msg.height = config.width, config.height
    f = 0.7 * config.width
    cx, cy = (config.width - 1) / 2.0, (config.height - 1) / 2.0
    msg.distortion_model = 'plumb_bob'
    msg.D = [0.0] * 5
    msg.K = [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0]
    msg.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.P = [f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


class SimWorldNode(object):

    def __init__(self, kwargs, rate):
        self.world = World(**kwargs)
        self.rate = rate
        self.kin = ur5e.UR5eKinematics()
        self.lock = threading.Lock()
        self.joints = {}
        self.tool_pose = None
        self.status = None
        self.blackout = False
        self.drop_fraction = rospy.get_param('~drop_fraction', 0.0)
        self.duplicate_fraction = rospy.get_param('~duplicate_fraction', 0.0)
        self.fault_rng = np.random.default_rng(rospy.get_param('~seed', 0) + 1)
        frame_copies(self.fault_rng, self.drop_fraction, self.duplicate_fraction)
        self.between_pub = rospy.Publisher(BETWEEN_TOPIC, Float32, queue_size=10)
        self.pose_pub = rospy.Publisher(POSE_TOPIC, PoseStamped, queue_size=10)
        self.image_pub = rospy.Publisher(IMAGE_TOPIC, Image, queue_size=2)
        self.info_pub = rospy.Publisher(INFO_TOPIC, CameraInfo, queue_size=2)
        self.truth_pub = rospy.Publisher(TRUTH_TOPIC, String, queue_size=10)
        rospy.Subscriber('/joint_states', JointState, self._on_joints, queue_size=20)
        status_topic = rospy.get_param('~wsg_status_topic', STATUS_TOPIC)
        if not isinstance(status_topic, str) or not status_topic:
            raise ValueError('parameter ~wsg_status_topic = %r is not a topic name' % (status_topic,))
        rospy.Subscriber(status_topic, Status, self._on_status, queue_size=10)
        rospy.Service('~blackout', SetBool, self._on_blackout)
        self._timers = [rospy.Timer(rospy.Duration(1.0 / PUBLISH_RATE), self._publish_state),
                        rospy.Timer(rospy.Duration(1.0 / self.world.config.fps), self._publish_frame)]

    def _on_joints(self, msg):
        with self.lock:
            for name, position in zip(msg.name, msg.position):
                if name in ur5e.JOINT_NAMES:
                    self.joints[name] = position
            if len(self.joints) == len(ur5e.JOINT_NAMES):
                self.tool_pose = self.kin.forward_base_link([self.joints[n] for n in ur5e.JOINT_NAMES])

    def _on_status(self, msg):
        with self.lock:
            self.status = (msg.width, msg.force, msg.status)

    def _on_blackout(self, req):
        with self.lock:
            self.blackout = bool(req.data)
        rospy.loginfo('GelSight blackout %s', 'on' if req.data else 'off')
        return SetBoolResponse(success=True, message='blackout %s' % ('on' if req.data else 'off'))

    def step(self):
        with self.lock:
            if self.tool_pose is None:
                return
            width, force, status = self.status if self.status is not None else (None, 0.0, '')
            was = self.world.attached
            self.world.update(rospy.get_time(), self.tool_pose, width, force, status)
            now = self.world.attached
        if now != was:
            if now:
                rospy.loginfo('object grasped %.1f mm from its centre', 1000 * self.world.truth().grasp_offset)
            else:
                rospy.loginfo('object released at (%.3f, %.3f)', *self.world.position[:2])

    def _publish_state(self, _event):
        if rospy.is_shutdown():
            return
        with self.lock:
            width = self.world.object_between_fingers(self.tool_pose) if self.tool_pose is not None else None
            position, rotation = self.world.object_pose()
        stamp = rospy.Time.now()
        try:
            self.between_pub.publish(Float32(float('nan') if width is None else width))
            self.pose_pub.publish(pose_message(position, rotation, stamp))
        except rospy.ROSException:
            pass

    def _publish_frame(self, _event):
        if rospy.is_shutdown():
            return
        with self.lock:
            if self.blackout:
                return
            image, truth = self.world.frame(rospy.get_time())
        stamp = rospy.Time.now()
        msg = image_message(image, stamp, frame_id=GEL_FRAME)
        try:
            for _ in range(frame_copies(self.fault_rng, self.drop_fraction, self.duplicate_fraction)):
                self.image_pub.publish(msg)
                self.info_pub.publish(camera_info(self.world.config, stamp))
                self.truth_pub.publish(String(json.dumps(truth.to_dict())))
        except rospy.ROSException:
            pass

    def spin(self):
        rate = rospy.Rate(self.rate)
        while not rospy.is_shutdown():
            self.step()
            try:
                rate.sleep()
            except rospy.ROSInterruptException:
                break
        for timer in self._timers:
            timer.shutdown()


def main():
    rospy.init_node('sim_world')
    try:
        kwargs, rate, mount = read_params()
        node = SimWorldNode(kwargs, rate)
    except (ParamError, ValueError) as err:
        rospy.logfatal('%s: %s', rospy.get_name(), err)
        sys.exit(1)
    if rospy.get_param('~publish_gel_tf', True):
        broadcaster = tf2_ros.StaticTransformBroadcaster()
        broadcaster.sendTransform(gel_transform(*mount))
    rospy.loginfo('sim_world: %s object, sensor %s, table at %.3f m', kwargs['obj'].shape, kwargs['sensor'],
                  kwargs['table_height'])
    node.spin()
