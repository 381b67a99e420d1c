"""UR5e forward and analytic inverse kinematics and straight-line Cartesian sampling, numpy only (no ROS).

Frames: poses are of `tool0` in `base_link` (REP-103: x forward), as in ur_description. The DH chain
starts in `base`, which is `base_link` turned by pi about z (`T_BASE_LINK_BASE`); the robot controller
reports `tool0_controller` in `base`. Joint vectors are in controller order (`JOINT_NAMES`), radians.

DH: the standard (distal) convention of Universal Robots' table, link i = Rot_z(q_i + theta_i) Trans_z(d_i)
Trans_x(a_i) Rot_x(alpha_i). Nominal UR5e: d = (0.1625, 0, 0, 0.1333, 0.0997, 0.0996),
a = (0, -0.425, -0.3922, 0, 0, 0), alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), theta = 0.

The inverse is the closed form for that structure (three parallel middle axes, spherical-ish wrist with
offsets), up to 8 solutions. A calibrated chain (small a1, a4.., alpha and theta deltas) breaks the closed
form slightly: each closed-form solution then seeds a few damped Newton steps on the exact chain, and only
solutions that reproduce the pose to `tolerance` are returned.

What can fail: `inverse` returns [] for an unreachable pose, `nearest` returns None, `cartesian_line`
raises `KinematicsError` (no solution on the way, a joint jump above `max_joint_step`). Bad input
(wrong sizes, NaN) raises ValueError.
"""
import math

import numpy as np

from regrasp_actions.geometry import rotation_angle
from tactile_regrasp_common.transforms import (matrix_to_quaternion, pose_error, quaternion_slerp,
                                               quaternion_to_matrix, rigid_inverse, rpy_to_matrix)
from tactile_regrasp_common.ur5e import (JOINT_NAMES, T_BASE_LINK_BASE, UR5E_DH, UR5E_JOINT_LIMITS,  # noqa: F401
                                         dh_matrix, dh_parameters, forward_base, vector6)

_EPS = 1e-9


class KinematicsError(ValueError):
    """No joint path for a requested motion; the message says where and why."""


class LineTooLong(ValueError):
    """A straight line that would need more samples than allowed (no line within reach is that long)."""


def wrap(angle):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(angle, dtype=float) + math.pi) % (2 * math.pi) - math.pi


def _pose(matrix, what='pose'):
    t = np.asarray(matrix, dtype=float)
    if t.shape != (4, 4) or not np.all(np.isfinite(t)):
        raise ValueError('%s must be a finite 4x4 matrix' % what)
    return t


class Ur5eKinematics(object):
    """UR5e kinematics from (possibly calibrated) DH parameters.

    ``dh``: optional dict overriding the nominal values, with any of `d`, `a`, `alpha`, `theta` (6 floats
    each; `theta` are joint offsets added to q) and/or the scalars `d1`, `a2`, `a3`, `d4`, `d5`, `d6`. A
    `hash` key (calibration files carry one) is ignored; any other key is a ValueError.
    ``joint_limits``: 6 (low, high) pairs; solutions are unwrapped into them (default: ur_description's).
    ``tolerance``: residual (m, and rad) under which an IK solution counts as exact.
    """

    def __init__(self, dh=None, joint_limits=None, tolerance=1e-9):
        self.params = dh_parameters(dh, 'dh')
        self.d, self.a, self.alpha, self.theta = (self.params[key] for key in ('d', 'a', 'alpha', 'theta'))
        limits = UR5E_JOINT_LIMITS if joint_limits is None else joint_limits
        self.joint_limits = np.array(limits, dtype=float).reshape(6, 2)
        self.tolerance = float(tolerance)
        nominal_alpha = np.array(UR5E_DH['alpha'])
        # The closed form holds exactly only for the nominal structure; otherwise solutions get refined.
        self.exact_closed_form = (np.allclose(self.alpha, nominal_alpha, atol=1e-12)
                                  and np.allclose(self.a[[0, 3, 4, 5]], 0.0, atol=1e-12)
                                  and np.allclose(self.d[[1, 2]], 0.0, atol=1e-12))

    # Forward --------------------------------------------------------------------------------------------

    def _link(self, i, q_i):
        return dh_matrix(q_i + self.theta[i], self.d[i], self.a[i], self.alpha[i])

    def forward_base(self, q):
        """4x4 pose of tool0 in `base` (the DH base frame)."""
        return forward_base(self.params, q)

    def forward(self, q):
        """4x4 pose of tool0 in `base_link` for joint vector q (controller order, rad)."""
        return T_BASE_LINK_BASE.dot(self.forward_base(q))

    def jacobian(self, q):
        """6x6 geometric Jacobian in base_link (linear velocity of tool0's origin; angular velocity)."""
        q = vector6(q, 'q')
        t = T_BASE_LINK_BASE.copy()
        origins, axes = [], []
        for i in range(6):
            origins.append(t[:3, 3].copy())
            axes.append(t[:3, 2].copy())
            t = t.dot(self._link(i, q[i]))
        end = t[:3, 3]
        jac = np.zeros((6, 6))
        for i in range(6):
            jac[:3, i] = np.cross(axes[i], end - origins[i])
            jac[3:, i] = axes[i]
        return jac

    # Inverse --------------------------------------------------------------------------------------------

    def _closed_form(self, t06, wrist3_ref):
        """Closed-form DH angles (theta incl. offsets) in `base`, nominal structure; list of 6-arrays."""
        d1, d4, d5, d6 = self.d[0], self.d[3], self.d[4], self.d[5]
        a2, a3 = self.a[1], self.a[2]
        r, p = t06[:3, :3], t06[:3, 3]
        p05 = p - d6 * r[:, 2]
        rho = math.hypot(p05[0], p05[1])
        if rho < abs(d4) - _EPS or rho < _EPS:
            return []
        phi = math.atan2(p05[1], p05[0])
        shoulder = math.asin(max(-1.0, min(1.0, d4 / rho)))
        solutions = []
        for theta1 in (phi + shoulder, phi + math.pi - shoulder):
            s1, c1 = math.sin(theta1), math.cos(theta1)
            c5 = (p[0] * s1 - p[1] * c1 - d4) / d6
            if abs(c5) > 1.0 + 1e-9:
                continue
            base5 = math.acos(max(-1.0, min(1.0, c5)))
            for theta5 in (base5, -base5):
                s5 = math.sin(theta5)
                x_z1 = r[0, 0] * s1 - r[1, 0] * c1
                y_z1 = r[0, 1] * s1 - r[1, 1] * c1
                if abs(s5) < 1e-10 or math.hypot(x_z1, y_z1) < 1e-10:
                    # Wrist singularity: only theta4 + theta6 is determined; keep wrist 3 where it is.
                    theta6 = wrist3_ref
                else:
                    theta6 = math.atan2(-y_z1 / s5, x_z1 / s5)
                t01 = dh_matrix(theta1, d1, 0.0, math.pi / 2)
                t45 = dh_matrix(theta5, d5, 0.0, -math.pi / 2)
                t56 = dh_matrix(theta6, d6, 0.0, 0.0)
                t14 = rigid_inverse(t01).dot(t06).dot(rigid_inverse(t45.dot(t56)))
                x, y = t14[0, 3], t14[1, 3]
                c3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
                if abs(c3) > 1.0 + 1e-9:
                    continue
                base3 = math.acos(max(-1.0, min(1.0, c3)))
                for theta3 in (base3, -base3):
                    theta2 = math.atan2(y, x) - math.atan2(a3 * math.sin(theta3), a2 + a3 * math.cos(theta3))
                    theta4 = math.atan2(t14[1, 0], t14[0, 0]) - theta2 - theta3
                    solutions.append(np.array([theta1, theta2, theta3, theta4, theta5, theta6]))
        return solutions

    def _refine(self, q, target, iterations=30):
        """Damped Newton steps on the exact chain; (q, residual norm)."""
        residual = np.linalg.norm(pose_error(self.forward(q), target))
        for _ in range(iterations):
            if residual < self.tolerance:
                break
            error = pose_error(self.forward(q), target)
            jac = self.jacobian(q)
            damping = 1e-6
            step = jac.T.dot(np.linalg.solve(jac.dot(jac.T) + damping * np.eye(6), error))
            q = q + step
            residual = np.linalg.norm(pose_error(self.forward(q), target))
        return q, residual

    def inverse(self, pose, q_ref=None):
        """All joint solutions (up to 8, each wrapped to [-pi, pi)) for a tool0 pose in base_link.

        With ``q_ref``, each joint is instead the 2 pi-equivalent nearest q_ref within the joint limits, and
        at a wrist singularity (wrist 2 at 0 or pi, where only wrist 1 + wrist 3 is fixed) wrist 3 keeps
        q_ref's value. Unreachable poses give []. Solutions that coincide (at the boundaries of the
        workspace, singular configurations) are returned once.
        """
        target = _pose(pose)
        ref = None if q_ref is None else vector6(q_ref, 'q_ref')
        wrist3 = 0.0 if ref is None else ref[5] + self.theta[5]
        t06 = rigid_inverse(T_BASE_LINK_BASE).dot(target)
        found = []
        for theta in self._closed_form(t06, wrist3):
            q = wrap(theta - self.theta)
            residual = np.linalg.norm(pose_error(self.forward(q), target))
            if residual > self.tolerance:
                q, residual = self._refine(q, target)
                q = wrap(q)
            if residual > max(self.tolerance, 1e-7) * 10:
                continue
            q = self.unwrap(q, ref) if ref is not None else q
            if q is None:
                continue
            if all(np.max(np.abs(wrap(q - other))) > 1e-7 for other in found):
                found.append(q)
        return found

    def unwrap(self, q, q_ref):
        """q with every joint moved by multiples of 2 pi to the value nearest q_ref inside the joint limits.

        None when some joint has no equivalent inside its limits.
        """
        q = vector6(q, 'q')
        ref = vector6(q_ref, 'q_ref')
        out = np.empty(6)
        for i in range(6):
            low, high = self.joint_limits[i]
            best = None
            base = ref[i] + wrap(q[i] - ref[i])
            for k in (0, -1, 1, -2, 2):
                candidate = base + 2 * math.pi * k
                if low - 1e-12 <= candidate <= high + 1e-12:
                    if best is None or abs(candidate - ref[i]) < abs(best - ref[i]):
                        best = candidate
            if best is None:
                return None
            out[i] = best
        return out

    def nearest(self, pose, q_ref, weights=None):
        """The IK solution nearest q_ref (weighted Euclidean joint distance after unwrapping), or None."""
        ref = vector6(q_ref, 'q_ref')
        w = np.ones(6) if weights is None else vector6(weights, 'weights')
        solutions = self.inverse(pose, q_ref=ref)
        if not solutions:
            return None
        return min(solutions, key=lambda q: float(np.sum(w * (q - ref) ** 2)))

    # Straight lines -------------------------------------------------------------------------------------

    def cartesian_line(self, q_start, pose_goal, step=0.005, max_joint_step=0.1, rotation_step=math.radians(2.0),
                       max_samples=2000):
        """Joint vectors along the straight Cartesian line from forward(q_start) to ``pose_goal`` (base_link).

        The position is interpolated linearly and the orientation by slerp, in n equal fractions where n
        keeps each sample within ``step`` m and ``rotation_step`` rad of the last. Each sample is the IK
        solution nearest the previous one. Returns [q_start, ..., q_goal] (n + 1 arrays). Raises
        KinematicsError when a sample has no solution or a joint would move more than ``max_joint_step``
        rad between two samples (a singularity or a configuration change on the way). Raises ValueError when
        the line needs more than ``max_samples`` samples (LineTooLong: longer than any line within reach).
        """
        q0 = vector6(q_start, 'q_start')
        goal = _pose(pose_goal, 'pose_goal')
        if not (step > 0 and max_joint_step > 0 and rotation_step > 0):
            raise ValueError('step, max_joint_step and rotation_step must be > 0')
        start = self.forward(q0)
        distance = float(np.linalg.norm(goal[:3, 3] - start[:3, 3]))
        angle = rotation_angle(start, goal)
        n = max(1, int(math.ceil(distance / step - 1e-9)), int(math.ceil(angle / rotation_step - 1e-9)))
        if n > max_samples:
            raise LineTooLong('a line of %.3f m and %.1f deg needs %d samples (limit %d): longer than any line '
                              'within reach' % (distance, math.degrees(angle), n, max_samples))
        qa, qb = matrix_to_quaternion(start), matrix_to_quaternion(goal)
        path = [q0]
        previous = q0
        for i in range(1, n + 1):
            f = float(i) / n
            t = np.eye(4)
            t[:3, :3] = quaternion_to_matrix(quaternion_slerp(qa, qb, f))
            t[:3, 3] = start[:3, 3] + f * (goal[:3, 3] - start[:3, 3])
            if i == n:
                t = goal
            q = self.nearest(t, previous)
            if q is None:
                raise KinematicsError('no IK solution at sample %d of %d of the line to (%.4f, %.4f, %.4f): '
                                      'out of reach or outside the joint limits'
                                      % (i, n, goal[0, 3], goal[1, 3], goal[2, 3]))
            jump = float(np.max(np.abs(q - previous)))
            if jump > max_joint_step:
                joint = int(np.argmax(np.abs(q - previous)))
                raise KinematicsError('%s would jump %.3f rad (limit %.3f) at sample %d of %d of the line: a '
                                      'singularity or configuration change on the way'
                                      % (JOINT_NAMES[joint], jump, max_joint_step, i, n))
            path.append(q)
            previous = q
        return path


URDF_JOINTS = ('shoulder', 'upper_arm', 'forearm', 'wrist_1', 'wrist_2', 'wrist_3')


def dh_from_joint_origins(kinematics, tolerance=1e-6):
    """DH dict (d, a, alpha, theta) from ur_description's `default_kinematics.yaml` / ur_calibration format.

    ``kinematics``: the dict under the file's `kinematics:` key, with `shoulder`, `upper_arm`, `forearm`,
    `wrist_1`, `wrist_2`, `wrist_3`, each {x, y, z, roll, pitch, yaw} (the joint origin in the previous link,
    URDF rpy), and an ignored `hash`. ur_description builds joint i's origin as
    Trans_x(a_{i-1}) Rot_x(alpha_{i-1}) Trans_z(d_i) Rot_z(theta_i), so the chain is the DH chain regrouped;
    this inverts that. Raises ValueError when a key is missing or an origin does not have that form (within
    ``tolerance``), or the shoulder origin has an x offset or x rotation (no a_0 / alpha_0 in this chain).
    """
    d, a, alpha, theta = [0.0] * 6, [0.0] * 6, [0.0] * 6, [0.0] * 6
    for i, name in enumerate(URDF_JOINTS):
        joint = kinematics.get(name) if isinstance(kinematics, dict) else None
        if not isinstance(joint, dict):
            raise ValueError('kinematics has no joint %r (expected %s)' % (name, ', '.join(URDF_JOINTS)))
        try:
            x, y, z, roll, pitch, yaw = [float(joint[k]) for k in ('x', 'y', 'z', 'roll', 'pitch', 'yaw')]
        except (KeyError, TypeError, ValueError):
            raise ValueError('kinematics/%s needs numbers x, y, z, roll, pitch, yaw, got %r' % (name, joint))
        r = rpy_to_matrix(roll, pitch, yaw)
        al = math.atan2(-r[1, 2], r[2, 2])
        th = math.atan2(-r[0, 1], r[0, 0])
        dd = -math.sin(al) * y + math.cos(al) * z
        rebuilt = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(al), -math.sin(al)],
                            [0.0, math.sin(al), math.cos(al)]]).dot(
            np.array([[math.cos(th), -math.sin(th), 0.0], [math.sin(th), math.cos(th), 0.0], [0.0, 0.0, 1.0]]))
        t_rebuilt = np.array([x, -math.sin(al) * dd, math.cos(al) * dd])
        if (np.max(np.abs(rebuilt - r)) > tolerance
                or np.max(np.abs(t_rebuilt - np.array([x, y, z]))) > tolerance):
            raise ValueError('kinematics/%s is not of the form Trans_x(a) Rot_x(alpha) Trans_z(d) Rot_z(theta): the '
                             'analytic IK cannot use it' % name)
        if i == 0:
            if abs(x) > tolerance or abs(al) > tolerance:
                raise ValueError('kinematics/shoulder has an x offset or x rotation; not supported by this chain')
        else:
            a[i - 1], alpha[i - 1] = x, al
        d[i], theta[i] = dd, th
    return {'d': d, 'a': a, 'alpha': alpha, 'theta': theta}
