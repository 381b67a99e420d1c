"""One Regrasp goal as a sequence of grasp attempts over injected arm, gripper and detector interfaces (no ROS).

`RegraspEpisode.run(target)` grasps at the policy's offsets until a grasp holds (METHOD.md section 8):

    APPROACH (open, above the grasp) -> DESCEND -> CLOSE (reset the detector, grasp with the force)
    -> SETTLE (stable contact) -> LIFT (lift_height, watching) -> HOLD (first_hold) -> LIFT (extra_lift)
    -> HOLD (final_hold): stable, the goal succeeds and the object stays held up.
    Unstable at any point from SETTLE on: stop the arm at once -> PLACE (down to the grasp height)
    -> RELEASE -> RETREAT -> the next offset from the policy.

Safety: a preemption, a driver error (`ArmError`, `GripperError`, `DetectorError`), a tactile blackout (no
frame for ``blackout_timeout`` s while the object is up) or any exception stops the arm, lowers a lifted
object back to the grasp height, opens the gripper and ends the goal preempted or aborted with the reason.
If the object cannot be lowered (the arm refuses to move) the gripper keeps holding it rather than dropping
it from the air, and the message says so. `run` never raises; it returns exactly one `Outcome`.

Injected interfaces (duck-typed; the ROS adapters are `regrasp_actions.arm`, `.gripper`, `.detector`):

- arm: ``current_pose()`` -> 4x4 tool0 pose in the base frame; ``move_line(pose, speed)`` -> a motion
  started towards ``pose`` along a straight line (raises `ArmError` when it cannot start), whose
  ``poll()`` returns None while it runs, '' when it arrived, or an error text; ``stop()`` stops at once
  (cancels the motion, holds).
- gripper: ``open(width)``, ``release(width)`` (mm; block until done), ``grasp(force)`` -> (holding: bool,
  text) (blocks; holding judged from the reported width and force), ``is_holding()``, ``ack()`` (clear a
  fault), ``stop()``; errors raise `GripperError`. A goal that starts with the gripper holding something
  is refused (opening it would drop the object from wherever the arm is).
- detector: ``reset()`` (raises `DetectorError`), ``wait_frame(after_seq, timeout)`` -> the first `Frame`
  with seq > after_seq, waiting up to ``timeout`` s, or None; ``latest()`` -> the newest `Frame` or None.
- clock: ``now()`` (s) and ``sleep(seconds)``; ``preempt_requested()`` -> bool; ``feedback(Feedback)``;
  ``log(level, text)`` with level 'info' | 'warn' | 'error'.

Gripper calls block (the WSG driver's polling mode); preemption is looked at before and after each of them
and inside every other wait.
"""
import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np

from regrasp_actions import geometry
from regrasp_actions.policy import POLICIES, censored, make_policy

PHASES = ('APPROACH', 'DESCEND', 'CLOSE', 'SETTLE', 'LIFT', 'HOLD', 'PLACE', 'RELEASE', 'RETREAT')

# rotation_detector/RotationState.state
NO_CONTACT, CONTACT, STABLE, ROTATING, TRANSLATING = range(5)

SUCCEEDED, ABORTED, PREEMPTED = 'succeeded', 'aborted', 'preempted'

POLL_PERIOD = 0.01  # s, how often waits look at preemption and at the arm when no frame comes


class RegraspError(Exception):
    """Ends the goal aborted with this message."""


class ArmError(RegraspError):
    pass


class GripperError(RegraspError):
    pass


class DetectorError(RegraspError):
    pass


class BlackoutError(DetectorError):
    pass


class Preempted(Exception):
    """The goal was preempted; ends it preempted."""


@dataclass
class Frame:
    """One RotationState as the episode needs it; ``time`` is when it arrived (clock.now())."""
    seq: int
    time: float
    state: int
    unstable: bool
    angle: float


@dataclass
class Feedback:
    attempt: int
    phase: str
    grasp_offset: float
    angle: float
    rotation_state: int


@dataclass
class Target:
    """What to grasp: the object's geometric centre in the base frame (x along its principal axis), its length,
    the rotation threshold (rad), the attempt limit, and ``direction_sign(grasp_pose, axis)`` -> +1 / -1 (the
    factor from the detector's angle to "centre of gravity on the +axis side"; may raise ValueError)."""
    position: tuple
    quaternion: tuple
    length: float
    rotation_threshold: float
    max_attempts: int
    direction_sign: Callable


@dataclass
class Settings:
    """The server's parameters (see the README for units and ranges); the defaults are the paper's values where
    it gives them."""
    approach_height: float = 0.05
    approach_speed: float = 0.10
    descend_speed: float = 0.03
    lift_speed: float = 0.02
    place_speed: float = 0.02
    lift_height: float = 0.05
    extra_lift: float = 0.03
    first_hold: float = 3.0
    final_hold: float = 5.0
    tcp_offset: float = 0.15
    grasp_height: float = 0.0
    closing_axis: str = 'y'
    open_width: float = 100.0
    force: float = 30.0
    rotation_threshold: float = math.radians(5.0)
    policy: str = 'secant'
    max_attempts: int = 5
    finger_margin: float = 0.015
    settle_timeout: float = 5.0
    reset_frames: int = 5
    reset_timeout: float = 2.0
    blackout_timeout: float = 0.5
    censored_ratio: float = 1.5   # a peak under this x the threshold was stopped at it: only its sign is used

    def validate(self):
        """Raises ValueError naming the first bad setting."""
        positive = ('approach_speed', 'descend_speed', 'lift_speed', 'place_speed', 'lift_height', 'tcp_offset',
                    'force', 'rotation_threshold', 'settle_timeout', 'reset_timeout', 'blackout_timeout')
        non_negative = ('approach_height', 'extra_lift', 'first_hold', 'final_hold', 'finger_margin', 'censored_ratio')
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError('%s is %r; it must be a number > 0' % (name, value))
        for name in non_negative:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError('%s is %r; it must be a number >= 0' % (name, value))
        if not (isinstance(self.grasp_height, (int, float)) and math.isfinite(self.grasp_height)):
            raise ValueError('grasp_height is %r; it must be a finite number' % (self.grasp_height,))
        if not 0 < self.open_width <= 110:
            raise ValueError('open_width is %r mm; it must be in (0, 110]' % (self.open_width,))
        if self.policy not in POLICIES:
            raise ValueError('policy is %r; it must be one of %s' % (self.policy, ', '.join(POLICIES)))
        if self.closing_axis not in ('x', 'y'):
            raise ValueError("closing_axis is %r; it must be 'x' or 'y'" % (self.closing_axis,))
        if not (isinstance(self.max_attempts, int) and self.max_attempts >= 1):
            raise ValueError('max_attempts is %r; it must be an integer >= 1' % (self.max_attempts,))
        if not (isinstance(self.reset_frames, int) and self.reset_frames >= 0):
            raise ValueError('reset_frames is %r; it must be an integer >= 0' % (self.reset_frames,))


@dataclass
class Outcome:
    status: str                      # SUCCEEDED, ABORTED or PREEMPTED
    message: str
    offsets: List[float] = field(default_factory=list)
    angles: List[float] = field(default_factory=list)   # axis-signed peak angle per attempt (rad)
    grasp_pose: Optional[np.ndarray] = None             # tool0 pose of the last attempt (base frame)

    @property
    def success(self):
        return self.status == SUCCEEDED

    @property
    def attempts(self):
        return len(self.offsets)


class _Unstable(Exception):
    """Raised inside an attempt when the detector says unstable; the attempt places the object back."""


class RegraspEpisode(object):
    """Runs one goal; see the module docstring. One instance per goal."""

    def __init__(self, settings, arm, gripper, detector, clock, preempt_requested=lambda: False,
                 feedback=lambda fb: None, log=lambda level, text: None):
        settings.validate()
        self.s = settings
        self.arm = arm
        self.gripper = gripper
        self.detector = detector
        self.clock = clock
        self.preempt_requested = preempt_requested
        self.publish_feedback = feedback
        self.log = log
        self.attempt = 0
        self.offset = 0.0
        self.phase = ''
        self.closed = False      # the fingers are (or may be) closed on the object
        self.lifted = False      # the object may be above the table
        self.grasp = None        # tool0 pose of the current attempt
        self.peak = 0.0          # detector angle of largest magnitude in this attempt
        self.last = None         # latest frame seen
        self.last_frame_time = None
        self.started = False     # the robot was commanded in this goal

    # ---- top level ------------------------------------------------------------------------------------------

    def run(self, target):
        offsets, angles = [], []
        try:
            self._check_target(target)
            if self.gripper.is_holding():
                raise GripperError('the gripper is holding something already (a previous goal keeps the object up '
                                   'when it succeeds): put it down first; not opening it in the air')
            policy = make_policy(self.s.policy, target.length, self.s.finger_margin)
            offset = policy.first_offset()
            while True:
                self.attempt += 1
                self.offset = offset
                sign = self._sign(target)
                stable = self._attempt(target)
                offsets.append(offset)
                angles.append(sign * self.peak)
                if stable:
                    return Outcome(SUCCEEDED, 'stable grasp at %+.1f mm from the centre after %d attempt(s); holding '
                                   'the object %.0f mm up' % (1000 * offset, self.attempt,
                                                              1000 * (self.s.lift_height + self.s.extra_lift)),
                                   offsets, angles, self.grasp)
                signed = sign * self.peak
                if self.attempt >= target.max_attempts:
                    return Outcome(ABORTED, 'no stable grasp in %d attempt(s) (max_attempts); offsets %s mm'
                                   % (self.attempt, ', '.join('%+.1f' % (1000 * o) for o in offsets)),
                                   offsets, angles, self.grasp)
                saturated = censored(self.peak, target.rotation_threshold, self.s.censored_ratio)
                offset = policy.next_offset(self.offset, signed, saturated=saturated)
                if offset is None:
                    return Outcome(ABORTED, 'no admissible grasp offset left after %d attempt(s) (the centre of '
                                   'gravity lies beyond the reach of the fingers, or the attempts bracket it '
                                   'tighter than the repeat tolerance)' % self.attempt, offsets, angles, self.grasp)
                self.log('info', 'attempt %d at %+.1f mm unstable (peak %+.1f deg axis-signed); next offset '
                         '%+.1f mm (%s)' % (self.attempt, 1000 * self.offset, math.degrees(signed),
                                            1000 * offset, policy.history[-1].rule))
        except Preempted:
            status, reason = PREEMPTED, 'preempted in %s of attempt %d' % (self.phase or 'start', self.attempt)
        except RegraspError as error:
            status, reason = ABORTED, str(error)
        except Exception as error:  # noqa: B902 - every failure must still leave the robot safe
            where = self.phase or 'start'
            status, reason = ABORTED, 'internal error in %s: %s: %s' % (where, type(error).__name__, error)
        if self.started:
            if self.attempt > len(offsets):
                offsets.append(self.offset)
                angles.append(self._safe_sign(target) * self.peak)
            reason = reason + self._make_safe()
        self.log('warn' if status == PREEMPTED else 'error', reason)
        return Outcome(status, reason, offsets, angles, self.grasp)

    @staticmethod
    def _check_target(target):
        if not (math.isfinite(target.length) and target.length > 0):
            raise RegraspError('object length is %r m; it must be > 0' % (target.length,))
        if not (math.isfinite(target.rotation_threshold) and target.rotation_threshold > 0):
            raise RegraspError('rotation_threshold is %r rad; it must be > 0' % (target.rotation_threshold,))
        if target.max_attempts < 1:
            raise RegraspError('max_attempts is %r; it must be >= 1' % (target.max_attempts,))
        try:
            geometry.horizontal_axis(geometry.quaternion_to_matrix(target.quaternion))
        except ValueError as error:
            raise RegraspError('bad object pose: %s' % error)

    def _sign(self, target):
        grasp = self._grasp_pose(target)
        axis = geometry.horizontal_axis(geometry.quaternion_to_matrix(target.quaternion))
        try:
            sign = target.direction_sign(grasp, axis)
        except ValueError as error:
            raise RegraspError('cannot tell which way the centre of gravity lies: %s' % error)
        if sign not in (1, -1):
            raise RegraspError('direction sign is %r; it must be +1 or -1' % (sign,))
        return sign

    def _safe_sign(self, target):
        try:
            return self._sign(target)
        except Exception:  # noqa: B902 - only for reporting the angle of an interrupted attempt
            return 1

    def _grasp_pose(self, target):
        current = self.arm.current_pose()
        return geometry.grasp_pose(target.position, target.quaternion, self.offset, tcp_offset=self.s.tcp_offset,
                                   tcp_height=self.s.grasp_height, current_rotation=current,
                                   closing_axis=self.s.closing_axis)

    # ---- one attempt ----------------------------------------------------------------------------------------

    def _attempt(self, target):
        """True: stable (the object is held up); False: unstable, placed back, released, retreated."""
        s = self.s
        self.peak = 0.0
        self.grasp = grasp = self._grasp_pose(target)
        above = geometry.approach_pose(grasp, s.approach_height)
        try:
            self._enter('APPROACH')
            self.started = True
            self._gripper(self.gripper.open, s.open_width)
            self._move(above, s.approach_speed)
            self._enter('DESCEND')
            self._move(grasp, s.descend_speed)
            self._enter('CLOSE')
            self._reset_detector(target)
            self.closed = True
            holding, text = self._gripper(self.gripper.grasp, s.force)
            if not holding:
                raise GripperError('grasp at %+.1f mm found nothing between the fingers (%s)'
                                   % (1000 * self.offset, text))
            self._enter('SETTLE')
            self._settle(target)
            self._enter('LIFT')
            self.lifted = True
            self.last_frame_time = self.clock.now() if self.last is None else self.last.time
            self._move(geometry.approach_pose(grasp, s.lift_height), s.lift_speed, watch=target)
            self._enter('HOLD')
            self._hold(s.first_hold, target)
            if s.extra_lift > 0:
                self._enter('LIFT')
                self._move(geometry.approach_pose(grasp, s.lift_height + s.extra_lift), s.lift_speed, watch=target)
            self._enter('HOLD')
            self._hold(s.final_hold, target)
            return True
        except _Unstable:
            pass
        # Unstable: put it back where it was grasped, let go, and go up again.
        self._enter('PLACE')
        self._move(grasp, s.place_speed)
        self.lifted = False
        self._enter('RELEASE')
        self._gripper(self.gripper.release, s.open_width)
        self.closed = False
        self._enter('RETREAT')
        self._move(above, s.approach_speed)
        return False

    def _enter(self, phase):
        self._check_preempt()
        self.phase = phase
        self._feedback()

    def _feedback(self):
        frame = self.last
        self.publish_feedback(Feedback(self.attempt, self.phase, self.offset, frame.angle if frame else 0.0,
                                       frame.state if frame else NO_CONTACT))

    def _check_preempt(self):
        if self.preempt_requested():
            raise Preempted()

    def _gripper(self, call, *args):
        self._check_preempt()
        out = call(*args)
        self._check_preempt()
        return out

    def _reset_detector(self, target):
        """Reset while the gel is still free, then let the detector take its new reference from a few frames."""
        self.detector.reset()
        self.last = None
        seq = -1
        latest = self.detector.latest()
        if latest is not None:
            seq = latest.seq
        deadline = self.clock.now() + self.s.reset_timeout
        seen = 0
        while seen < self.s.reset_frames:
            self._check_preempt()
            now = self.clock.now()
            if now >= deadline:
                raise DetectorError('only %d of %d rotation_state frames within %.1f s after the detector reset; is '
                                    'the rotation detector running and the GelSight publishing?'
                                    % (seen, self.s.reset_frames, self.s.reset_timeout))
            frame = self.detector.wait_frame(seq, min(POLL_PERIOD * 5, deadline - now))
            if frame is not None:
                seq = frame.seq
                seen += 1

    def _is_unstable(self, frame, target):
        return abs(frame.angle) >= target.rotation_threshold and (frame.state == ROTATING or frame.unstable)

    def _observe(self, frame, target, publish=True):
        """Record a frame; raise _Unstable when it says so."""
        self.last = frame
        self.last_frame_time = frame.time
        if frame.state != NO_CONTACT and abs(frame.angle) > abs(self.peak):
            self.peak = frame.angle
        if publish:
            self._feedback()
        if self._is_unstable(frame, target):
            self.arm.stop()
            self.log('info', 'unstable in %s of attempt %d: %s %.2f deg' % (
                self.phase, self.attempt, 'ROTATING' if frame.state == ROTATING else 'state %d' % frame.state,
                math.degrees(frame.angle)))
            raise _Unstable()

    def _settle(self, target):
        deadline = self.clock.now() + self.s.settle_timeout
        seq = self.last.seq if self.last is not None else -1
        while True:
            self._check_preempt()
            now = self.clock.now()
            if now >= deadline:
                state = self.last.state if self.last is not None else None
                raise DetectorError('no stable contact within %.1f s of closing (last rotation_state: %s)'
                                    % (self.s.settle_timeout, 'none' if state is None else 'state %d' % state))
            frame = self.detector.wait_frame(seq, min(POLL_PERIOD * 5, deadline - now))
            if frame is None:
                continue
            seq = frame.seq
            self._observe(frame, target, publish=False)
            if frame.state >= STABLE:
                return

    def _watch_once(self, target, timeout):
        """Wait up to ``timeout`` for a frame while the object is up; handles blackout and instability."""
        seq = self.last.seq if self.last is not None else -1
        frame = self.detector.wait_frame(seq, timeout)
        if frame is not None:
            self._observe(frame, target)
        elif self.clock.now() - self.last_frame_time > self.s.blackout_timeout:
            self.arm.stop()
            raise BlackoutError('tactile blackout: no rotation_state for %.2f s (limit %.2f s) in %s of attempt %d'
                                % (self.clock.now() - self.last_frame_time, self.s.blackout_timeout, self.phase,
                                   self.attempt))

    def _hold(self, duration, target):
        end = self.clock.now() + duration
        while True:
            self._check_preempt()
            now = self.clock.now()
            if now >= end:
                return
            self._watch_once(target, min(POLL_PERIOD, end - now))

    def _move(self, pose, speed, watch=None, check_preempt=True):
        """Move along a straight line and wait for it; with ``watch`` (the target) watch the tactile frames."""
        motion = self.arm.move_line(pose, speed)
        while True:
            if check_preempt and self.preempt_requested():
                self.arm.stop()
                raise Preempted()
            result = motion.poll()
            if result is not None:
                if result:
                    raise ArmError('arm motion failed in %s of attempt %d: %s' % (self.phase, self.attempt, result))
                return
            if watch is not None:
                self._watch_once(watch, POLL_PERIOD)
            else:
                self.clock.sleep(POLL_PERIOD)

    def _open_now(self):
        if self.closed:
            self.gripper.release(self.s.open_width)
        else:
            self.gripper.open(self.s.open_width)

    # ---- safety ---------------------------------------------------------------------------------------------

    def _make_safe(self):
        """Stop, lower what is held, open. Returns a suffix for the message (what was done or could not be)."""
        notes = []
        try:
            self.arm.stop()
        except Exception as error:  # noqa: B902 - keep going: lowering and opening matter more
            notes.append('arm stop failed: %s' % error)
        if self.closed and self.lifted and self.grasp is not None:
            try:
                self.phase = 'PLACE'
                self._feedback()
                self._move(self.grasp, self.s.place_speed, check_preempt=False)
                self.lifted = False
                notes.append('object lowered back to the table')
            except Exception as error:  # noqa: B902
                notes.append('could not lower the object (%s); the gripper keeps holding it' % error)
                return '; ' + '; '.join(notes)
        try:
            self.phase = 'RELEASE'
            self._feedback()
            try:
                self._open_now()
            except GripperError:
                # A failed command may leave the gripper in a fault state: acknowledge it and try once more.
                self.gripper.ack()
                self._open_now()
            self.closed = False
            notes.append('gripper open')
        except Exception as error:  # noqa: B902
            notes.append('could not open the gripper: %s' % error)
        return '; ' + '; '.join(notes) if notes else ''
