"""UR5e kinematics, trajectory validation and trajectory sampling, without ROS (numpy only).

This is the arithmetic behind the fake UR5e driver (`tactile_sim.fake_ur_node`):

- `UR5eKinematics`: forward kinematics from the standard (Denavit-Hartenberg) UR convention, as the
  robot controller and ur_description use it. `forward(q)` is the pose of `tool0` in `base` (the DH base
  frame, the one the controller reports `tool0_controller` in), `forward_base_link(q)` the same pose in
  `base_link` (REP-103: x forward, i.e. `base` turned by pi about z).
- `validate_trajectory`: the checks ros_control's joint_trajectory_controller makes on a
  FollowJointTrajectory goal, on plain Python data, returning a control_msgs error code and a message.
- `check_velocity_limits`: what the real arm protective-stops on, checked before a goal is accepted: the
  points' velocities and those implied by consecutive positions and times against the joint speed limits.
- `TrajectorySampler`: time-parameterised interpolation of a validated trajectory from the arm's state
  when the trajectory starts, with the time scaling of the UR driver's scaled controller.

Joint vectors are in controller order (`JOINT_NAMES`) unless said otherwise; `JOINT_STATES_ORDER` is the
alphabetical order in which the real driver publishes `/joint_states`.
"""
import math

import numpy as np

from tactile_regrasp_common.ur5e import (JOINT_NAMES, T_BASE_LINK_BASE, UR5E_MAX_JOINT_SPEED,  # noqa: F401
                                         dh_parameters, forward_base, link_transforms, vector6)

JOINT_STATES_ORDER = tuple(sorted(JOINT_NAMES))
"""Order of /joint_states from the real driver: elbow, shoulder_lift, shoulder_pan, wrist_1..3."""

# FollowJointTrajectoryResult error codes (control_msgs 1.5).
SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5

# Relative excess over a limit that still passes (rounding in the sender's arithmetic).
LIMIT_TOLERANCE = 1e-6


class UR5eKinematics(object):
    """Forward kinematics of a UR5e from (possibly calibrated) DH parameters.

    `overrides`: optional dict with any of the keys `d`, `a`, `alpha` (6 floats each, replacing the
    nominal values) and `theta` (6 joint offsets in rad added to q, zero by default), e.g. from a
    calibration YAML. A `hash` key (as calibration files carry) is ignored; other keys are an error.
    """

    def __init__(self, overrides=None):
        self.params = dh_parameters(overrides, 'kinematics')

    def link_transforms(self, q):
        """The six DH link transforms T_{i-1,i} for joint vector q (controller order)."""
        return link_transforms(self.params, q)

    def forward(self, q):
        """4x4 pose of tool0 in `base` (the DH base frame) for joint vector q (controller order)."""
        return forward_base(self.params, q)

    def forward_base_link(self, q):
        """4x4 pose of tool0 in `base_link` (REP-103; `base` turned by pi about z)."""
        return T_BASE_LINK_BASE.dot(self.forward(q))


def _point_parts(point):
    """(positions, velocities, time_from_start, accelerations) of a point tuple of 3 or 4 items."""
    if len(point) == 3:
        positions, velocities, tfs = point
        accelerations = ()
    elif len(point) == 4:
        positions, velocities, tfs, accelerations = point
    else:
        raise ValueError('a point is (positions, velocities, time_from_start[, accelerations])')
    velocities = () if velocities is None else velocities
    accelerations = () if accelerations is None else accelerations
    return positions, velocities, tfs, accelerations


def _finite_numbers(values):
    try:
        return all(math.isfinite(float(v)) for v in values)
    except (TypeError, ValueError):
        return False


def validate_trajectory(joint_names, points):
    """Check a FollowJointTrajectory trajectory like joint_trajectory_controller does.

    `joint_names`: the trajectory's joint names (any order). `points`: list of
    (positions, velocities, time_from_start_seconds) tuples, optionally with accelerations as a 4th item,
    in the order of `joint_names`; velocities and accelerations may be empty.

    Returns (error_code, error_string): (SUCCESSFUL, '') for a valid trajectory, INVALID_JOINTS unless the
    names are exactly the six UR joints without duplicates, INVALID_GOAL for no points, a point without
    6 finite positions, velocities or accelerations neither empty nor 6, or times that are negative or
    not strictly increasing.
    """
    names = list(joint_names or ())
    expected = set(JOINT_NAMES)
    unknown = [n for n in names if n not in expected]
    if unknown:
        return INVALID_JOINTS, 'unknown joint name(s) %s; the controller joints are %s' % (
            ', '.join(repr(n) for n in unknown), ', '.join(JOINT_NAMES))
    duplicates = sorted(set(n for n in names if names.count(n) > 1))
    if duplicates:
        return INVALID_JOINTS, 'duplicate joint name(s) %s' % ', '.join(repr(n) for n in duplicates)
    missing = [n for n in JOINT_NAMES if n not in names]
    if missing:
        return INVALID_JOINTS, 'joint_names has %d of the 6 controller joints; missing %s' % (
            len(names), ', '.join(missing))
    points = list(points or ())
    if not points:
        return INVALID_GOAL, 'the trajectory has no points'
    previous = None
    for index, point in enumerate(points):
        try:
            positions, velocities, tfs, accelerations = _point_parts(point)
            sizes = len(positions), len(velocities), len(accelerations)
        except (TypeError, ValueError) as error:
            return INVALID_GOAL, 'point %d is malformed: %s' % (index, error)
        if sizes[0] != 6:
            return INVALID_GOAL, 'point %d has %d positions, expected 6' % (index, len(positions))
        if not _finite_numbers(positions):
            return INVALID_GOAL, 'point %d has non-finite positions' % index
        for label, values in (('velocities', velocities), ('accelerations', accelerations)):
            if len(values) not in (0, 6):
                return INVALID_GOAL, 'point %d has %d %s, expected 0 or 6' % (index, len(values), label)
            if not _finite_numbers(values):
                return INVALID_GOAL, 'point %d has non-finite %s' % (index, label)
        try:
            tfs = float(tfs)
        except (TypeError, ValueError):
            return INVALID_GOAL, 'point %d has no valid time_from_start (%r)' % (index, tfs)
        if not math.isfinite(tfs) or tfs < 0.0:
            return INVALID_GOAL, 'point %d has negative or non-finite time_from_start %r' % (index, tfs)
        if previous is not None and tfs <= previous:
            return INVALID_GOAL, ('time_from_start must be strictly increasing: point %d at %.6f s is not after '
                                  'point %d at %.6f s' % (index, tfs, index - 1, previous))
        previous = tfs
    return SUCCESSFUL, ''


def reorder_points(joint_names, points):
    """Points of a validated trajectory in controller order: list of (positions, velocities or None, time).

    positions and velocities come back as numpy arrays of 6 in `JOINT_NAMES` order; accelerations are
    dropped (the sampler interpolates positions and velocities only).
    """
    index = [list(joint_names).index(name) for name in JOINT_NAMES]
    ordered = []
    for point in points:
        positions, velocities, tfs, _ = _point_parts(point)
        p = np.array([float(positions[i]) for i in index])
        v = np.array([float(velocities[i]) for i in index]) if len(velocities) else None
        ordered.append((p, v, float(tfs)))
    return ordered


def check_velocity_limits(start_positions, points, limits=UR5E_MAX_JOINT_SPEED):
    """(SUCCESSFUL, '') or (INVALID_GOAL, text naming the joint) for a trajectory that would exceed the joint
    speed limits: a point's velocity, or the velocity implied by two consecutive positions and their times
    (from ``start_positions``, the arm's joints when the goal arrives, at t = 0), above ``limits`` (rad/s, six,
    controller order) by more than LIMIT_TOLERANCE. ``points`` come from `reorder_points`."""
    limit = np.asarray(limits, dtype=float)
    allowed = limit * (1.0 + LIMIT_TOLERANCE)
    previous, previous_t = vector6(start_positions, 'start_positions'), 0.0
    for index, (positions, velocities, tfs) in enumerate(points):
        if velocities is not None:
            over = np.abs(velocities) > allowed
            if np.any(over):
                j = int(np.argmax(np.abs(velocities) / limit))
                return INVALID_GOAL, ('point %d: %s velocity %.3f rad/s exceeds its limit %.3f rad/s; the arm would '
                                      'protective-stop (slow the trajectory down)'
                                      % (index, JOINT_NAMES[j], velocities[j], limit[j]))
        if tfs > previous_t:
            implied = (np.asarray(positions) - previous) / (tfs - previous_t)
            if np.any(np.abs(implied) > allowed):
                j = int(np.argmax(np.abs(implied) / limit))
                return INVALID_GOAL, ('%s would move %.3f rad in %.3f s (%.3f rad/s) to point %d, over its limit '
                                      '%.3f rad/s; the arm would protective-stop (slow the trajectory down)'
                                      % (JOINT_NAMES[j], positions[j] - previous[j], tfs - previous_t, implied[j],
                                         index, limit[j]))
        previous, previous_t = np.asarray(positions, dtype=float), tfs
    return SUCCESSFUL, ''


class TrajectorySampler(object):
    """Positions and velocities along a validated trajectory, from the state at its start.

    `start_positions` (and optional `start_velocities`, zero by default) are the arm's state when the
    trajectory starts (t = 0); `points` come from `reorder_points` (controller order, times in seconds
    from the start). A segment is a cubic Hermite spline when both its ends have velocities (the start
    state always has), else linear. After the last point the sampler holds it with zero velocity.

    `speed_scaling` (0, 1] is the scaled controller's factor: trajectory time runs at that rate, so 0.5
    takes twice as long (`duration` is in real seconds, `nominal_duration` in trajectory time).
    """

    def __init__(self, start_positions, points, speed_scaling=1.0, start_velocities=None):
        scaling = float(speed_scaling)
        if not (0.0 < scaling <= 1.0):
            raise ValueError('speed_scaling must be in (0, 1], got %r' % speed_scaling)
        if not points:
            raise ValueError('a trajectory needs at least one point')
        self.speed_scaling = scaling
        start_p = vector6(start_positions, 'start_positions')
        start_v = np.zeros(6) if start_velocities is None else vector6(start_velocities, 'start_velocities')
        self._knots = [(0.0, start_p, start_v)]
        for positions, velocities, tfs in points:
            v = None if velocities is None else np.asarray(velocities, dtype=float)
            self._knots.append((float(tfs), np.asarray(positions, dtype=float), v))
        self.nominal_duration = self._knots[-1][0]
        self.duration = self.nominal_duration / scaling
        self.final_positions = self._knots[-1][1].copy()

    def sample(self, t):
        """(positions, velocities) at real time t seconds after the start."""
        positions, velocities = self.sample_nominal(float(t) * self.speed_scaling)
        return positions, velocities * self.speed_scaling

    def sample_nominal(self, tau):
        """(positions, velocities per unit trajectory time) at trajectory time tau."""
        knots = self._knots
        if tau <= 0.0:
            if knots[1][0] <= 0.0:  # the first point is at t = 0: the arm jumps there
                return self._hold(1)
            return knots[0][1].copy(), knots[0][2].copy()
        if tau >= self.nominal_duration:
            return self._hold(len(knots) - 1)
        for k in range(1, len(knots)):
            if tau < knots[k][0]:
                return self._segment(knots[k - 1], knots[k], tau)
        return self._hold(len(knots) - 1)

    def _hold(self, k):
        return self._knots[k][1].copy(), np.zeros(6)

    @staticmethod
    def _segment(start, end, tau):
        t0, p0, v0 = start
        t1, p1, v1 = end
        h = t1 - t0
        s = (tau - t0) / h
        if v0 is None or v1 is None:
            return p0 + s * (p1 - p0), (p1 - p0) / h
        s2, s3 = s * s, s * s * s
        positions = ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * v0
                     + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * h * v1)
        velocities = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * h * v0
                      + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * h * v1) / h
        return positions, velocities
