"""Time parameterisation of joint paths for FollowJointTrajectory goals, numpy only (no ROS).

A straight Cartesian line comes from `Ur5eKinematics.cartesian_line` as joint vectors at equal fractions
of the line. `line_timing` gives them the times of a rest-to-rest trapezoidal speed profile along the line
(the TCP accelerates at ``acceleration`` up to ``speed``, cruises, decelerates), and joint velocities by
differences (zero at both ends), so the controller's cubic splines follow the line without jerks.

`limit_timing` then keeps every trajectory within the arm's limits (`JointLimits`: per-joint speed and
acceleration, a TCP speed, joint positions, a longest motion): a trajectory within them is returned unchanged;
one that is not is slowed where it exceeds them (the path stays, its times stretch) and verified again; one
that cannot be made safe (a joint outside its position limits, or a motion that would last longer than
``max_duration`` within the limits, e.g. a line near a singularity) raises `LimitError` naming the joint and
the limit. Accelerations are checked as the controller sees them: joint_trajectory_controller (and the fake
UR driver) join points that have positions and velocities by cubic Hermite splines, whose acceleration is
linear on each segment, so its peak is at an end and exact; the peak speed of each cubic is exact too. The TCP
speed is the chord speed between samples (finite differences of the forward kinematics, 2 mm apart).

What can fail: ValueError for a non-positive speed or acceleration, a path of fewer than 2 points or a
negative length; `LimitError` (a ValueError) for a trajectory that cannot be made to respect the limits.
"""
import math

import numpy as np

from tactile_regrasp_common.ur5e import JOINT_NAMES, UR5E_JOINT_LIMITS, UR5E_MAX_JOINT_SPEED

# The UR5e's published limits. Joint speeds: 180 deg/s = pi rad/s for all six joints, ur_description's
# config/ur5e/joint_limits.yaml (ros-industrial/universal_robot and Universal_Robots_ROS_Description, from the
# UR5e user manual 5.8), with positions +-2 pi (the elbow +-pi, UR5E_JOINT_LIMITS). Joint accelerations are not
# published by Universal Robots; Universal_Robots_ROS2_Description's config/ur5e/joint_limits.yaml sets
# 180 deg/s^2 = pi rad/s^2 for every joint (for MoveIt's time parameterisation): that value. TCP speed: the
# UR5e datasheet's typical TCP speed, 1 m/s (lower it to the robot's safety configuration if that is lower).
UR5E_MAX_JOINT_ACCELERATION = (math.pi,) * 6
UR5E_MAX_TCP_SPEED = 1.0
# Checks allow this relative excess (rounding); the slow-down plans with margins well inside the limits.
TOLERANCE = 1e-9


def trapezoid_duration(length, speed, acceleration):
    """Seconds to cover ``length`` (>= 0) from rest to rest, peak ``speed``, ``acceleration``."""
    if length * acceleration >= speed * speed:
        return length / speed + speed / acceleration
    return 2.0 * math.sqrt(length / acceleration)


def trapezoid_time(distance, length, speed, acceleration):
    """Time at which the trapezoidal profile over ``length`` has covered ``distance`` (0..length)."""
    distance = min(max(distance, 0.0), length)
    if length * acceleration >= speed * speed:
        t_acc = speed / acceleration
        x_acc = 0.5 * speed * t_acc
        total = length / speed + t_acc
        if distance <= x_acc:
            return math.sqrt(2.0 * distance / acceleration)
        if distance <= length - x_acc:
            return t_acc + (distance - x_acc) / speed
        return total - math.sqrt(2.0 * max(0.0, length - distance) / acceleration)
    half = length / 2.0
    t_half = math.sqrt(length / acceleration)
    if distance <= half:
        return math.sqrt(2.0 * distance / acceleration)
    return 2.0 * t_half - math.sqrt(2.0 * max(0.0, length - distance) / acceleration)


def line_timing(path, length, speed, acceleration, min_duration=0.05):
    """(times, velocities) for joint vectors ``path`` at equal fractions of a line of ``length`` m.

    ``times[0]`` is 0 (the start, the arm's current joints); later times strictly increase. The whole motion
    lasts at least ``min_duration`` s (a very short or zero-length line still gets a valid, increasing time
    axis). ``velocities`` are central differences, zero at the start and the end.
    """
    q = np.asarray(path, dtype=float)
    if q.ndim != 2 or q.shape[0] < 2:
        raise ValueError('a path needs at least 2 joint vectors, got shape %s' % (q.shape,))
    if not (speed > 0 and acceleration > 0):
        raise ValueError('speed (%r) and acceleration (%r) must be > 0' % (speed, acceleration))
    if not length >= 0:
        raise ValueError('line length %r must be >= 0' % (length,))
    n = q.shape[0] - 1
    duration = trapezoid_duration(length, speed, acceleration) if length > 0 else 0.0
    if duration < min_duration:
        # Too short for the profile: spread the samples evenly over the minimum duration.
        times = np.linspace(0.0, min_duration, n + 1)
    else:
        times = np.array([trapezoid_time(length * i / n, length, speed, acceleration) for i in range(n + 1)])
        # Guard against equal times from rounding at the very ends.
        for i in range(1, n + 1):
            if times[i] <= times[i - 1]:
                times[i] = times[i - 1] + 1e-4
    return times, velocities_from_times(q, times)


def joint_timing(q_start, q_goal, joint_speed, joint_acceleration, samples=20):
    """(path, times, velocities) of a rest-to-rest joint-space move, the slowest joint at ``joint_speed``."""
    a = np.asarray(q_start, dtype=float)
    b = np.asarray(q_goal, dtype=float)
    span = float(np.max(np.abs(b - a)))
    path = [a + (b - a) * i / samples for i in range(samples + 1)]
    times, velocities = line_timing(path, span, joint_speed, joint_acceleration)
    return path, times, velocities


class LimitError(ValueError):
    """A trajectory that cannot be made to respect the arm's limits; the message names the joint and limit."""


class JointLimits(object):
    """The arm's limits: per-joint ``velocity`` (rad/s) and ``acceleration`` (rad/s^2), ``tcp_speed`` (m/s),
    ``positions`` (6 (low, high) pairs, rad) and ``max_duration`` (s, the longest one motion may last once
    slowed to the limits). Defaults: the UR5e's published values. ValueError naming a bad value."""

    def __init__(self, velocity=UR5E_MAX_JOINT_SPEED, acceleration=UR5E_MAX_JOINT_ACCELERATION,
                 tcp_speed=UR5E_MAX_TCP_SPEED, positions=UR5E_JOINT_LIMITS, max_duration=30.0, names=JOINT_NAMES):
        self.names = tuple(names)
        self.velocity = self._positive(velocity, 'joint velocity limits')
        self.acceleration = self._positive(acceleration, 'joint acceleration limits')
        try:
            self.positions = np.array(positions, dtype=float).reshape(len(self.names), 2)
        except (TypeError, ValueError):
            raise ValueError('joint position limits must be %d (low, high) pairs, got %r'
                             % (len(self.names), positions))
        for name, (low, high) in zip(self.names, self.positions):
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise ValueError('position limits of %s are [%r, %r]; they must be finite with low < high'
                                 % (name, low, high))
        if not (isinstance(tcp_speed, (int, float)) and math.isfinite(tcp_speed) and tcp_speed > 0):
            raise ValueError('the TCP speed limit is %r; it must be a finite number > 0 m/s' % (tcp_speed,))
        if not (isinstance(max_duration, (int, float)) and math.isfinite(max_duration) and max_duration > 0):
            raise ValueError('the longest motion duration is %r; it must be a finite number > 0 s' % (max_duration,))
        self.tcp_speed = float(tcp_speed)
        self.max_duration = float(max_duration)

    def _positive(self, values, what):
        try:
            out = np.array([float(v) for v in values], dtype=float)
        except (TypeError, ValueError):
            raise ValueError('%s must be %d numbers, got %r' % (what, len(self.names), values))
        if out.shape != (len(self.names),):
            raise ValueError('%s must be %d numbers (%s), got %d' % (what, len(self.names), ', '.join(self.names),
                                                                     out.size))
        for name, value in zip(self.names, out):
            if not (math.isfinite(value) and value > 0):
                raise ValueError('%s: %s is %r; it must be a finite number > 0' % (what, name, value))
        return out


def velocities_from_times(path, times):
    """Central differences of ``path`` over ``times``, zero at both ends (rest to rest)."""
    q = np.asarray(path, dtype=float)
    t = np.asarray(times, dtype=float)
    velocities = np.zeros_like(q)
    if q.shape[0] > 2:
        velocities[1:-1] = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    return velocities


def spline_peaks(path, times, velocities):
    """(peak |velocity|, peak |acceleration|), each (segments x joints), of the cubic Hermite splines through
    ``path`` at ``times`` with ``velocities``: what joint_trajectory_controller interpolates between points."""
    q = np.asarray(path, dtype=float)
    v = np.asarray(velocities, dtype=float)
    h = np.diff(np.asarray(times, dtype=float))[:, None]
    d, v0, v1 = q[1:] - q[:-1], v[:-1], v[1:]
    # Velocity on a segment, s in [0, 1]: (a s^2 + b s + c) / h.
    a = -6.0 * d + 3.0 * h * v0 + 3.0 * h * v1
    b = 6.0 * d - 4.0 * h * v0 - 2.0 * h * v1
    c = h * v0
    peak_v = np.maximum(np.abs(c), np.abs(a + b + c))
    with np.errstate(divide='ignore', invalid='ignore'):
        s = np.where(np.abs(a) > 1e-15, -b / (2.0 * a), -1.0)
    inside = (s > 0.0) & (s < 1.0)
    peak_v = np.where(inside, np.maximum(peak_v, np.abs(a * s * s + b * s + c)), peak_v) / h
    # Acceleration is linear on a segment: its peak is at an end.
    acc0 = (6.0 * d - 4.0 * h * v0 - 2.0 * h * v1) / (h * h)
    acc1 = (-6.0 * d + 2.0 * h * v0 + 4.0 * h * v1) / (h * h)
    return peak_v, np.maximum(np.abs(acc0), np.abs(acc1))


def check_positions(path, limits):
    """LimitError naming the first joint of ``path`` outside its position limits."""
    q = np.asarray(path, dtype=float)
    low, high = limits.positions[:, 0], limits.positions[:, 1]
    bad = (q < low) | (q > high)
    if np.any(bad):
        k, j = [int(i) for i in np.argwhere(bad)[0]]
        raise LimitError('%s would reach %.3f rad at point %d of %d, outside its position limits [%.3f, %.3f] rad'
                         % (limits.names[j], q[k, j], k, q.shape[0] - 1, low[j], high[j]))


def violations(path, times, velocities, limits, tcp_points=None):
    """[(ratio, text)] of the limits the trajectory exceeds (ratio = value / limit > 1), worst first; empty when
    it is within every one. ``tcp_points``: optional (points x k x 3) or (points x 3) positions whose speeds
    count against the TCP limit (the flange and the fingertips)."""
    peak_v, peak_a = spline_peaks(path, times, velocities)
    out = []
    for what, peak, limit, unit in (('speed', peak_v, limits.velocity, 'rad/s'),
                                    ('acceleration', peak_a, limits.acceleration, 'rad/s^2')):
        ratio = peak / limit
        for j in range(ratio.shape[1]):
            k = int(np.argmax(ratio[:, j]))
            if ratio[k, j] > 1.0 + TOLERANCE:
                out.append((float(ratio[k, j]), '%s %s %.3f %s at %.3f s (limit %.3f %s)' % (
                    limits.names[j], what, peak[k, j], unit, float(times[k]), limit[j], unit)))
    speed = tcp_speeds(tcp_points, times)
    if speed is not None and speed.size:
        k = int(np.argmax(speed))
        if speed[k] > limits.tcp_speed * (1.0 + TOLERANCE):
            out.append((float(speed[k] / limits.tcp_speed), 'TCP speed %.3f m/s at %.3f s (limit %.3f m/s)'
                        % (speed[k], float(times[k]), limits.tcp_speed)))
    out.sort(key=lambda item: -item[0])
    return out


def tcp_speeds(tcp_points, times):
    """Per-segment chord speed (m/s) of the fastest of ``tcp_points`` (points x [k x] 3), or None."""
    if tcp_points is None:
        return None
    p = np.asarray(tcp_points, dtype=float)
    p = p.reshape(p.shape[0], -1, 3)
    h = np.diff(np.asarray(times, dtype=float))
    return np.max(np.linalg.norm(np.diff(p, axis=0), axis=2), axis=1) / h


def peak_joint_speed(path, times, velocities, names=JOINT_NAMES):
    """(joint name, peak |speed| in rad/s) of the fastest joint on the controller's splines."""
    peak_v, _ = spline_peaks(path, times, velocities)
    per_joint = np.max(peak_v, axis=0)
    j = int(np.argmax(per_joint))
    return names[j], float(per_joint[j])


class Timing(object):
    """What `limit_timing` returns: ``times``, ``velocities``, ``scaled`` (slowed down), ``reason`` (the worst
    limit the original exceeded, '' if none), ``nominal_duration`` and ``duration`` (s), ``peak_before`` and
    ``peak_after`` ((joint, rad/s) of the fastest joint)."""

    def __init__(self, times, velocities, scaled, reason, nominal_duration, peak_before, peak_after):
        self.times, self.velocities, self.scaled, self.reason = times, velocities, scaled, reason
        self.nominal_duration, self.duration = nominal_duration, float(times[-1])
        self.peak_before, self.peak_after = peak_before, peak_after


# Planning margins of the slow-down (its result is verified against the full limits afterwards).
_PLAN_MARGIN = 0.9


def limit_timing(path, times, limits, tcp_points=None, max_iterations=60):
    """Timing of ``path`` (joint vectors, rest to rest, first = the arm's joints now) within ``limits``.

    ``times`` is the nominal timing (e.g. `line_timing`'s); the result never moves faster than it anywhere. If
    the nominal trajectory (central-difference velocities) is within every limit it is returned unchanged.
    Otherwise each knot gets the largest path speed that keeps the knot speeds, the TCP speed and (half the
    budget each) the path-tangent and path-curvature parts of the joint accelerations within the limits, ramped
    up and down by forward and backward passes (a conservative phase-plane parameterisation over the sample
    index); the result is verified on the controller's splines, slowed further where it is still over, and as a
    last resort stretched uniformly by the factor the worst excess needs (speeds scale by 1/k, accelerations
    by 1/k^2). Raises LimitError for a point outside the position limits or when the safe motion would last
    longer than ``limits.max_duration`` (naming the joint that needs the time and its limit).
    """
    q = np.asarray(path, dtype=float)
    t_nom = np.asarray(times, dtype=float)
    if q.ndim != 2 or q.shape[0] < 2 or q.shape[1] != len(limits.names) or t_nom.shape != (q.shape[0],):
        raise ValueError('a path of (points x %d) joint values and one time per point is needed, got %s and %s'
                         % (len(limits.names), q.shape, t_nom.shape))
    if not np.all(np.diff(t_nom) > 0):
        raise ValueError('times must be strictly increasing')
    check_positions(q, limits)
    v_nom = velocities_from_times(q, t_nom)
    peak_before = peak_joint_speed(q, t_nom, v_nom, limits.names)
    over = violations(q, t_nom, v_nom, limits, tcp_points)
    if not over:
        return Timing(t_nom, v_nom, False, '', float(t_nom[-1]), peak_before, peak_before)
    reason = over[0][1]
    n = q.shape[0] - 1
    caps, u_max = _path_speed_caps(q, t_nom, limits, tcp_points)
    t = None
    # One segment has no interior knot to carry a speed: only the uniform stretch below applies.
    for _ in range(max_iterations if n > 1 else 0):
        x = _forward_backward(caps, u_max)
        if np.any(x[1:-1] <= 0.0):
            break
        t = _times_from_speeds(x)
        v = velocities_from_times(q, t)
        remaining = violations(q, t, v, limits, tcp_points)
        if not remaining:
            break
        # Slow further around every segment still over a limit, by the excess.
        caps = caps * _excess_factors(q, t, v, limits, tcp_points)
        t = None
    if t is None:
        t = t_nom.copy()
    v = velocities_from_times(q, t)
    remaining = violations(q, t, v, limits, tcp_points)
    if remaining:
        t = _stretch(q, t, v, limits, tcp_points)
        v = velocities_from_times(q, t)
    final = violations(q, t, v, limits, tcp_points)
    if final:
        raise LimitError('could not bring the trajectory within the limits: %s' % final[0][1])
    if t[-1] > limits.max_duration:
        raise LimitError('within the limits this motion would last %.1f s (longest allowed %.1f s): %s; a line '
                         'near a singularity? move the object or the approach elsewhere'
                         % (t[-1], limits.max_duration, reason))
    return Timing(t, v, True, reason, float(t_nom[-1]), peak_before, peak_joint_speed(q, t, v, limits.names))


def _path_speed_caps(q, t_nom, limits, tcp_points):
    """(caps on x = (d index / dt)^2 at each knot, caps on the index acceleration at each knot)."""
    n = q.shape[0] - 1
    forward = np.vstack([q[1:] - q[:-1], np.zeros((1, q.shape[1]))])
    backward = np.vstack([np.zeros((1, q.shape[1])), q[1:] - q[:-1]])
    tangent = np.maximum(np.abs(forward), np.abs(backward)) + 1e-12
    curvature = np.zeros_like(q)
    curvature[1:-1] = np.abs(q[2:] - 2.0 * q[1:-1] + q[:-2])
    vmax, amax = _PLAN_MARGIN * limits.velocity, _PLAN_MARGIN * limits.acceleration
    caps = np.min((vmax / tangent) ** 2, axis=1)
    with np.errstate(divide='ignore'):
        caps = np.minimum(caps, np.min(0.5 * amax / np.maximum(curvature, 1e-15), axis=1))
    u_max = np.min(0.5 * amax / tangent, axis=1)
    # Never faster than the nominal timing, nor ramping faster than it.
    h = np.diff(t_nom)
    seg = 1.0 / h
    nominal = np.zeros(n + 1)
    nominal[1:-1] = (2.0 / (h[:-1] + h[1:])) ** 2
    nominal[0], nominal[-1] = seg[0] ** 2, seg[-1] ** 2
    caps = np.minimum(caps, nominal)
    ramp = np.max(np.abs(np.diff(nominal))) / 2.0 if n > 1 else 0.0
    if ramp > 0:
        u_max = np.minimum(u_max, max(ramp, 1e-12))
    if tcp_points is not None:
        p = np.asarray(tcp_points, dtype=float).reshape(q.shape[0], -1, 3)
        chord = np.max(np.linalg.norm(np.diff(p, axis=0), axis=2), axis=1)
        step = np.maximum(np.concatenate([chord, [0.0]]), np.concatenate([[0.0], chord])) + 1e-12
        caps = np.minimum(caps, (_PLAN_MARGIN * limits.tcp_speed / step) ** 2)
    caps[0] = caps[-1] = 0.0
    return caps, u_max


def _forward_backward(caps, u_max):
    """Largest x <= caps with x[k+1] - x[k] <= 2 u_max[k] and x[k] - x[k+1] <= 2 u_max[k+1], x = 0 at the ends."""
    x = caps.copy()
    for k in range(len(x) - 1):
        x[k + 1] = min(x[k + 1], x[k] + 2.0 * u_max[k])
    for k in range(len(x) - 2, -1, -1):
        x[k] = min(x[k], x[k + 1] + 2.0 * u_max[k + 1])
    return x


def _times_from_speeds(x):
    root = np.sqrt(np.maximum(x, 0.0))
    h = 2.0 / (root[:-1] + root[1:])
    return np.concatenate([[0.0], np.cumsum(h)])


def _excess_factors(q, t, v, limits, tcp_points):
    """Per-knot factors (<= 1) on the speed caps: the square of the excess on the segments touching a knot
    for speeds, the excess for accelerations, and a further 0.9."""
    peak_v, peak_a = spline_peaks(q, t, v)
    ratio_v = np.max(peak_v / limits.velocity, axis=1)
    speed = tcp_speeds(tcp_points, t)
    if speed is not None:
        ratio_v = np.maximum(ratio_v, speed / limits.tcp_speed)
    ratio_a = np.max(peak_a / limits.acceleration, axis=1)
    seg = np.maximum(np.maximum(ratio_v, 1.0) ** 2, np.maximum(ratio_a, 1.0))
    seg = np.where(seg > 1.0 + TOLERANCE, 0.9 / seg, 1.0)
    factors = np.ones(q.shape[0])
    factors[:-1] = np.minimum(factors[:-1], seg)
    factors[1:] = np.minimum(factors[1:], seg)
    return factors


def _stretch(q, t, v, limits, tcp_points):
    """``t`` stretched uniformly by the factor that brings the worst speed and acceleration within the limits."""
    peak_v, peak_a = spline_peaks(q, t, v)
    k = max(1.0, float(np.max(peak_v / limits.velocity)), math.sqrt(float(np.max(peak_a / limits.acceleration))))
    speed = tcp_speeds(tcp_points, t)
    if speed is not None:
        k = max(k, float(np.max(speed)) / limits.tcp_speed)
    return t * k * (1.0 + 1e-6)
