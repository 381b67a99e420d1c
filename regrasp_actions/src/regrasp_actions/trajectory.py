"""Time parameterisation of joint paths for FollowJointTrajectory goals, numpy only (no ROS).

A straight Cartesian line comes from `Ur5eKinematics.cartesian_line` as joint vectors at equal fractions
of the line. `line_timing` gives them the times of a rest-to-rest trapezoidal speed profile along the line
(the TCP accelerates at ``acceleration`` up to ``speed``, cruises, decelerates), and joint velocities by
differences (zero at both ends), so the controller's cubic splines follow the line without jerks.

What can fail: ValueError for a non-positive speed or acceleration, a path of fewer than 2 points or a
negative length.
"""
import math

import numpy as np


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
    velocities = np.zeros_like(q)
    for i in range(1, n):
        velocities[i] = (q[i + 1] - q[i - 1]) / (times[i + 1] - times[i - 1])
    return times, velocities


def joint_timing(q_start, q_goal, joint_speed, joint_acceleration, samples=20):
    """(path, times, velocities) of a rest-to-rest joint-space move, the slowest joint at ``joint_speed``."""
    a = np.asarray(q_start, dtype=float)
    b = np.asarray(q_goal, dtype=float)
    span = float(np.max(np.abs(b - a)))
    path = [a + (b - a) * i / samples for i in range(samples + 1)]
    times, velocities = line_timing(path, span, joint_speed, joint_acceleration)
    return path, times, velocities
