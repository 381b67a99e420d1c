"""ROS node `fake_kinect`: a simulated Azure Kinect (NFOV unbinned) above the table.

Publishes what the Azure_Kinect_ROS_Driver publishes for the point cloud, rendered by `tactile_sim.kinect`
(camera model, scene and noise model are documented there), so that a point-cloud consumer runs unchanged.

Published topics
- `points2` (sensor_msgs/PointCloud2), relative: organised, height 576, width 640, is_dense false,
  little-endian, fields x, y, z (float32, m, offsets 0, 4, 8; NaN where invalid) and, with `~rgb`, rgb
  (float32 holding the packed bytes 0x00RRGGBB, offset 12): point_step 16, row_step 640 * 16. With
  `~padded_rgb` the layout of the real driver's rgb_point_cloud instead (rgb at offset 16, point_step 32,
  as PCL's PointXYZRGB). Frame `~frame_id`, stamped at render time. Rendered only while subscribed.
- `/tf_static`: `~parent_frame` -> `~frame_id` from the camera mount (with `~publish_tf`).

Subscribed topics
- `/tactile_sim/truth/object_pose` (geometry_msgs/PoseStamped, frame `~parent_frame` or empty): the
  object's geometric centre while the simulated world moves it. Full 3D pose (position and orientation);
  the latest message wins until the object parameter changes.

Parameters (private unless noted; type, default, range)
- `/tactile_sim/object` (dict, the world's object): keys `shape` (str, `box`, one of box, cylinder, bar,
  or `none` for an empty table), `length` (m, 0.25), `width` (m, 0.04), `height` (m, 0.04; a cylinder has
  width = height = diameter), each in (0, 2]; `x` (m, 0.6), `y` (m, 0.0) of the footprint centre on the
  table in base_link, `yaw` (rad, 0.3); optional `z` (m, geometric centre), `orientation` ([x, y, z, w]),
  `color` ([r, g, b]). Missing keys take these defaults, other keys (mass, ...) are ignored. Polled every
  0.5 s: a change replaces the object and drops the pose from the topic.
- `~object_param` (str, `/tactile_sim/object`): where to read that dict.
- `~rate` (float, 5.0 Hz, (0, 30]).
- `~frame_id` (str, `depth_camera_link`), `~parent_frame` (str, `base_link`), `~publish_tf` (bool, true).
- Camera mount, base_link -> depth_camera_link: `~camera_x` (float, 0.6 m), `~camera_y` (float, 0.0 m),
  `~camera_z` (float, `~table_height` + 1.0 m), `~camera_roll`, `~camera_pitch`, `~camera_yaw` (float rad,
  pi, 0, -pi / 2; R = Rz(yaw) Ry(pitch) Rx(roll)), or `~camera_quaternion` ([x, y, z, w], unset; overrides
  roll/pitch/yaw). Must be above the floor and outside the table.
- Intrinsics: `~fx`, `~fy` (float, 504.0 px, > 0), `~cx` (float, 319.5), `~cy` (float, 287.5).
- `~noise` (bool, true): range noise, quantisation, flying pixels and dropouts on; false: exact geometry.
- `~seed` (int, 0; >= 0, or -1 for a fresh seed each start).
- `~noise_sigma0` (float, 0.001 m, >= 0), `~noise_sigma2` (float, 0.001 m / m^2, >= 0): sigma(r) =
  sigma0 + sigma2 r^2 along the ray; `~dropout` (float, 0.005, [0, 1]); `~flying_fraction` (float, 0.0,
  [0, 1]): of the depth-discontinuity pixels, the part kept at a mixed range instead of invalidated.
- Table: `~table_height` (float, 0.0 m), `~table_x_min` (0.2), `~table_x_max` (1.0), `~table_y_min` (-0.5),
  `~table_y_max` (0.5) (floats, m, min < max), `~floor_z` (float, -0.75 m, below the table top).
- `~rgb` (bool, true): include the rgb field; `~padded_rgb` (bool, false): the 32-byte layout.

Bad parameters: a fatal log naming the parameter, exit status 1.
"""
import math
import sys
import threading
import time

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped, TransformStamped
from sensor_msgs.msg import PointCloud2, PointField

from tactile_sim import kinect

DEFAULT_OBJECT_PARAM = '/tactile_sim/object'
POSE_TOPIC = '/tactile_sim/truth/object_pose'
OBJECT_POLL_PERIOD = 0.5   # s between reads of the object parameter


class ParamError(ValueError):
    pass


def _get(name, default, kind, check=None, rule=''):
    """Private parameter ``name`` of type ``kind`` ('float', 'int', 'bool', 'str'), checked by ``check``."""
    value = rospy.get_param('~' + name, default)
    full = rospy.resolve_name('~' + name)
    if kind == 'float':
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError('parameter %s is %r; it must be a number%s' % (full, value, rule and ' ' + rule))
        value = float(value)
        if not math.isfinite(value):
            raise ParamError('parameter %s is %r; it must be finite' % (full, value))
    elif kind == 'int':
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParamError('parameter %s is %r; it must be an integer%s' % (full, value, rule and ' ' + rule))
    elif kind == 'bool':
        if not isinstance(value, bool):
            raise ParamError('parameter %s is %r; it must be true or false' % (full, value))
    elif kind == 'str':
        if not isinstance(value, str) or not value:
            raise ParamError('parameter %s is %r; it must be a non-empty string' % (full, value))
    if check is not None and not check(value):
        raise ParamError('parameter %s is %r; it must be %s' % (full, value, rule))
    return value


def read_config():
    """All private parameters, checked. Raises ParamError naming the first bad one."""
    cfg = {}
    cfg['rate'] = _get('rate', 5.0, 'float', lambda v: 0 < v <= 30, 'in (0, 30] Hz')
    cfg['frame_id'] = _get('frame_id', 'depth_camera_link', 'str')
    cfg['parent_frame'] = _get('parent_frame', 'base_link', 'str')
    cfg['publish_tf'] = _get('publish_tf', True, 'bool')
    cfg['object_param'] = _get('object_param', DEFAULT_OBJECT_PARAM, 'str')
    cfg['noise'] = _get('noise', True, 'bool')
    cfg['seed'] = _get('seed', 0, 'int', lambda v: v >= -1, '>= 0, or -1 for a fresh seed')
    cfg['rgb'] = _get('rgb', True, 'bool')
    cfg['padded_rgb'] = _get('padded_rgb', False, 'bool')

    table = kinect.Table(height=_get('table_height', 0.0, 'float'),
                         x_min=_get('table_x_min', 0.2, 'float'), x_max=_get('table_x_max', 1.0, 'float'),
                         y_min=_get('table_y_min', -0.5, 'float'), y_max=_get('table_y_max', 0.5, 'float'),
                         floor_z=_get('floor_z', -0.75, 'float'))
    try:
        table.validate()
    except ValueError as err:
        raise ParamError('table parameters (~table_*, ~floor_z) of %s: %s' % (rospy.get_name(), err))
    cfg['table'] = table

    noise = kinect.NoiseModel(
        sigma0=_get('noise_sigma0', 0.001, 'float', lambda v: v >= 0, '>= 0 m'),
        sigma2=_get('noise_sigma2', 0.001, 'float', lambda v: v >= 0, '>= 0 m/m^2'),
        dropout=_get('dropout', 0.005, 'float', lambda v: 0 <= v <= 1, 'in [0, 1]'),
        flying_fraction=_get('flying_fraction', 0.0, 'float', lambda v: 0 <= v <= 1, 'in [0, 1]'))
    cfg['noise_model'] = noise

    translation = (_get('camera_x', 0.6, 'float'), _get('camera_y', 0.0, 'float'),
                   _get('camera_z', table.height + kinect.DEFAULT_CAMERA_HEIGHT, 'float'))
    intrinsics = dict(fx=_get('fx', 504.0, 'float', lambda v: v > 0, '> 0 px'),
                      fy=_get('fy', 504.0, 'float', lambda v: v > 0, '> 0 px'),
                      cx=_get('cx', 319.5, 'float'), cy=_get('cy', 287.5, 'float'))
    if rospy.has_param('~camera_quaternion'):
        q = rospy.get_param('~camera_quaternion')
        full = rospy.resolve_name('~camera_quaternion')
        ok = isinstance(q, (list, tuple)) and len(q) == 4 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in q)
        if not ok or math.sqrt(sum(v * v for v in q)) < 1e-6:
            raise ParamError('parameter %s is %r; it must be a non-zero quaternion [x, y, z, w]' % (full, q))
        camera = kinect.KinectCamera.from_quaternion(translation, q, **intrinsics)
    else:
        rpy = [_get(name, default, 'float') for name, default in
               zip(('camera_roll', 'camera_pitch', 'camera_yaw'), kinect.DEFAULT_CAMERA_RPY)]
        camera = kinect.KinectCamera.from_rpy(translation, *rpy, **intrinsics)
    try:
        kinect.check_scene(kinect.Scene(table, None), camera)
    except ValueError as err:
        raise ParamError('camera mount (~camera_x, ~camera_y, ~camera_z) of %s: %s' % (rospy.get_name(), err))
    cfg['camera'] = camera
    return cfg


def parse_object(values):
    """SceneObject (or None for shape 'none') from the object parameter. Raises ValueError."""
    if isinstance(values, dict) and str(values.get('shape', '')).lower() == 'none':
        return None
    return kinect.SceneObject.from_dict(values)


class CloudPacker(object):
    """Packs (H, W, 3) float32 points and (H, W, 3) uint8 colours into PointCloud2 messages."""

    def __init__(self, width, height, frame_id, rgb=True, padded=False):
        self.width, self.height, self.frame_id = width, height, frame_id
        self.rgb = rgb
        self.floats_per_point = 8 if (rgb and padded) else 4
        self.rgb_index = 4 if padded else 3
        self.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                       for i, n in enumerate('xyz')]
        if rgb:
            self.fields.append(PointField(name='rgb', offset=4 * self.rgb_index, datatype=PointField.FLOAT32,
                                          count=1))

    def pack(self, points, colors, stamp):
        n = self.width * self.height
        buf = np.zeros((n, self.floats_per_point), dtype=np.float32)
        buf[:, :3] = points.reshape(n, 3)
        if self.rgb:
            c = colors.reshape(n, 3).astype(np.uint32)
            packed = (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]
            buf[:, self.rgb_index] = packed.view(np.float32)
        msg = PointCloud2()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame_id
        msg.height, msg.width = self.height, self.width
        msg.fields = self.fields
        msg.is_bigendian = False
        msg.point_step = 4 * self.floats_per_point
        msg.row_step = msg.point_step * self.width
        msg.is_dense = False
        msg.data = buf.tobytes()
        return msg


def mount_transform(camera, parent_frame, frame_id, stamp):
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent_frame
    msg.child_frame_id = frame_id
    t = msg.transform.translation
    t.x, t.y, t.z = (float(v) for v in camera.translation)
    q = msg.transform.rotation
    q.x, q.y, q.z, q.w = (float(v) for v in camera.quaternion)
    return msg


class FakeKinect(object):
    """Threading: the pose callback runs in rospy's subscriber thread; ``_lock`` guards the object state."""

    def __init__(self, cfg, obj):
        self.cfg = cfg
        self.camera = cfg['camera']
        self.table = cfg['table']
        seed = None if cfg['seed'] < 0 else cfg['seed']
        self.rng = np.random.default_rng(seed)
        self.packer = CloudPacker(self.camera.width, self.camera.height, cfg['frame_id'], cfg['rgb'],
                                  cfg['padded_rgb'])
        self._lock = threading.Lock()
        self._obj = obj
        self._override = None
        self._raw_object = rospy.get_param(cfg['object_param'], None)
        self._next_poll = time.monotonic() + OBJECT_POLL_PERIOD
        self._log_object('object', obj)
        # Warm-up: builds the cached rays and times a render, so the first published cloud is on schedule.
        start = time.monotonic()
        kinect.render(self.scene(), self.camera, np.random.default_rng(0), self.cfg['noise'], self.cfg['noise_model'])
        rospy.loginfo('fake_kinect: %dx%d cloud in %.0f ms, publishing points2 in %s at %.1f Hz while subscribed',
                      self.camera.width, self.camera.height, (time.monotonic() - start) * 1e3, cfg['frame_id'],
                      cfg['rate'])

        self.pub = rospy.Publisher('points2', PointCloud2, queue_size=2)
        self.sub = rospy.Subscriber(POSE_TOPIC, PoseStamped, self._on_pose, queue_size=5)
        self.tf_pub = None
        if cfg['publish_tf']:
            self.tf_pub = tf2_ros.StaticTransformBroadcaster()
            self.tf_pub.sendTransform(mount_transform(self.camera, cfg['parent_frame'], cfg['frame_id'],
                                                      rospy.Time.now()))

    def _log_object(self, what, obj):
        if obj is None:
            rospy.loginfo('fake_kinect: %s: none (empty table)', what)
            return
        truth = kinect.object_truth(kinect.Scene(self.table, obj))
        rospy.loginfo('fake_kinect: %s: %s %.3f x %.3f x %.3f m, centre (%.3f, %.3f, %.3f), yaw %.3f rad', what,
                      obj.shape, obj.length, obj.width, obj.height, truth.centre[0], truth.centre[1],
                      truth.centre[2], obj.yaw)

    def _on_pose(self, msg):
        if msg.header.frame_id.lstrip('/') not in ('', self.cfg['parent_frame']):
            rospy.logwarn_throttle(5.0, 'fake_kinect: pose on %s is in frame %r; only %r is supported, ignored'
                                   % (POSE_TOPIC, msg.header.frame_id, self.cfg['parent_frame']))
            return
        p, q = msg.pose.position, msg.pose.orientation
        values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
        if not all(math.isfinite(v) for v in values) or q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2 < 1e-12:
            rospy.logwarn_throttle(5.0, 'fake_kinect: pose on %s is not finite or has a zero quaternion, ignored'
                                   % POSE_TOPIC)
            return
        with self._lock:
            self._override = ((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))

    def _poll_object(self):
        now = time.monotonic()
        if now < self._next_poll:
            return
        self._next_poll = now + OBJECT_POLL_PERIOD
        raw = rospy.get_param(self.cfg['object_param'], None)
        if raw == self._raw_object:
            return
        self._raw_object = raw
        try:
            obj = parse_object({} if raw is None else raw)
        except ValueError as err:
            rospy.logerr_throttle(5.0, 'fake_kinect: parameter %s is invalid (%s); keeping the previous object'
                                  % (self.cfg['object_param'], err))
            return
        with self._lock:
            self._obj = obj
            self._override = None
        self._log_object('new object', obj)

    def scene(self):
        with self._lock:
            obj, override = self._obj, self._override
        if obj is not None and override is not None:
            obj = obj.with_pose(*override)
        return kinect.Scene(self.table, obj)

    def step(self):
        """Renders and publishes one cloud if anyone listens. Returns the render time (s) or None."""
        self._poll_object()
        if self.pub.get_num_connections() == 0:
            return None
        stamp = rospy.Time.now()
        start = time.monotonic()
        res = kinect.render(self.scene(), self.camera, self.rng, self.cfg['noise'], self.cfg['noise_model'])
        msg = self.packer.pack(res.points, res.rgb, stamp)
        elapsed = time.monotonic() - start
        self.pub.publish(msg)
        return elapsed

    def spin(self):
        period = 1.0 / self.cfg['rate']
        rate = rospy.Rate(self.cfg['rate'])
        slow = 0
        while not rospy.is_shutdown():
            elapsed = self.step()
            # One slow cloud (start-up, a busy machine) is no news; a run of them means the rate is too high.
            slow = slow + 1 if elapsed is not None and elapsed > period else 0
            if slow >= 3:
                rospy.logwarn_throttle(10.0, 'fake_kinect: clouds take %.0f ms, longer than the period at ~rate '
                                       '%.1f Hz; lower ~rate' % (elapsed * 1e3, self.cfg['rate']))
            try:
                rate.sleep()
            except rospy.ROSTimeMovedBackwardsException:
                rate = rospy.Rate(self.cfg['rate'])
            except rospy.ROSInterruptException:
                break


def main(argv=None):
    rospy.init_node('fake_kinect', argv=argv)
    try:
        cfg = read_config()
    except ParamError as err:
        rospy.logfatal('fake_kinect: %s', err)
        return 1
    raw = rospy.get_param(cfg['object_param'], {})
    try:
        obj = parse_object(raw)
    except ValueError as err:
        rospy.logfatal('fake_kinect: parameter %s is invalid: %s', cfg['object_param'], err)
        return 1
    if obj is not None and not cfg['table'].contains(obj.x, obj.y):
        rospy.logwarn('fake_kinect: the object at (%.3f, %.3f) is not over the table', obj.x, obj.y)
    node = FakeKinect(cfg, obj)
    node.spin()
    return 0


if __name__ == '__main__':
    sys.exit(main())
