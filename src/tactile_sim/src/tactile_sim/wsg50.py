"""Model of a Weiss WSG50 parallel gripper, without ROS: the physics behind the fake wsg_50_driver.

`Wsg50` is driven by explicit time (`advance_to(t)` / `step(dt)`), so tests run faster than real time and
the ROS layer (`tactile_sim.fake_wsg_node`) feeds it the ROS clock. It is not thread-safe: the caller
holds a lock around every call.

Units are those of the real driver: width in mm (distance between the fingers, 0 to 110), speed in mm/s
(rate of change of the width, up to 420), acceleration in mm/s^2 (100 to 5000, default 5000), force in N
(grasping force limit, 5 to 80, default 40).

Commands (`move`, `grasp`, `release`, `homing`, `move_incrementally`) return a `Command` at once. A command
rejected before it moves is already `done` with its `code` set; otherwise it finishes during a later
`advance_to`, with `code` one of:

- `E_SUCCESS` (0): the motion ended as commanded. A grasp that found nothing between the fingers is a
  success too, as on the gripper: the state says `NO_PART_FOUND`, the width is the grasp's target and the
  force is 0. A client tells a good grasp by `holding` (status `HOLDING`) or by force > 0 and a width
  above the commanded one.
- `E_CMD_ABORTED` (19): interrupted by `stop()` or superseded by a newer command.
- `E_AXIS_BLOCKED` (29): a positioning move (move, release, incremental) closed onto the object and stopped
  at its width without gripping it (force 0).

Rejections: `E_RANGE` (255, what wsg_50_driver answers for a width out of [0, 110]; here also a speed
out of (0, 420], a force or acceleration out of range, an unknown incremental direction, a non-finite
number) and `E_CMD_FAILED` (18, after `inject_failure()`: the next move/grasp/release is refused).

Motion profile: trapezoidal speed (accelerate at the acceleration setting to the commanded speed, cruise,
decelerate to stop at the target), triangular when the distance is too short to reach the speed. Each
command starts from rest. The duration of a move over distance d at speed v with acceleration a is
d / v + v / a when d >= v^2 / a (at the defaults, 60 mm at 100 mm/s takes 0.62 s), else 2 sqrt(d / a).
`stop()` halts at once, where the fingers are.

Object between the fingers: `object_width` is a number (mm, the object's width across the fingers), None
(nothing there), or a callable returning one of these; it is read on every `advance_to`. Only closing
motions meet the object: they stop at its width (at once if it is as wide as the opening or wider).
A grasp then holds it (`HOLDING`, force = the force setting), a positioning move stops blocked. While
holding, the fingers follow the object's width; when the object disappears or becomes narrower than the
grasp's target width, the part is lost: `PART_LOST`, force 0, and the fingers go on closing to the grasp's
target width at the grasp's speed (as the gripper's force control does).

Status words (the gripper's grasping states, GCL command 0x41): `IDLE` "Idle", `GRASPING` "Grasping",
`NO_PART_FOUND` "No part found", `PART_LOST` "Part lost", `HOLDING` "Holding", `RELEASING` "Releasing",
`POSITIONING` "Positioning" (move, homing, incremental moves). After a stop the state is "Idle" (or stays
"Part lost"). Note that the real nalt driver fills Status.status with other text (the system-state flags),
so portable clients decide on width and force, not on these words.

Forces: `force` is the grip force on the part (the force setting while holding, else 0). Both fingers press
on the part with that same force (action and reaction), so `force_finger0 == force_finger1 == force`.
`speed` is signed: d(width)/dt in mm/s, positive while opening, negative while closing, 0 at rest.
"""
import math

WIDTH_MIN = 0.0
WIDTH_MAX = 110.0
SPEED_MAX = 420.0
ACC_MIN = 100.0
ACC_MAX = 5000.0
ACC_DEFAULT = 5000.0
FORCE_MIN = 5.0
FORCE_MAX = 80.0
FORCE_DEFAULT = 40.0
HOMING_SPEED = 100.0
"""mm/s; homing opens fully to WIDTH_MAX at this speed."""
INCREMENT_SPEED = 20.0
"""mm/s; incremental moves run at this speed, as in wsg_50_driver's move_incrementally."""

# Status codes (Weiss GCL status_t; 255 is wsg_50_driver's own answer to an out-of-range width).
E_SUCCESS = 0
E_CMD_FAILED = 18
E_CMD_ABORTED = 19
E_AXIS_BLOCKED = 29
E_RANGE = 255

ERROR_TEXT = {
    E_SUCCESS: 'no error',
    E_CMD_FAILED: 'command failed',
    E_CMD_ABORTED: 'command aborted',
    E_AXIS_BLOCKED: 'axis is blocked',
    E_RANGE: 'value out of range',
}


def object_width(value):
    """Object width (mm) from a /tactile_sim/object_between_fingers value: None for NaN (nothing between the
    fingers); ValueError for a negative or infinite one."""
    value = float(value)
    if math.isnan(value):
        return None
    if math.isinf(value) or value < 0.0:
        raise ValueError('object width %r mm: expected a width >= 0 or NaN' % value)
    return value


# Grasping states, in the gripper's words.
IDLE = 'Idle'
GRASPING = 'Grasping'
NO_PART_FOUND = 'No part found'
PART_LOST = 'Part lost'
HOLDING = 'Holding'
RELEASING = 'Releasing'
POSITIONING = 'Positioning'

_EPS = 1e-9


def _finite(value):
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


class Command(object):
    """One gripper command: `kind`, `done` and, once done, `code` (E_*) and `message`."""

    def __init__(self, kind, code=None, message=''):
        self.kind = kind
        self.code = code
        self.message = message

    @property
    def done(self):
        return self.code is not None

    @property
    def ok(self):
        return self.code == E_SUCCESS

    def finish(self, code, message=''):
        if self.code is None:
            self.code = code
            self.message = message or ERROR_TEXT.get(code, '')

    def __repr__(self):
        return 'Command(%r, code=%r, message=%r)' % (self.kind, self.code, self.message)


class _Profile(object):
    """Trapezoidal (or triangular) speed profile over `distance` >= 0, from rest to rest."""

    def __init__(self, distance, speed, acc):
        self.distance = distance
        self.acc = acc
        if distance * acc >= speed * speed:
            self.peak = speed
            self.t_acc = speed / acc
            self.duration = distance / speed + speed / acc
        else:
            self.peak = math.sqrt(distance * acc)
            self.t_acc = self.peak / acc
            self.duration = 2.0 * self.t_acc

    def position(self, tau):
        """Distance travelled `tau` seconds after the start."""
        if tau <= 0.0:
            return 0.0
        if tau >= self.duration:
            return self.distance
        if tau < self.t_acc:
            return 0.5 * self.acc * tau * tau
        t_dec = self.duration - self.t_acc
        if tau <= t_dec:
            return 0.5 * self.peak * self.t_acc + self.peak * (tau - self.t_acc)
        rest = self.duration - tau
        return self.distance - 0.5 * self.acc * rest * rest

    def velocity(self, tau):
        """Speed (>= 0) `tau` seconds after the start."""
        if tau <= 0.0 or tau >= self.duration:
            return 0.0
        if tau < self.t_acc:
            return self.acc * tau
        if tau <= self.duration - self.t_acc:
            return self.peak
        return self.acc * (self.duration - tau)

    def time_at(self, x):
        """Time after the start when the distance travelled reaches `x` (the inverse of `position`)."""
        if x <= 0.0:
            return 0.0
        if x >= self.distance:
            return self.duration
        x_acc = 0.5 * self.peak * self.t_acc
        if x <= x_acc:
            return math.sqrt(2.0 * x / self.acc)
        if x <= self.distance - x_acc:
            return self.t_acc + (x - x_acc) / self.peak
        return self.duration - math.sqrt(2.0 * (self.distance - x) / self.acc)


class _Motion(object):
    """A finger motion in progress."""

    def __init__(self, kind, command, start_time, start_width, target, speed, acc):
        self.kind = kind  # 'position', 'grasp', 'release', 'lost'
        self.command = command  # None for the closing after a lost part
        self.start_time = start_time
        self.start_width = start_width
        self.target = target
        self.speed = speed
        self.direction = 1.0 if target > start_width else -1.0
        self.profile = _Profile(abs(target - start_width), speed, acc)

    @property
    def end_time(self):
        return self.start_time + self.profile.duration

    def width_at(self, t):
        return self.start_width + self.direction * self.profile.position(t - self.start_time)

    def velocity_at(self, t):
        return self.direction * self.profile.velocity(t - self.start_time)


class Wsg50(object):
    """The gripper. All widths mm, speeds mm/s, accelerations mm/s^2, forces N, times s."""

    def __init__(self, width=WIDTH_MAX, force=FORCE_DEFAULT, acceleration=ACC_DEFAULT, object_width=None,
                 time=0.0):
        if not (_finite(width) and WIDTH_MIN <= width <= WIDTH_MAX):
            raise ValueError('initial width %r mm is outside [%g, %g]' % (width, WIDTH_MIN, WIDTH_MAX))
        if not (_finite(force) and FORCE_MIN <= force <= FORCE_MAX):
            raise ValueError('force %r N is outside [%g, %g]' % (force, FORCE_MIN, FORCE_MAX))
        if not (_finite(acceleration) and ACC_MIN <= acceleration <= ACC_MAX):
            raise ValueError('acceleration %r mm/s^2 is outside [%g, %g]' % (acceleration, ACC_MIN, ACC_MAX))
        if not _finite(time):
            raise ValueError('start time %r is not a finite number' % (time,))
        self.object_width = object_width
        self._time = float(time)
        self._width = float(width)
        self._speed = 0.0
        self._force_setting = float(force)
        self._acc = float(acceleration)
        self._state = IDLE
        self._holding = False
        self._grasped_width = 0.0
        self._grasp_target = 0.0
        self._grasp_speed = 0.0
        self._motion = None
        self._fail_next = False

    # ---- state -------------------------------------------------------------------------------------

    @property
    def time(self):
        return self._time

    @property
    def width(self):
        return self._width

    @property
    def speed(self):
        return self._speed

    @property
    def acc(self):
        return self._acc

    @property
    def force_setting(self):
        return self._force_setting

    @property
    def force(self):
        return self._force_setting if self._holding else 0.0

    @property
    def force_finger0(self):
        return self.force

    @property
    def force_finger1(self):
        return self.force

    @property
    def status(self):
        return self._state

    @property
    def moving(self):
        return self._motion is not None

    @property
    def holding(self):
        return self._holding

    @property
    def grasped_width(self):
        """Width of the object held (mm); 0 when nothing is held."""
        return self._grasped_width if self._holding else 0.0

    def current_object_width(self):
        """The object's width (mm) between the fingers now, or None; bad values count as None."""
        value = self.object_width() if callable(self.object_width) else self.object_width
        if value is None or not _finite(value) or value < 0.0:
            return None
        return float(value)

    # ---- configuration -----------------------------------------------------------------------------

    def set_force(self, force):
        """Grasping force limit in N, [5, 80]; applies at once to a part held."""
        if not (_finite(force) and FORCE_MIN <= force <= FORCE_MAX):
            return Command('set_force', E_RANGE, 'force %r N is outside [%g, %g]' % (force, FORCE_MIN, FORCE_MAX))
        self._force_setting = float(force)
        return Command('set_force', E_SUCCESS)

    def set_acceleration(self, acc):
        """Acceleration in mm/s^2, [100, 5000]; applies to the next motion."""
        if not (_finite(acc) and ACC_MIN <= acc <= ACC_MAX):
            return Command('set_acceleration', E_RANGE,
                           'acceleration %r mm/s^2 is outside [%g, %g]' % (acc, ACC_MIN, ACC_MAX))
        self._acc = float(acc)
        return Command('set_acceleration', E_SUCCESS)

    def inject_failure(self):
        """Make the next move, grasp or release fail with E_CMD_FAILED, without moving."""
        self._fail_next = True

    def ack(self):
        """Acknowledge a fault. The model has no fault state, so this always succeeds."""
        return Command('ack', E_SUCCESS)

    # ---- commands ----------------------------------------------------------------------------------

    def move(self, width, speed):
        """Position the fingers at `width` mm at `speed` mm/s; drops a grip."""
        cmd = self._check('move', width, speed, injectable=True)
        if not cmd.done:
            self._start('position', cmd, float(width), float(speed))
        return cmd

    def grasp(self, width, speed):
        """Close (or open) towards `width` at `speed`; hold the object if the fingers meet it."""
        cmd = self._check('grasp', width, speed, injectable=True)
        if not cmd.done:
            self._grasp_target = float(width)
            self._grasp_speed = float(speed)
            self._start('grasp', cmd, float(width), float(speed))
        return cmd

    def release(self, width, speed):
        """Drop the grip at once and open to `width` at `speed`."""
        cmd = self._check('release', width, speed, injectable=True)
        if not cmd.done:
            self._start('release', cmd, float(width), float(speed))
        return cmd

    def homing(self):
        """Open fully (WIDTH_MAX) at HOMING_SPEED; drops a grip."""
        cmd = Command('homing')
        self._start('position', cmd, WIDTH_MAX, HOMING_SPEED)
        return cmd

    def move_incrementally(self, direction, increment):
        """'open' or 'close' by `increment` mm at INCREMENT_SPEED, clamped to the width range.

        As wsg_50_driver: 'open' while holding releases fully (to WIDTH_MAX); 'close' while holding does
        nothing.
        """
        if direction not in ('open', 'close'):
            return Command('move_incrementally', E_RANGE, 'direction %r is neither "open" nor "close"' % (direction,))
        if not (_finite(increment) and increment >= 0.0):
            return Command('move_incrementally', E_RANGE, 'increment %r mm is not a number >= 0' % (increment,))
        cmd = Command('move_incrementally')
        if self._holding:
            if direction == 'open':
                self._start('release', cmd, WIDTH_MAX, INCREMENT_SPEED)
            else:
                cmd.finish(E_SUCCESS, 'holding a part: close ignored')
            return cmd
        sign = 1.0 if direction == 'open' else -1.0
        target = min(WIDTH_MAX, max(WIDTH_MIN, self._width + sign * float(increment)))
        self._start('position', cmd, target, INCREMENT_SPEED)
        return cmd

    def stop(self):
        """Halt where the fingers are; the interrupted command ends E_CMD_ABORTED. A grip is kept."""
        motion = self._motion
        if motion is not None:
            self._motion = None
            self._speed = 0.0
            if motion.command is not None:
                motion.command.finish(E_CMD_ABORTED, 'stopped')
            if motion.kind != 'lost':
                self._state = IDLE
        return Command('stop', E_SUCCESS)

    # ---- time --------------------------------------------------------------------------------------

    def step(self, dt):
        """Advance by `dt` seconds."""
        self.advance_to(self._time + dt)

    def advance_to(self, t):
        """Advance the simulation to time `t` (s). Times in the past (or not finite) are ignored."""
        if not _finite(t) or t <= self._time:
            return
        t = float(t)
        if self._motion is not None:
            self._advance_motion(t)
        self._time = t
        if self._holding:
            self._track_held_object()

    # ---- internals ---------------------------------------------------------------------------------

    def _check(self, kind, width, speed, injectable):
        if not (_finite(width) and WIDTH_MIN <= width <= WIDTH_MAX):
            return Command(kind, E_RANGE, 'width %r mm is outside [%g, %g]' % (width, WIDTH_MIN, WIDTH_MAX))
        if not (_finite(speed) and 0.0 < speed <= SPEED_MAX):
            return Command(kind, E_RANGE, 'speed %r mm/s is outside (0, %g]' % (speed, SPEED_MAX))
        if injectable and self._fail_next:
            self._fail_next = False
            return Command(kind, E_CMD_FAILED, 'command failed (injected failure)')
        return Command(kind)

    def _start(self, kind, cmd, target, speed):
        if self._motion is not None and self._motion.command is not None:
            self._motion.command.finish(E_CMD_ABORTED, 'superseded by %s' % cmd.kind)
        self._holding = False
        self._state = {'grasp': GRASPING, 'release': RELEASING}.get(kind, POSITIONING)
        self._motion = _Motion(kind, cmd, self._time, self._width, target, speed, self._acc)
        # A zero-length motion, or an object already touching the fingers, ends right here.
        self._advance_motion(self._time)

    def _advance_motion(self, t):
        motion = self._motion
        t_end = min(t, motion.end_time)
        new_width = motion.width_at(t_end)
        if motion.direction < 0.0 and motion.kind != 'lost':
            obj = self.current_object_width()
            if obj is not None and obj >= new_width - _EPS:
                # The fingers reach the object; it cannot push them open.
                self._contact(motion, min(obj, self._width))
                return
        self._width = new_width
        self._speed = motion.velocity_at(t_end)
        if t >= motion.end_time:
            self._width = motion.target
            self._finish_motion(motion)

    def _contact(self, motion, width):
        self._motion = None
        self._width = width
        self._speed = 0.0
        if motion.kind == 'grasp':
            self._holding = True
            self._grasped_width = width
            self._state = HOLDING
            motion.command.finish(E_SUCCESS)
        else:
            self._state = IDLE
            motion.command.finish(E_AXIS_BLOCKED, 'blocked by the object at %.1f mm' % width)

    def _finish_motion(self, motion):
        self._motion = None
        self._speed = 0.0
        if motion.kind == 'lost':
            return
        self._state = NO_PART_FOUND if motion.kind == 'grasp' else IDLE
        motion.command.finish(E_SUCCESS)

    def _track_held_object(self):
        obj = self.current_object_width()
        if obj is None or obj < self._grasp_target - _EPS:
            self._holding = False
            self._state = PART_LOST
            if self._grasp_target < self._width - _EPS:
                self._motion = _Motion('lost', None, self._time, self._width, self._grasp_target, self._grasp_speed,
                                       self._acc)
            return
        self._width = min(WIDTH_MAX, obj)
        self._grasped_width = self._width
