"""Grasp geometry for the regrasp server, numpy only (no ROS).

Conventions
- Quaternions are (x, y, z, w), as geometry_msgs/Quaternion; poses are 4x4 homogeneous matrices in
  `base_link` unless said otherwise; lengths in metres, angles in radians.
- The object's centre pose (tactile_regrasp_msgs/ObjectDimensions.pose) has x along the principal axis and z up
  (the table normal). An offset ``s`` is measured along that x axis from the geometric centre.
- The gripper's TCP is the point between the fingertips, ``tcp_offset`` metres along tool0's z axis.
  Grasps are top-down: tool0's z axis points down (-``up``) and the fingers close along tool0's y axis
  (``closing_axis='y'``, or 'x' for a gripper mounted a quarter turn round), across the principal axis.

What can fail: functions raise ValueError on non-finite input, a zero-length quaternion, an object axis
parallel to ``up``, or (`direction_sign`) a sensor that does not face across the object's axis.
"""
import math

import numpy as np

from tactile_regrasp_common.transforms import finite, quaternion_to_matrix

UP = (0.0, 0.0, 1.0)
GRAVITY_DIRECTION = (0.0, 0.0, -1.0)


def _unit(vector, what):
    v = finite(vector, what)
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise ValueError('%s has zero length' % what)
    return v / norm


def rotation_angle(r0, r1):
    """Angle (rad, 0..pi) of the relative rotation between two rotation matrices."""
    r = np.asarray(r0, dtype=float)[:3, :3].T.dot(np.asarray(r1, dtype=float)[:3, :3])
    return math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))


def horizontal_axis(object_rotation, up=UP):
    """The object's principal axis (its x column) projected onto the plane perpendicular to ``up``, unit length."""
    u = _unit(up, 'up')
    axis = np.asarray(object_rotation, dtype=float)[:3, 0]
    flat = axis - np.dot(axis, u) * u
    if np.linalg.norm(flat) < 1e-6:
        raise ValueError('the object axis %s is parallel to up %s: no top-down grasp across it' % (axis, u))
    return flat / np.linalg.norm(flat)


def grasp_pose(center_position, center_quaternion, offset, tcp_offset=0.2, tcp_height=0.0,
               current_rotation=None, up=UP, closing_axis='y'):
    """tool0 pose (4x4 in the object pose's frame) for a top-down grasp at ``offset`` along the principal axis.

    The TCP (the point between the fingertips, ``tcp_offset`` m along tool0's z from tool0, e.g. 0.2 m for a
    WSG50 with its fingers) goes to ``center + offset * x_object + tcp_height * up``: ``tcp_height`` is the
    height of the TCP above the object's centre (the centre lies at half the object's height, so 0 grasps at
    mid-height and a negative value grasps lower). tool0's z axis points along -``up``; the closing axis
    (tool0 y, or x) lies across the principal axis. Of the two such yaws (half a turn apart) the one nearest
    ``current_rotation`` (3x3 or 4x4 of the present tool0 pose) is chosen, so that wrist 3 does not wind up;
    without it, the closing axis is up x axis (for closing along y, tool0's x axis is then -axis).
    """
    if closing_axis not in ('x', 'y'):
        raise ValueError("closing_axis is %r; it must be 'x' or 'y'" % (closing_axis,))
    u = _unit(up, 'up')
    centre = finite(center_position, 'center_position', 3)
    rotation = quaternion_to_matrix(center_quaternion)
    s = float(finite(offset, 'offset'))
    axis = horizontal_axis(rotation, u)
    z = -u
    across = np.cross(u, axis)
    candidates = []
    for sign in (1.0, -1.0):
        close = sign * across
        r = np.empty((3, 3))
        if closing_axis == 'y':
            r[:, 1] = close
            r[:, 0] = np.cross(close, z)
        else:
            r[:, 0] = close
            r[:, 1] = np.cross(z, close)
        r[:, 2] = z
        candidates.append(r)
    if current_rotation is not None:
        current = finite(current_rotation, 'current_rotation')[:3, :3]
        best = max(candidates, key=lambda c: float(np.trace(c.T.dot(current))))
    else:
        best = candidates[0]
    tcp = centre + s * rotation[:, 0] + float(tcp_height) * u
    pose = np.eye(4)
    pose[:3, :3] = best
    pose[:3, 3] = tcp - float(tcp_offset) * z
    return pose


def approach_pose(pose, distance, up=UP):
    """The same pose raised by ``distance`` m along ``up`` (the pre-grasp / retreat pose)."""
    out = finite(pose, 'pose').copy()
    out[:3, 3] += float(distance) * _unit(up, 'up')
    return out


def tcp_position(tool_pose, tcp_offset=0.2):
    """Position of the TCP (between the fingertips) for a 4x4 tool0 pose."""
    t = finite(tool_pose, 'tool_pose')
    return t[:3, 3] + float(tcp_offset) * t[:3, 2]


def grasp_offset_of(tool_pose, center_position, center_quaternion, tcp_offset=0.2):
    """Offset (m) along the principal axis of the TCP of ``tool_pose`` from the object's geometric centre."""
    rotation = quaternion_to_matrix(center_quaternion)
    d = tcp_position(tool_pose, tcp_offset) - finite(center_position, 'center_position', 3)
    return float(np.dot(d, rotation[:, 0]))


def direction_sign(axis, sensor_z, gravity=GRAVITY_DIRECTION, min_alignment=0.3):
    """+1 or -1: the factor that turns the detector's signed angle into "centre of gravity on the +axis side".

    ``axis``: the object's principal axis, ``sensor_z``: the z axis of `gelsight_optical_frame`, and
    ``gravity``: the direction of gravity, all in one frame (base_link, from tf). The policy's signed angle
    is ``direction_sign(...) * sensor_angle``.

    Assumption about the detector (override it with a server parameter where it does not hold): the angle
    is the rotation of the object (its imprint, the markers) about +z of the optical frame, right-handed,
    where z points from the camera out of the gel towards the object (so a positive angle looks clockwise in
    the image, x right, y down; counter-clockwise seen from the object looking back at the gel).

    Derivation: held at the grasp point with its centre of gravity at r = d * axis (d > 0: on the +axis
    side), the object feels the torque r x (m g gravity) = m g d (axis x gravity): it turns about
    w = axis x gravity, its heavier side going down. The sensor sees the component of that rotation about its
    own z axis, so the angle it reports has the sign of (axis x gravity) . sensor_z when d > 0, and the
    opposite sign when d < 0. Example: axis +x, gravity -z, so axis x gravity = +y; a sensor looking along +y
    (the finger on the -y side) reports positive angles for a centre of gravity on the +x side: sign +1.

    Raises ValueError when the sensor's z axis is within acos(min_alignment) of being perpendicular to
    axis x gravity (the sensor does not face across the axis: the sign would be a guess).
    """
    w = np.cross(_unit(axis, 'axis'), _unit(gravity, 'gravity'))
    if np.linalg.norm(w) < 1e-6:
        raise ValueError('the object axis is parallel to gravity: no turning direction')
    w /= np.linalg.norm(w)
    alignment = float(np.dot(w, _unit(sensor_z, 'sensor_z')))
    if abs(alignment) < min_alignment:
        raise ValueError('the sensor z axis is %.0f deg away from the turning axis (axis x gravity): it does not '
                         'face across the object; set the direction sign by parameter'
                         % math.degrees(math.acos(min(1.0, abs(alignment)))))
    return 1 if alignment > 0 else -1
