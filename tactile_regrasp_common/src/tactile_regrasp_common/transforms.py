"""Rotations and poses, numpy only (no ROS).

Conventions: quaternions are (x, y, z, w), as geometry_msgs/Quaternion; roll-pitch-yaw is R = Rz(yaw) Ry(pitch)
Rx(roll) about fixed axes, as URDF and tf; poses are 4x4 homogeneous matrices. Functions raise ValueError on
non-finite input and on a quaternion of (near) zero length; a quaternion is normalised before use.
"""
import math

import numpy as np


def finite(values, what, size=None):
    """``values`` as a float array (of ``size`` entries when given); ValueError naming ``what`` otherwise."""
    out = np.asarray(values, dtype=float)
    if size is not None and out.shape != (size,):
        raise ValueError('%s must have %d entries, got shape %s' % (what, size, out.shape))
    if not np.all(np.isfinite(out)):
        raise ValueError('%s must be finite, got %s' % (what, out.tolist()))
    return out


def unit_quaternion(quaternion, what='quaternion'):
    """The quaternion (x, y, z, w) scaled to unit length; ValueError for a non-finite or zero one."""
    q = finite(quaternion, what, 4)
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        raise ValueError('%s %s has no direction (norm %g)' % (what, q.tolist(), norm))
    return q / norm


def quaternion_to_matrix(quaternion):
    """3x3 rotation matrix of a quaternion (x, y, z, w)."""
    x, y, z, w = unit_quaternion(quaternion)
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


def matrix_to_quaternion(matrix):
    """Unit quaternion (x, y, z, w), w >= 0, of the rotation part of a 3x3 or 4x4 matrix (Shepperd's method)."""
    r = finite(matrix, 'matrix')[:3, :3]
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax([r[0, 0], r[1, 1], r[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 1e-300))
        q = [0.0, 0.0, 0.0, (r[k, j] - r[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0.0 else q


def rpy_to_matrix(roll, pitch, yaw):
    """3x3 rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll, pitch, yaw = finite((roll, pitch, yaw), 'roll, pitch, yaw', 3)
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def rpy_to_quaternion(roll, pitch, yaw):
    """(x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll, pitch, yaw = finite((roll, pitch, yaw), 'roll, pitch, yaw', 3)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy,
                     cr * cp * cy + sr * sp * sy])


def yaw_of(quaternion):
    """Yaw (rad, -pi..pi) of a quaternion (x, y, z, w): the heading of its x axis about z."""
    x, y, z, w = unit_quaternion(quaternion)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def pose_matrix(position, quaternion):
    """4x4 pose from a position (3) and a quaternion (x, y, z, w)."""
    t = np.eye(4)
    t[:3, :3] = quaternion_to_matrix(quaternion)
    t[:3, 3] = finite(position, 'position', 3)
    return t


def matrix_to_pose(matrix):
    """(position (3,), quaternion (x, y, z, w)) of a 4x4 pose."""
    m = finite(matrix, 'matrix')
    return m[:3, 3].copy(), matrix_to_quaternion(m)


def quaternion_slerp(q0, q1, fraction):
    """Spherical linear interpolation between quaternions (x, y, z, w), along the shorter arc."""
    a = unit_quaternion(q0, 'q0')
    b = unit_quaternion(q1, 'q1')
    dot = float(np.dot(a, b))
    if dot < 0.0:
        b, dot = -b, -dot
    if dot > 1.0 - 1e-12:
        q = a + fraction * (b - a)
        return q / np.linalg.norm(q)
    angle = math.acos(min(1.0, dot))
    sin = math.sin(angle)
    q = (math.sin((1.0 - fraction) * angle) * a + math.sin(fraction * angle) * b) / sin
    return q / np.linalg.norm(q)


def rigid_inverse(t):
    """Inverse of a 4x4 rigid transform (rotation transposed, translation turned back)."""
    t = np.asarray(t, dtype=float)
    inv = np.eye(4)
    inv[:3, :3] = t[:3, :3].T
    inv[:3, 3] = -t[:3, :3].T.dot(t[:3, 3])
    return inv


def pose_error(t_actual, t_target):
    """6-vector (position error, rotation error as a rotation vector), both in the base frame, target - actual."""
    dp = t_target[:3, 3] - t_actual[:3, 3]
    r = t_target[:3, :3].dot(t_actual[:3, :3].T)
    angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        w = 0.5 * v
    elif angle > math.pi - 1e-6:
        # Near a half turn: the axis from the symmetric part.
        m = (r + np.eye(3)) / 2.0
        axis = m[:, int(np.argmax(np.diag(m)))]
        axis = axis / np.linalg.norm(axis)
        w = angle * axis
    else:
        w = angle / (2.0 * math.sin(angle)) * v
    return np.concatenate([dp, w])
