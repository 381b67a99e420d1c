"""The UR5e's nominal model, numpy only (no ROS): one copy for the arm adapter (regrasp_actions) and the
simulated arm (tactile_sim).

DH: the standard (distal) convention of Universal Robots' DH table, link i = Rot_z(q_i + theta_i)
Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i); the chain gives `tool0` in `base`, the frame the controller
reports `tool0_controller` in. `base_link` (REP-103, x forward, as ur_description) is `base` turned by pi
about z. Joint vectors are in controller order (`JOINT_NAMES`), radians.
"""
import math

import numpy as np

JOINT_NAMES = (
    'shoulder_pan_joint',
    'shoulder_lift_joint',
    'elbow_joint',
    'wrist_1_joint',
    'wrist_2_joint',
    'wrist_3_joint',
)

# Universal Robots' DH table for the UR5e (= ur_description's config/ur5e/default_kinematics.yaml).
UR5E_DH = {
    'd': (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996),
    'a': (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0),
    'alpha': (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0),
    'theta': (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
}
DH_KEYS = ('d', 'a', 'alpha', 'theta')
# The scalar names of a calibration file (ur_calibration) for single entries of the table.
DH_SCALAR_KEYS = {'d1': ('d', 0), 'd4': ('d', 3), 'd5': ('d', 4), 'd6': ('d', 5), 'a2': ('a', 1), 'a3': ('a', 2)}

# ur_description's config/ur5e/joint_limits.yaml: +-2 pi everywhere except the elbow (+-pi); 180 deg/s each.
UR5E_JOINT_LIMITS = ((-2 * math.pi, 2 * math.pi),) * 2 + ((-math.pi, math.pi),) + ((-2 * math.pi, 2 * math.pi),) * 3
UR5E_MAX_JOINT_SPEED = (math.pi,) * 6

# base_link -> base: a half turn about z (ur_description's `base_link-base_fixed_joint`).
T_BASE_LINK_BASE = np.array([
    [-1.0, 0.0, 0.0, 0.0],
    [0.0, -1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
])


def vector6(values, what):
    """``values`` as 6 finite floats, or ValueError naming ``what``."""
    try:
        out = np.array([float(v) for v in values], dtype=float)
    except (TypeError, ValueError):
        raise ValueError('%s must be a list of 6 numbers, got %r' % (what, values))
    if out.shape != (6,):
        raise ValueError('%s must have 6 entries, got %d' % (what, out.size))
    if not np.all(np.isfinite(out)):
        raise ValueError('%s must be finite, got %s' % (what, out.tolist()))
    return out


def joint_vector(value, name, low, high):
    """``value`` (a parameter's) as 6 floats, one per joint in controller order, each in (low, high]; ValueError
    naming ``name`` and the joint otherwise (a bool is no number)."""
    if not isinstance(value, (list, tuple)) or len(value) != len(JOINT_NAMES):
        raise ValueError('%s is %r; it must be a list of %d numbers (%s)'
                         % (name, value, len(JOINT_NAMES), ', '.join(JOINT_NAMES)))
    out = []
    for joint, v in zip(JOINT_NAMES, value):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(float(v)) and low < v <= high):
            raise ValueError('%s: the value for %s is %r; it must be a number in (%g, %g]'
                             % (name, joint, v, low, high))
        out.append(float(v))
    return out


def dh_parameters(overrides=None, what='dh'):
    """The DH table as a dict of four 6-arrays, the nominal one with ``overrides`` applied.

    ``overrides``: a dict with any of `d`, `a`, `alpha`, `theta` (6 floats each; `theta` are joint offsets added
    to q) and/or the scalars `d1`, `a2`, `a3`, `d4`, `d5`, `d6`. A `hash` key (calibration files carry one) is
    ignored; any other key, or a non-finite value, is a ValueError naming ``what``.
    """
    params = {key: np.array(UR5E_DH[key], dtype=float) for key in DH_KEYS}
    if not overrides:
        return params
    if not isinstance(overrides, dict):
        raise ValueError('%s must be a dict of d/a/alpha/theta lists, got %r' % (what, overrides))
    for key, values in overrides.items():
        if key == 'hash':
            continue
        if key in DH_KEYS:
            params[key] = vector6(values, '%s %s' % (what, key))
        elif key in DH_SCALAR_KEYS:
            name, index = DH_SCALAR_KEYS[key]
            value = float(values)
            if not math.isfinite(value):
                raise ValueError('%s %s must be finite, got %r' % (what, key, values))
            params[name][index] = value
        else:
            raise ValueError('unknown %s key %r (expected %s or %s)'
                             % (what, key, ', '.join(DH_KEYS), ', '.join(sorted(DH_SCALAR_KEYS))))
    return params


def dh_matrix(theta, d, a, alpha):
    """Standard DH link transform Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array([
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def link_transforms(params, q):
    """The six DH link transforms T_{i-1,i} of ``params`` (`dh_parameters`) for joint vector q."""
    q = vector6(q, 'q')
    return [dh_matrix(q[i] + params['theta'][i], params['d'][i], params['a'][i], params['alpha'][i])
            for i in range(6)]


def forward_base(params, q):
    """4x4 pose of tool0 in `base` for joint vector q."""
    t = np.eye(4)
    for link in link_transforms(params, q):
        t = t.dot(link)
    return t
