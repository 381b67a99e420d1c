"""One Regrasp goal as a sequence of grasp attempts over injected arm, gripper and detector interfaces (no ROS).

`RegraspEpisode.run(target)` grasps at the policy's offsets until a grasp holds (METHOD.md section 8):

    APPROACH (open, above the grasp) -> DESCEND -> CLOSE (reset the detector, grasp with the force)
    -> SETTLE (stable contact) -> LIFT (lift_height, watching) -> HOLD (first_hold) -> LIFT (extra_lift)
    -> HOLD (final_hold): stable, the goal succeeds and the object stays held up.
    Unstable at any point from SETTLE on: stop the arm at once -> PLACE (down to the grasp height)
    -> RELEASE -> RETREAT -> the next offset from the policy.

The threshold is judged on the object, not on a reading that is low: while the object is up (LIFT, HOLD) a
rotating frame at ``rotation_threshold - success_margin`` or more is unstable (the detector reads a held twist
~0.4 deg low in both simulated worlds: the rim's lag; a bar hanging just past the threshold must not pass as
held). An attempt found so in HOLD (marginal) hands the policy its settled twist with its size, not censored.

Stopping before the crossing: the arm needs time to stop (a frame, the detector, the brake), and the object
turns on meanwhile. While lifting, the turn rate (a least-squares line through the last ``PREDICT_FRAMES``
frames) predicts the angle ``stop_lead`` s ahead; when that prediction reaches the threshold (the angle past
half of it and growing) the arm stops *before* the crossing, and the attempt is judged on what the object then
does: a frame past the threshold within ``judge_time`` is unstable as above; otherwise (an elastic twist
settling below the threshold) the lift goes on at ``creep_factor`` x its speed for ``creep_distance``, then at
its speed, without further prediction: a crossing while creeping stops it with a small overshoot.
``stop_lead`` 0: stop only on a frame past the threshold.

A contact being lost while the object is up (LIFT, HOLD: the detector's LOSING_CONTACT, or NO_CONTACT, for
``contact_loss_time``) is no rotation to regrasp from: the object slides out of the fingers. The arm stops and the
goal ends aborted (`ContactLost`, naming the force to raise) as after a fault, below.

Safety: a preemption, a driver error (`ArmError`, `GripperError`, `DetectorError`), a driver lost (`DriverLost`:
the arm, the gripper or the tactile stream stops answering, in any phase, looked at every ``POLL_PERIOD`` and
during every gripper call) or any exception stops the arm, lowers an object that is up back to the grasp
height, opens the gripper and ends the goal preempted or aborted with the reason. Whether the object is up is
read from what the arm did (the tool's last known height against the grasp pose, `placed_tolerance`), not from
the phase. If the object cannot be lowered (the arm refuses to move or its driver is lost) the gripper keeps
holding it rather than dropping it from the air; if the gripper's driver is lost it is not commanded; the
message says what was done. A goal only succeeds while all three drivers are alive; one that is not alive at the
start refuses the goal before any motion. `run` never raises; it returns exactly one `Outcome`.

Injected interfaces (duck-typed; the ROS adapters are `regrasp_actions.arm`, `.gripper`, `.detector`):

- every driver: ``health()`` -> '' while it is alive, else what is wrong (a text naming the topic or call).
- arm: ``current_pose()`` -> 4x4 tool0 pose in the base frame; ``last_pose()`` -> the last known tool0 pose
  however old (None if never known); ``move_line(pose, speed)`` -> a motion started towards ``pose`` along
  a straight line (raises `ArmError` when it cannot start), whose ``poll()`` returns None while it runs, ''
  when it arrived, or an error text; ``stop()`` stops at once (cancels the motion, holds).
- gripper: ``open(width)``, ``release(width)`` (mm; block until done), ``grasp(force)`` -> (holding: bool,
  text) (blocks; holding judged from the reported width and force), ``is_holding()``, ``ack()`` (clear a
  fault), ``stop()``; errors raise `GripperError`. A goal that starts with the gripper holding something
  is refused (opening it would drop the object from wherever the arm is).
- detector: ``reset()`` (raises `DetectorError`), ``wait_frame(after_seq, timeout)`` -> the first `Frame`
  with seq > after_seq, waiting up to ``timeout`` s, or None; ``latest()`` -> the newest `Frame` or None.
- clock: ``now()`` (s) and ``sleep(seconds)``; ``preempt_requested()`` -> bool; ``feedback(Feedback)``;
  ``log(level, text)`` with level 'info' | 'warn' | 'error'.

Gripper calls block (the WSG driver's polling mode): the episode runs each in a worker thread and meanwhile
keeps looking at preemption and at every driver's health, so a loss is noticed within ``POLL_PERIOD`` plus
the driver's own timeout in every phase (the adapters: 0.5 s by default).
"""
import math
import threading
import traceback
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np

from regrasp_actions import geometry
from regrasp_actions.policy import POLICIES, censored, make_policy
from tactile_regrasp_common import transforms

PHASES = ('APPROACH', 'DESCEND', 'CLOSE', 'SETTLE', 'LIFT', 'HOLD', 'PLACE', 'RELEASE', 'RETREAT')

# tactile_regrasp_msgs/RotationState.state
NO_CONTACT, CONTACT, STABLE, ROTATING, TRANSLATING, LOSING_CONTACT = range(6)

SUCCEEDED, ABORTED, PREEMPTED = 'succeeded', 'aborted', 'preempted'

PREDICT_FRAMES = 5  # frames through which the turn rate is fitted for the predicted crossing
PREDICT_SPAN = 0.3  # s, the oldest of them at most this long ago
POLL_PERIOD = 0.01  # s, how often waits look at preemption, at the drivers and at the arm when no frame comes
LOWER_ABOVE = 0.0005  # m above the grasp pose from which a held object is lowered before the gripper opens


class RegraspError(Exception):
    """Ends the goal aborted with this message."""


class ArmError(RegraspError):
    pass


class GripperError(RegraspError):
    pass


class DetectorError(RegraspError):
    pass


class ContactLost(RegraspError):
    """The object left the fingers while up: the detector said LOSING_CONTACT (or NO_CONTACT) for
    ``contact_loss_time`` in LIFT or HOLD (it slides out: too little force for its weight, or a grasp on its rim)."""


class DriverLost(RegraspError):
    """A driver stopped answering (``driver``: 'arm', 'gripper' or 'tactile')."""

    def __init__(self, driver, text):
        RegraspError.__init__(self, text)
        self.driver = driver


DRIVER_LABELS = {'arm': 'arm driver', 'gripper': 'gripper driver', 'tactile': 'tactile stream'}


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
    referenced: bool = True   # the detector holds a valid reference (RotationState.markers_tracked > 0)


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
    max_attempts: int = 6
    finger_margin: float = 0.015
    settle_timeout: float = 5.0
    reset_frames: int = 5
    reset_timeout: float = 2.0
    blackout_timeout: float = 0.5
    censored_ratio: float = 1.5   # a peak under this x the threshold was stopped at it: only its sign is used
    success_margin: float = math.radians(0.5)  # rad: while held, an angle past threshold - this is not stable
    stop_lead: float = 0.1        # s ahead the turn rate predicts the angle while lifting (0: no prediction)
    judge_time: float = 0.3       # s after a predicted stop in which a crossing makes the attempt unstable
    creep_factor: float = 0.2     # lift speed after a predicted stop that did not cross, x lift_speed ...
    creep_distance: float = 0.01  # ... for this far (m), then lift_speed again
    placed_tolerance: float = 0.003  # m above the grasp pose at which a held object still counts as on the table
    contact_loss_time: float = 0.2  # s of a contact being lost while up (LIFT, HOLD) before it is put back
    driver_start_timeout: float = 2.0  # s a goal waits at its start for the drivers to be alive before refusing
    min_object_length: float = 0.02  # m, goals (or measurements) outside [min, max] are refused
    max_object_length: float = 1.0

    def length_ok(self, length):
        """An object length (m) a goal may use: finite, in [min_object_length, max_object_length]."""
        return math.isfinite(length) and self.min_object_length <= length <= self.max_object_length

    def validate(self):
        """Raises ValueError naming the first bad setting."""
        positive = ('approach_speed', 'descend_speed', 'lift_speed', 'place_speed', 'lift_height', 'tcp_offset',
                    'force', 'rotation_threshold', 'settle_timeout', 'reset_timeout', 'blackout_timeout',
                    'min_object_length', 'max_object_length')
        non_negative = ('approach_height', 'extra_lift', 'first_hold', 'final_hold', 'finger_margin', 'censored_ratio',
                        'placed_tolerance', 'driver_start_timeout', 'stop_lead', 'judge_time', 'success_margin',
                        'creep_distance', 'contact_loss_time')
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
        if not (isinstance(self.creep_factor, (int, float)) and 0 < self.creep_factor <= 1):
            raise ValueError('creep_factor is %r; it must be in (0, 1]' % (self.creep_factor,))
        if self.success_margin >= self.rotation_threshold:
            raise ValueError('success_margin (%r rad) must be smaller than rotation_threshold (%r rad)'
                             % (self.success_margin, self.rotation_threshold))
        if self.policy not in POLICIES:
            raise ValueError('policy is %r; it must be one of %s' % (self.policy, ', '.join(POLICIES)))
        if self.closing_axis not in ('x', 'y'):
            raise ValueError("closing_axis is %r; it must be 'x' or 'y'" % (self.closing_axis,))
        if not (isinstance(self.max_attempts, int) and self.max_attempts >= 1):
            raise ValueError('max_attempts is %r; it must be an integer >= 1' % (self.max_attempts,))
        if not (isinstance(self.reset_frames, int) and self.reset_frames >= 0):
            raise ValueError('reset_frames is %r; it must be an integer >= 0' % (self.reset_frames,))
        if self.min_object_length > self.max_object_length:
            raise ValueError('min_object_length (%r m) is larger than max_object_length (%r m)'
                             % (self.min_object_length, self.max_object_length))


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


class _PredictedStop(Exception):
    """Raised while lifting when the turn rate predicts the crossing within stop_lead; the arm is stopping."""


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
        self.lift_started = False  # a lift was commanded in this attempt (what counts when the height is unknown)
        self.grasp = None        # tool0 pose of the current attempt
        self.peak = 0.0          # detector angle of largest magnitude in this attempt
        self.last = None         # latest frame seen
        self.started = False     # the robot was commanded in this goal
        self.predict = False     # the crossing may still be predicted in this attempt's lift
        self.track = []          # (time, angle) of this lift's recent frames, for the turn rate
        self.marginal = False    # this attempt was judged unstable while held, within success_margin of the threshold

    # ---- top level ------------------------------------------------------------------------------------------

    def run(self, target):
        offsets, angles = [], []
        try:
            self._check_target(target)
            self._await_drivers()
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
                # A marginal attempt's angle is the settled twist of the hold, not one cut off at the threshold.
                saturated = censored(self.peak, target.rotation_threshold, self.s.censored_ratio) and not self.marginal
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
            self.log('error', 'traceback of the internal error:\n%s' % traceback.format_exc())
        if self.started:
            # Said at once (the making safe below may take seconds): when the fault was noticed.
            self.log('warn' if status == PREEMPTED else 'error', '%s; making the robot safe' % reason)
            if self.attempt > len(offsets):
                offsets.append(self.offset)
                angles.append(self._safe_sign(target) * self.peak)
            reason = reason + self._make_safe()
        self.log('warn' if status == PREEMPTED else 'error', reason)
        return Outcome(status, reason, offsets, angles, self.grasp)

    def _check_target(self, target):
        if not self.s.length_ok(target.length):
            raise RegraspError('object length %r m is outside [%g, %g] m (parameters min_object_length, '
                               'max_object_length): refusing the goal'
                               % (target.length, self.s.min_object_length, self.s.max_object_length))
        if not all(math.isfinite(v) for v in target.position):
            raise RegraspError('object position %r is not finite' % (tuple(target.position),))
        if not (math.isfinite(target.rotation_threshold) and target.rotation_threshold > 0):
            raise RegraspError('rotation_threshold is %r rad; it must be > 0' % (target.rotation_threshold,))
        if target.max_attempts < 1:
            raise RegraspError('max_attempts is %r; it must be >= 1' % (target.max_attempts,))
        try:
            geometry.horizontal_axis(transforms.quaternion_to_matrix(target.quaternion))
        except ValueError as error:
            raise RegraspError('bad object pose: %s' % error)

    def _sign(self, target):
        grasp = self._grasp_pose(target)
        axis = geometry.horizontal_axis(transforms.quaternion_to_matrix(target.quaternion))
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
        self.marginal = False
        self.predict = s.stop_lead > 0
        self.track = []
        self.loss_since = None   # time of the first frame of a contact being lost while up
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
            self.lift_started = True
            self._move(geometry.approach_pose(grasp, s.lift_height), s.lift_speed, watch=target)
            self._enter('HOLD')
            self._hold(s.first_hold, target)
            if s.extra_lift > 0:
                self._enter('LIFT')
                self._move(geometry.approach_pose(grasp, s.lift_height + s.extra_lift), s.lift_speed, watch=target)
            self._enter('HOLD')
            self._hold(s.final_hold, target)
            self._check_drivers()   # a success is only reported while every driver is alive
            return True
        except _Unstable:
            pass
        # Unstable: put it back where it was grasped, let go, and go up again.
        self._enter('PLACE')
        self._move(grasp, s.place_speed)
        self.lift_started = False
        self._enter('RELEASE')
        self._gripper(self.gripper.release, s.open_width)
        self.closed = False
        self._enter('RETREAT')
        self._move(above, s.approach_speed)
        return False

    def _enter(self, phase):
        self._check()
        self.phase = phase
        self._feedback()

    def _feedback(self):
        frame = self.last
        self.publish_feedback(Feedback(self.attempt, self.phase, self.offset, frame.angle if frame else 0.0,
                                       frame.state if frame else NO_CONTACT))

    def _check_preempt(self):
        if self.preempt_requested():
            raise Preempted()

    def _check(self, preempt=True, arm=True, gripper=True, tactile=True):
        """Preemption and the drivers' health; raises Preempted or DriverLost."""
        if preempt:
            self._check_preempt()
        self._check_drivers(arm, gripper, tactile)

    def _await_drivers(self):
        """At the start of a goal: a driver that was just (re)started may still be connecting; wait up to
        ``driver_start_timeout`` s for all three, then refuse the goal naming the one that is not alive."""
        deadline = self.clock.now() + self.s.driver_start_timeout
        while True:
            try:
                self._check_drivers()
                return
            except DriverLost:
                if self.clock.now() >= deadline:
                    raise
            self._check_preempt()
            self.clock.sleep(5 * POLL_PERIOD)

    def _check_drivers(self, arm=True, gripper=True, tactile=True):
        for name, device, wanted in (('arm', self.arm, arm), ('gripper', self.gripper, gripper),
                                     ('tactile', self.detector, tactile)):
            if not wanted:
                continue
            text = device.health()
            if text:
                where = ('in %s of attempt %d' % (self.phase, self.attempt) if self.phase
                         else 'before the goal started (refused, nothing moved)')
                raise DriverLost(name, '%s lost %s: %s' % (DRIVER_LABELS[name], where, text))

    def _watched(self, call, args, checks):
        """``call(*args)`` in a worker thread, looking at ``checks`` (keywords of `_check`) meanwhile. A call
        that outlives a failed check keeps running; the adapter serialises it with the next one."""
        box = {}
        done = threading.Event()

        def work():
            try:
                box['value'] = call(*args)
            except BaseException as error:  # noqa: B902 - handed over to the goal thread
                box['error'] = error
            finally:
                done.set()
        threading.Thread(target=work, name='driver call', daemon=True).start()
        while not done.wait(POLL_PERIOD):
            self._check(**checks)
        if 'error' in box:
            raise box['error']
        return box.get('value')

    def _gripper(self, call, *args):
        self._check()
        try:
            out = self._watched(call, args, {})
        except GripperError:
            self._check_drivers(arm=False, tactile=False)   # a broken connection: the driver is lost
            raise
        self._check()
        return out

    def _reset_detector(self, target):
        """Reset while the gel is still free, then wait for ``reset_frames`` frames and a valid reference: the
        detector refuses a reference taken from implausible frames (noise, a moving gel) and retakes it, reporting
        0 markers meanwhile; closing on the object without one would make the contact part of the reference."""
        self._watched(self.detector.reset, (), {})
        self.last = None
        seq = -1
        latest = self.detector.latest()
        if latest is not None:
            seq = latest.seq
        deadline = self.clock.now() + self.s.reset_timeout
        seen = 0
        while seen < self.s.reset_frames or self.last is None or not self.last.referenced:
            self._check()
            now = self.clock.now()
            if now >= deadline:
                if seen < self.s.reset_frames:
                    raise DetectorError('only %d of %d rotation_state frames within %.1f s after the detector reset; '
                                        'is the rotation detector running and the GelSight publishing?'
                                        % (seen, self.s.reset_frames, self.s.reset_timeout))
                raise DetectorError('the rotation detector took no valid reference within %.1f s of its reset (%d '
                                    'frames, all with 0 markers): its /diagnostics name the cause; keep the gel free '
                                    'and still, check the GelSight image' % (self.s.reset_timeout, seen))
            frame = self.detector.wait_frame(seq, min(POLL_PERIOD * 5, deadline - now))
            if frame is not None:
                seq = frame.seq
                seen += 1
                # SETTLE and LIFT go on from here: a frame from before the reset (the last grasp's contact, still
                # in the monitor's history) must never end SETTLE or stop a lift.
                self.last = frame

    def _limit(self, target):
        """The angle at which a frame is unstable: the threshold, and while the object is up (LIFT, HOLD) the
        threshold less ``success_margin``, so that both the stop and the verdict "stable" allow for the reading's
        residual error (a held twist read low)."""
        if self.phase in ('LIFT', 'HOLD'):
            return target.rotation_threshold - min(self.s.success_margin, 0.5 * target.rotation_threshold)
        return target.rotation_threshold

    def _is_unstable(self, frame, target):
        return abs(frame.angle) >= self._limit(target) and (frame.state == ROTATING or frame.unstable)

    def _observe(self, frame, target, publish=True):
        """Record a frame; raise _Unstable when it says so."""
        self.last = frame
        if frame.state != NO_CONTACT and abs(frame.angle) > abs(self.peak):
            self.peak = frame.angle
        if publish:
            self._feedback()
        self._watch_contact(frame)
        if self._is_unstable(frame, target):
            self.arm.stop()
            self.marginal = self.phase == 'HOLD' and abs(frame.angle) < target.rotation_threshold
            self.log('info', 'unstable in %s of attempt %d: %s %.2f deg%s' % (
                self.phase, self.attempt, 'ROTATING' if frame.state == ROTATING else 'state %d' % frame.state,
                math.degrees(frame.angle), ' (held within success_margin %.2f deg of the threshold)'
                % math.degrees(self.s.success_margin) if self.marginal else ''))
            raise _Unstable()
        if self.predict and self.phase == 'LIFT' and frame.state != NO_CONTACT:
            predicted = self._predicted(frame, target)
            if predicted is not None and abs(predicted) >= self._limit(target):
                self.arm.stop()
                self.predict = False
                self.log('info', 'attempt %d: the turn rate predicts %.2f deg in %.2f s (now %.2f deg): stopping the '
                         'lift before the crossing'
                         % (self.attempt, math.degrees(predicted), self.s.stop_lead, math.degrees(frame.angle)))
                raise _PredictedStop()

    def _watch_contact(self, frame):
        """Raises ContactLost when the contact has been lost (or gone) for contact_loss_time while the object is up;
        the goal then ends as after a fault: the object lowered back to the table, the gripper opened."""
        lost = frame.state in (LOSING_CONTACT, NO_CONTACT) and frame.referenced
        if not lost or self.phase not in ('LIFT', 'HOLD'):
            self.loss_since = None
            return
        if self.loss_since is None:
            self.loss_since = frame.time
        if frame.time - self.loss_since < self.s.contact_loss_time:
            return
        self.arm.stop()
        height = self._height()
        raise ContactLost(
            'contact lost in %s of attempt %d: the tactile sensor reports %s for %.2f s (contact_loss_time %.2f s)%s; '
            'the object slides out of the fingers, not rotating: grasp with more force (force %.1f N) or check the '
            'grasp is on the object' % (
                self.phase, self.attempt, 'LOSING_CONTACT' if frame.state == LOSING_CONTACT else 'NO_CONTACT',
                frame.time - self.loss_since, self.s.contact_loss_time,
                ', %.0f mm up' % (1000 * height) if height is not None else '', self.s.force))

    def _predicted(self, frame, target):
        """The angle stop_lead s ahead from the turn rate of the last frames (None: too few, or not turning away
        past half the threshold)."""
        self.track.append((frame.time, frame.angle))
        self.track = [p for p in self.track[-PREDICT_FRAMES:] if p[0] >= frame.time - PREDICT_SPAN]
        if len(self.track) < 3:
            return None
        t = np.array([p[0] for p in self.track])
        a = np.array([p[1] for p in self.track])
        if t[-1] - t[0] <= 1e-6:
            return None
        rate = float(np.polyfit(t - t[-1], a, 1)[0])
        if rate * frame.angle <= 0 or abs(frame.angle) < 0.5 * target.rotation_threshold:
            return None
        return frame.angle + rate * self.s.stop_lead

    def _settle(self, target):
        deadline = self.clock.now() + self.s.settle_timeout
        seq = self.last.seq if self.last is not None else -1
        while True:
            self._check()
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
        """Wait up to ``timeout`` for a frame while the object is up and act on it (instability). A blackout is the
        detector's health (``blackout_timeout``), looked at by every wait's `_check`."""
        seq = self.last.seq if self.last is not None else -1
        frame = self.detector.wait_frame(seq, timeout)
        if frame is not None:
            self._observe(frame, target)

    def _hold(self, duration, target):
        end = self.clock.now() + duration
        while True:
            self._check()
            now = self.clock.now()
            if now >= end:
                return
            self._watch_once(target, min(POLL_PERIOD, end - now))

    def _move(self, pose, speed, watch=None, safing=False):
        """Move along a straight line and wait for it; with ``watch`` (the target) watch the tactile frames.
        ``safing``: the lowering after a fault, which looks only at the arm (not at preemption or the others)."""
        checks = dict(preempt=False, gripper=False, tactile=False) if safing else {}
        try:
            return self._follow(pose, speed, watch, checks)
        except _PredictedStop:
            pass
        # Stopped before the crossing: unstable if it crosses now; else creep_distance on at creep_factor x the
        # speed (a crossing then comes slowly: a small overshoot), and the rest of the way at the speed.
        self._hold(self.s.judge_time, watch)
        here = np.asarray(self.arm.current_pose(), dtype=float)
        goal = np.asarray(pose, dtype=float)
        way = goal[:3, 3] - here[:3, 3]
        distance = float(np.linalg.norm(way))
        if distance > self.s.creep_distance:
            near = goal.copy()
            near[:3, 3] = here[:3, 3] + way * (self.s.creep_distance / distance)
            self._follow(near, speed * self.s.creep_factor, watch, checks)
            return self._follow(goal, speed, watch, checks)
        return self._follow(goal, speed * self.s.creep_factor, watch, checks)

    def _follow(self, pose, speed, watch, checks):
        try:
            motion = self.arm.move_line(pose, speed)
        except ArmError:
            self._check_drivers(gripper=False, tactile=False)   # a lost driver is what to report
            raise
        while True:
            try:
                self._check(**checks)
            except (Preempted, DriverLost):
                self.arm.stop()
                raise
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
        call = self.gripper.release if self.closed else self.gripper.open
        self._watched(call, (self.s.open_width,), dict(preempt=False, arm=False, tactile=False))

    def _height(self):
        """m the tool is above this attempt's grasp pose, from the arm's last known joints (None: unknown)."""
        pose = self.arm.last_pose()
        if pose is None or self.grasp is None:
            return None
        return float(np.asarray(pose)[2, 3] - self.grasp[2, 3])

    def _held_up(self):
        """The fingers may hold the object above the table (what the arm did, not the phase)."""
        if not self.closed or self.grasp is None:
            return False
        height = self._height()
        if height is None:
            return self.lift_started
        return height > self.s.placed_tolerance

    # ---- safety ---------------------------------------------------------------------------------------------

    def _make_safe(self):
        """Stop, lower what is held up, open. Returns a suffix for the message (what was done or could not be)."""
        notes = []
        arm_lost, gripper_lost = self.arm.health(), self.gripper.health()
        try:
            self.arm.stop()
        except Exception as error:  # noqa: B902 - keep going: lowering and opening matter more
            self._unexpected('the arm stop', error)
            notes.append('arm stop failed: %s' % error)
        height = self._height()
        held_up = self._held_up()
        # With the arm alive a closed grip is always lowered to the grasp height first, however little it rose.
        if held_up or (self.closed and not arm_lost and height is not None and height > LOWER_ABOVE):
            up = 'the object %s up' % ('%.0f mm' % (1000 * height) if height is not None else 'possibly')
            if arm_lost:
                notes.append('%s and the arm driver lost: the gripper keeps holding it (restart the arm driver, then '
                             'lower it)' % up)
                return '; ' + '; '.join(notes)
            try:
                self.phase = 'PLACE'
                self._feedback()
                self._move(self.grasp, self.s.place_speed, safing=True)
                self.lift_started = False
                notes.append('object lowered back to the table')
            except Exception as error:  # noqa: B902
                self._unexpected('lowering the object', error)
                if self._held_up():
                    now = self._height()
                    notes.append('could not lower the object (%s); the object %s up: the gripper keeps holding it'
                                 % (error, '%.0f mm' % (1000 * now) if now is not None else 'possibly'))
                    return '; ' + '; '.join(notes)
                notes.append('object lowered back to the table (%s at the end)' % error)
        if gripper_lost:
            notes.append('gripper not opened: its driver is lost (%s)%s' % (
                gripper_lost, '; it keeps the object on the table between its fingers' if self.closed else ''))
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
            self._unexpected('opening the gripper', error)
            notes.append('could not open the gripper: %s' % error)
        return '; ' + '; '.join(notes) if notes else ''

    def _unexpected(self, what, error):
        """Logs the traceback of an error that is no driver's own (a bug, not a fault), as actionlib does."""
        if not isinstance(error, RegraspError):
            self.log('error', 'traceback of the unexpected error in %s:\n%s' % (what, traceback.format_exc()))
