"""The attempt / episode logic with a fake clock, arm, gripper and detector: every path, no ROS, fast."""
import math
import threading
import time
import unittest

import numpy as np

from regrasp_actions import episode as ep
from regrasp_actions import geometry

FRAME = 0.04          # s, 25 fps
CENTRE = (0.49, 0.13, 0.3379)
TCP = 0.15
LOSS_TIMEOUT = 0.5    # s after a driver's loss until its adapter's health() says so (the ROS adapters' default)


class Liveness(object):
    """A driver that can be lost: ``lose()`` at the clock's time, ``health()`` says so LOSS_TIMEOUT later."""

    def __init__(self, clock, name):
        self.clock, self.name, self.lost_at = clock, name, None
        self.broken = False   # a call found the connection broken: the adapter knows at once

    def lose(self):
        if self.lost_at is None:
            self.lost_at = self.clock.t

    @property
    def dead(self):
        return self.lost_at is not None

    def health(self):
        if self.broken:
            return 'the connection broke (fake)'
        if self.lost_at is not None and self.clock.t - self.lost_at >= LOSS_TIMEOUT:
            return 'no %s for %.2f s (fake)' % (self.name, self.clock.t - self.lost_at)
        return ''


class FakeClock(object):
    def __init__(self):
        self.t = 100.0

    def now(self):
        return self.t

    def sleep(self, dt):
        self.t += dt


class FakeMotion(object):
    def __init__(self, arm, start, goal, speed, abort_at):
        self.arm, self.start, self.goal = arm, start.copy(), goal.copy()
        self.t0 = arm.clock.t
        distance = float(np.linalg.norm(goal[:3, 3] - start[:3, 3]))
        self.duration = max(0.05, distance / speed)
        self.abort_at = abort_at
        self.result = None

    def pose_at(self, t):
        f = min(1.0, max(0.0, (t - self.t0) / self.duration))
        if self.abort_at is not None:
            f = min(f, self.abort_at)
        pose = self.goal.copy()
        pose[:3, 3] = self.start[:3, 3] + f * (self.goal[:3, 3] - self.start[:3, 3])
        return pose, f

    def poll(self):
        self.arm.update()
        return self.result


class FakeArm(object):
    """Moves tool0 along straight lines in time; can abort a motion halfway or refuse to move."""

    def __init__(self, clock):
        self.clock = clock
        self.live = Liveness(clock, 'joint states')
        self.pose = np.eye(4)
        self.pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
        self.pose[:3, 3] = (0.49, 0.13, 0.49)
        self.motion = None
        self.abort_next = False      # the next motion aborts halfway
        self.refuse_after = None     # motions after this many raise ArmError
        self.motions = 0
        self.stops = []              # (time, tcp z) at each stop while moving

    def update(self):
        m = self.motion
        if m is None or self.live.dead:
            return
        pose, f = m.pose_at(self.clock.t)
        self.pose = pose
        if m.abort_at is not None and f >= m.abort_at:
            m.result = 'PATH_TOLERANCE_VIOLATED (fake)'
            self.motion = None
        elif f >= 1.0:
            m.result = ''
            self.motion = None

    def current_pose(self):
        self.update()
        if self.live.health():
            raise ep.ArmError('joint states are stale (fake)')
        return self.pose.copy()

    def last_pose(self):
        self.update()
        return self.pose.copy()

    def health(self):
        return self.live.health()

    def move_line(self, pose, speed):
        self.update()
        self.motions += 1
        if self.refuse_after is not None and self.motions > self.refuse_after:
            raise ep.ArmError('fake arm refuses to move')
        abort_at = None
        if self.abort_next:
            self.abort_next, abort_at = False, 0.5
        self.motion = FakeMotion(self, self.pose, np.asarray(pose), speed, abort_at)
        return self.motion

    def stop(self):
        self.update()
        if self.motion is not None and not self.live.dead:
            self.stops.append((self.clock.t, self.tcp_z()))
            self.motion.result = 'stopped'
            self.motion = None

    def tcp_z(self):
        return float(geometry.tcp_position(self.pose, TCP)[2])


class FakeGripper(object):
    def __init__(self, clock, arm):
        self.clock, self.arm = clock, arm
        self.live = Liveness(clock, 'gripper status')
        self.calls = []              # names of the calls that reached the gripper
        self.width = 100.0
        self.holding = False
        self.fail_next = None        # name of the next call that fails
        self.nothing = False         # nothing between the fingers
        self.release_z = []          # tcp z whenever a held object is released
        self.holding_since = None

    def _call(self, name, duration=0.3):
        if self.live.dead:
            self.live.broken = True
            raise ep.GripperError('wsg_50_driver %s: transport error (fake: the driver is gone)' % name)
        self.calls.append(name)
        self.clock.t += duration
        if self.fail_next == name:
            self.fail_next = None
            raise ep.GripperError('wsg_50_driver %s failed: error 18 (E_CMD_FAILED)' % name)

    def open(self, width):
        self._call('move')
        if self.holding:
            self.release_z.append(self.arm.tcp_z())
        self.holding, self.width = False, width

    def release(self, width):
        self._call('release')
        if self.holding:
            self.release_z.append(self.arm.tcp_z())
        self.holding, self.width = False, width

    def grasp(self, force):
        self._call('grasp')
        if self.nothing:
            self.width = 0.0
            return False, 'width 0.0 mm, force 0.0 N'
        self.holding, self.width = True, 30.0
        self.holding_since = self.clock.t
        return True, 'width 30.0 mm, force %.1f N' % force

    def is_holding(self):
        return self.holding

    def health(self):
        return self.live.health()

    def ack(self):
        pass

    def stop(self):
        pass


class FakeDetector(object):
    """Frames at 25 Hz from a scripted world: the angle is slope * (cog - s) * sign once lifted N frames."""

    def __init__(self, clock, arm, gripper, cog=0.0, slope=2.5, onset_frames=5, sensor_sign=1, blackout_at=None,
                 never_stable=False, ramp=0.0, lose_contact_at=None, loss_frames=None):
        self.clock, self.arm, self.gripper = clock, arm, gripper
        self.cog, self.slope, self.onset_frames, self.sensor_sign = cog, slope, onset_frames, sensor_sign
        self.blackout_at = blackout_at     # lift (m) from which no frames come
        self.never_stable = never_stable
        self.ramp = ramp                   # m of lift over which the angle grows to its full value (0: a step)
        self.lose_contact_at = lose_contact_at  # m of lift from which the contact is lost (LOSING_CONTACT) ...
        self.loss_frames = loss_frames          # ... for this many frames (None: for good)
        self.lost_frames = 0
        self.seq = 0
        self.last_time = clock.t
        self.frames = []
        self.resets = 0
        self.contact_z = None
        self.lift_frames = 0
        self.live = Liveness(clock, 'rotation_state')
        self.blackout_timeout = 0.5

    def health(self):
        # As RotationMonitor: frames that stop coming (a blackout) for blackout_timeout are a lost stream.
        if self._blacked_out() and self.frames and self.clock.t - self.frames[-1].time > self.blackout_timeout:
            return 'tactile blackout: no rotation_state for %.2f s (fake)' % (self.clock.t - self.frames[-1].time)
        return self.live.health()

    def reset(self):
        self.resets += 1
        self.lift_frames = 0
        self.contact_z = None

    def latest(self):
        return self.frames[-1] if self.frames else None

    def _make(self, t):
        self.arm.clock.t = t
        self.arm.update()
        self.seq += 1
        state, angle = ep.NO_CONTACT, 0.0
        if self.gripper.holding:
            if self.contact_z is None:
                self.contact_z = self.arm.tcp_z()
            contact_frames = (t - self.gripper.holding_since) / FRAME
            state = ep.CONTACT if contact_frames < 3 or self.never_stable else ep.STABLE
            if self.arm.tcp_z() - self.contact_z > 0.001:
                self.lift_frames += 1
            if self.lift_frames >= self.onset_frames:
                s = geometry.grasp_offset_of(self.arm.pose, CENTRE, (0, 0, 0, 1), TCP)
                angle = self.sensor_sign * self.slope * (self.cog - s)
                if self.ramp > 0:
                    angle *= min(1.0, (self.arm.tcp_z() - self.contact_z) / self.ramp)
                if abs(angle) > 0.005:
                    state = ep.ROTATING
            lifted = self.arm.tcp_z() - self.contact_z
            if self.lose_contact_at is not None and lifted >= self.lose_contact_at and (
                    self.loss_frames is None or self.lost_frames < self.loss_frames):
                self.lost_frames += 1
                state = ep.LOSING_CONTACT
        else:
            self.contact_z = None
            self.lift_frames = 0
        frame = ep.Frame(self.seq, t, state, state == ep.ROTATING and abs(angle) >= math.radians(5), angle)
        self.frames.append(frame)
        return frame

    def _blacked_out(self):
        if self.live.dead:
            return True
        return (self.blackout_at is not None and self.contact_z is not None
                and self.arm.tcp_z() - self.contact_z >= self.blackout_at)

    def wait_frame(self, after, timeout):
        if self.frames and self.frames[-1].seq > after:
            return self.frames[-1]
        t_next = self.last_time + FRAME
        if t_next < self.clock.t:
            t_next = self.clock.t
        if t_next <= self.clock.t + timeout + 1e-12:
            self.last_time = t_next
            self.clock.t = t_next
            self.arm.update()
            if self._blacked_out():
                return None
            return self._make(t_next)
        self.clock.t += timeout
        return None


def settings(**kw):
    base = dict(first_hold=3.0, final_hold=5.0)
    base.update(kw)
    return ep.Settings(**base)


class Rig(object):
    def __init__(self, sign=1, preempt_phase=None, preempt_after_frames=0, **detector):
        self.clock = FakeClock()
        self.arm = FakeArm(self.clock)
        self.gripper = FakeGripper(self.clock, self.arm)
        self.detector = FakeDetector(self.clock, self.arm, self.gripper, sensor_sign=sign, **detector)
        self.feedback = []
        self.logs = []
        self.preempt_phase = preempt_phase
        self.preempt_after_frames = preempt_after_frames
        self.sign = sign
        self.lose = None          # (driver, phase): that driver is lost when the phase is first entered
        self.lost_at = None

    def _on_feedback(self, fb):
        self.feedback.append(fb)
        if self.lose is not None and self.lost_at is None and fb.phase == self.lose[1]:
            self.lost_at = self.clock.t
            {'arm': self.arm, 'gripper': self.gripper, 'tactile': self.detector}[self.lose[0]].live.lose()

    def noticed_after(self):
        """s from the loss to the episode's first 'making the robot safe' log."""
        return next(t for level, text, t in self.logs if 'making the robot safe' in text) - self.lost_at

    def preempt(self):
        if self.preempt_phase is None:
            return False
        count = sum(1 for f in self.feedback if f.phase == self.preempt_phase)
        return count > self.preempt_after_frames

    def run(self, s=None, length=0.25, max_attempts=5, direction_sign=None):
        s = s or settings()
        e = ep.RegraspEpisode(s, self.arm, self.gripper, self.detector, self.clock, self.preempt,
                              self._on_feedback, lambda level, text: self.logs.append((level, text, self.clock.t)))
        sign = direction_sign or (lambda grasp, axis: self.sign)
        target = ep.Target(CENTRE, (0.0, 0.0, 0.0, 1.0), length, math.radians(5.0), max_attempts, sign)
        self.start = self.clock.t
        return e.run(target)

    def grasp_z(self):
        return CENTRE[2]

    def phases(self):
        out = []
        for f in self.feedback:
            if not out or out[-1] != f.phase:
                out.append(f.phase)
        return out


class SettingsTest(unittest.TestCase):

    def test_defaults_are_valid_and_bad_values_named(self):
        ep.Settings().validate()
        for kw, name in ((dict(lift_speed=0.0), 'lift_speed'), (dict(policy='magic'), 'policy'),
                         (dict(max_attempts=0), 'max_attempts'), (dict(open_width=200.0), 'open_width'),
                         (dict(first_hold=-1.0), 'first_hold'), (dict(contact_loss_time=-0.1), 'contact_loss_time')):
            with self.assertRaises(ValueError) as ctx:
                ep.Settings(**kw).validate()
            self.assertIn(name, str(ctx.exception))


class EpisodeTest(unittest.TestCase):

    def test_stable_grasp_succeeds_in_one_attempt_and_keeps_holding(self):
        rig = Rig(cog=0.0)
        out = rig.run()
        self.assertEqual(out.status, ep.SUCCEEDED, out.message)
        self.assertEqual(out.offsets, [0.0])
        self.assertEqual(len(out.angles), 1)
        self.assertTrue(rig.gripper.holding)
        self.assertAlmostEqual(rig.arm.tcp_z(), rig.grasp_z() + 0.08, places=6)
        self.assertEqual(rig.phases(), ['APPROACH', 'DESCEND', 'CLOSE', 'SETTLE', 'LIFT', 'HOLD', 'LIFT', 'HOLD'])
        self.assertEqual(rig.detector.resets, 1)
        # 3 s + 5 s of holds, lifts at 2 cm/s, approach and descent.
        self.assertGreater(rig.clock.t - rig.start, 3.0 + 5.0 + 0.08 / 0.02)

    def test_frames_from_before_the_reset_neither_end_settle_nor_stop_the_lift(self):
        # Issue 12's fault matrix: the goal after a faulted one found the last grasp's STABLE / ROTATING frames still
        # in the monitor's history (RotationMonitor hands out the oldest frame not seen yet, from the last 100)
        # and SETTLE ended on them before the gel touched: the lift began before stable contact (a false stable)
        # or stopped at once (a spurious rotation).
        rig = Rig(cog=0.0)
        stale = [ep.Frame(i + 1, rig.clock.t, ep.ROTATING, True, math.radians(7.5)) for i in range(20)]
        rig.detector.frames.extend(stale)
        rig.detector.seq = len(stale)

        def oldest_after(after, timeout, newest=rig.detector.wait_frame):
            older = [f for f in rig.detector.frames[-100:] if f.seq > after]
            return older[0] if older else newest(after, timeout)
        rig.detector.wait_frame = oldest_after
        out = rig.run()
        self.assertEqual(out.status, ep.SUCCEEDED, out.message)
        self.assertEqual(out.attempts, 1, out.message)
        self.assertFalse(any('unstable' in text for _, text, _ in rig.logs), rig.logs)

    def test_closing_waits_for_a_valid_reference_after_the_reset(self):
        # The detector refuses a reference from noisy frames and retakes it (0 markers meanwhile): the gripper must
        # not close before it has one, and the goal aborts, before closing, when none comes.
        for refused, ok in ((20, True), (10 ** 6, False)):
            with self.subTest(refused=refused):
                rig = Rig(cog=0.0)
                made = rig.detector._make

                def make(t, made=made, state={'after_reset': 0}):
                    frame = made(t)
                    if rig.detector.resets and not rig.gripper.holding:
                        state['after_reset'] += 1
                        frame.referenced = state['after_reset'] > refused
                    return frame
                rig.detector._make = make
                out = rig.run(settings(first_hold=1.0, final_hold=1.0))
                if ok:
                    self.assertEqual(out.status, ep.SUCCEEDED, out.message)
                    grasp_frame = next(f for f in rig.detector.frames if f.time >= rig.gripper.holding_since)
                    self.assertGreater(grasp_frame.seq, 20)
                else:
                    self.assertEqual(out.status, ep.ABORTED)
                    self.assertIn('no valid reference', out.message)
                    self.assertNotIn('grasp', rig.gripper.calls)

    def test_unstable_grasp_stops_within_a_frame_places_back_and_regrasps_towards_the_cog(self):
        rig = Rig(cog=0.04)
        out = rig.run()
        self.assertEqual(out.status, ep.SUCCEEDED, out.message)
        self.assertEqual(out.attempts, 2)
        self.assertGreater(out.offsets[1], 0.01)
        self.assertGreater(out.angles[0], math.radians(5.0))
        first_unstable = next(f for f in rig.detector.frames if f.unstable)
        stop_time, stop_z = rig.arm.stops[0]
        self.assertLessEqual(stop_time - first_unstable.time, 1e-9)
        # Placed back at the grasp height before letting go.
        self.assertAlmostEqual(rig.gripper.release_z[0], rig.grasp_z(), places=6)
        self.assertIn('PLACE', rig.phases())
        self.assertEqual(rig.detector.resets, 2)

    def test_a_predicted_crossing_stops_the_lift_before_the_threshold(self):
        # The angle ramps to 2.5 * 0.06 rad = 8.6 deg over 1 cm of lift: 17 deg/s at 2 cm/s. Stopped on the
        # frame past 4.5 deg (the threshold less success_margin) it would stop up to a frame late; the turn rate
        # stops it before.
        limit = math.radians(5.0 - 0.5)
        for lead, early in ((0.1, True), (0.0, False)):
            with self.subTest(stop_lead=lead):
                rig = Rig(cog=0.06, ramp=0.01, onset_frames=1)
                out = rig.run(settings(stop_lead=lead), max_attempts=1)
                self.assertEqual(out.status, ep.ABORTED)
                stop_time, stop_z = rig.arm.stops[0]
                seen = [f for f in rig.detector.frames if f.time <= stop_time and f.state != ep.NO_CONTACT]
                if early:
                    self.assertLess(abs(seen[-1].angle), limit, 'stopped only after the crossing')
                    self.assertTrue(any('predicts' in text for _, text, _ in rig.logs), rig.logs)
                else:
                    self.assertGreaterEqual(abs(seen[-1].angle), limit)

    def test_a_predicted_stop_that_does_not_cross_creeps_on_and_holds(self):
        # An elastic twist settling at 4.3 deg (below the threshold) while it ramps fast: the prediction stops
        # the lift, nothing crosses within judge_time, the lift goes on slower and the grasp holds.
        rig = Rig(cog=0.03, ramp=0.004, onset_frames=1)
        out = rig.run(settings(first_hold=1.0, final_hold=1.0))
        self.assertEqual(out.status, ep.SUCCEEDED, out.message)
        self.assertEqual(out.attempts, 1)
        self.assertTrue(any('predicts' in text for _, text, _ in rig.logs), rig.logs)
        self.assertEqual(len(rig.arm.stops), 1)
        self.assertAlmostEqual(rig.arm.tcp_z(), rig.grasp_z() + 0.08, places=6)

    def test_noise_below_half_the_threshold_never_predicts(self):
        rig = Rig(cog=0.0)
        made = rig.detector._make

        def noisy(t, made=made, rng=np.random.default_rng(3)):
            frame = made(t)
            if frame.state != ep.NO_CONTACT:
                frame.angle = float(rng.normal(0.0, math.radians(0.8)))
            return frame
        rig.detector._make = noisy
        out = rig.run(settings(first_hold=1.0, final_hold=1.0))
        self.assertEqual(out.status, ep.SUCCEEDED, out.message)
        self.assertFalse(rig.arm.stops)

    def test_a_hold_within_the_success_margin_of_the_threshold_is_not_stable(self):
        # Held at 4.69 deg: stable without a margin; with 0.5 deg unstable, placed back, regrasped towards the
        # centre of gravity, and its angle handed to the policy with its size (not censored).
        for margin, attempts in ((0.0, 1), (math.radians(0.5), 2)):
            with self.subTest(margin=margin):
                rig = Rig(cog=0.0327, slope=2.5, onset_frames=80)   # the twist shows in the first HOLD
                out = rig.run(settings(success_margin=margin, stop_lead=0.0))
                self.assertEqual(out.status, ep.SUCCEEDED, out.message)
                self.assertEqual(out.attempts, attempts)
                if attempts == 2:
                    self.assertAlmostEqual(math.degrees(out.angles[0]), 4.69, delta=0.05)
                    self.assertGreater(out.offsets[1], 0.0)
                    self.assertTrue(any('success_margin' in text for _, text, _ in rig.logs), rig.logs)
                    self.assertEqual(rig.gripper.release_z[0], rig.grasp_z())

    def test_sensor_facing_the_other_way_still_moves_towards_the_cog(self):
        rig = Rig(cog=-0.04, sign=-1)
        out = rig.run()
        self.assertEqual(out.status, ep.SUCCEEDED, out.message)
        self.assertLess(out.offsets[1], -0.01)
        self.assertLess(out.angles[0], 0.0)   # axis-signed: the centre of gravity on the -axis side

    def test_paper_policy_takes_its_04_L_step(self):
        rig = Rig(cog=0.09, slope=2.5)
        out = rig.run(settings(policy='paper'), max_attempts=2)
        self.assertAlmostEqual(out.offsets[1], 0.4 * 0.25)

    def test_max_attempts_ends_aborted_with_the_object_released(self):
        rig = Rig(cog=0.08)
        out = rig.run(max_attempts=1)
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('max_attempts', out.message)
        self.assertEqual(out.attempts, 1)
        self.assertFalse(rig.gripper.holding)

    def test_preempt_mid_lift_lowers_and_opens(self):
        rig = Rig(cog=0.0, preempt_phase='LIFT', preempt_after_frames=10)
        out = rig.run()
        self.assertEqual(out.status, ep.PREEMPTED)
        self.assertIn('LIFT', out.message)
        self.assertFalse(rig.gripper.holding)
        self.assertAlmostEqual(rig.gripper.release_z[-1], rig.grasp_z(), places=6)
        self.assertEqual(out.attempts, 1)

    def test_preempt_before_closing_opens_without_lowering(self):
        rig = Rig(cog=0.0, preempt_phase='DESCEND')
        out = rig.run()
        self.assertEqual(out.status, ep.PREEMPTED)
        self.assertFalse(rig.gripper.holding)
        self.assertEqual(rig.gripper.release_z, [])

    def test_failing_grasp_call_aborts_with_the_driver_code_and_opens(self):
        rig = Rig(cog=0.0)
        rig.gripper.fail_next = 'grasp'
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('error 18', out.message)
        self.assertIn('gripper open', out.message)
        self.assertFalse(rig.gripper.holding)

    def test_failing_open_after_a_fault_is_acknowledged_and_retried(self):
        rig = Rig(cog=0.0)
        rig.gripper.fail_next = 'grasp'
        acks = []
        rig.gripper.ack = lambda: (acks.append(1), setattr(rig.gripper, 'fail_next', None))
        original = rig.gripper.release

        def release_failing_once(width, state={'n': 0}):
            state['n'] += 1
            if state['n'] == 1:
                raise ep.GripperError('release failed: error 18')
            original(width)
        rig.gripper.release = release_failing_once
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertEqual(len(acks), 1)
        self.assertIn('gripper open', out.message)

    def test_nothing_between_the_fingers_aborts(self):
        rig = Rig(cog=0.0)
        rig.gripper.nothing = True
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('found nothing', out.message)

    def test_arm_abort_mid_lift_lowers_the_object_and_opens(self):
        rig = Rig(cog=0.0)
        original = rig.arm.move_line

        def move_line(pose, speed):
            if rig.feedback and rig.feedback[-1].phase == 'LIFT':
                rig.arm.abort_next = True
            return original(pose, speed)
        rig.arm.move_line = move_line
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('PATH_TOLERANCE_VIOLATED', out.message)
        self.assertIn('object lowered', out.message)
        self.assertAlmostEqual(rig.gripper.release_z[-1], rig.grasp_z(), places=6)
        self.assertFalse(rig.gripper.holding)

    def test_arm_that_cannot_lower_keeps_holding(self):
        rig = Rig(cog=0.0, blackout_at=0.01)
        rig.arm.refuse_after = 3   # approach, descend, lift; the lowering is refused
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('keeps holding', out.message)
        self.assertTrue(rig.gripper.holding)

    def test_blackout_while_up_aborts_lowers_and_opens(self):
        rig = Rig(cog=0.0, blackout_at=0.01)
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('blackout', out.message)
        self.assertAlmostEqual(rig.gripper.release_z[-1], rig.grasp_z(), places=6)
        stop_time, _ = rig.arm.stops[0]
        last = rig.detector.frames[-1].time
        self.assertLess(stop_time - last, 0.5 + 0.02)
        self.assertGreaterEqual(stop_time - last, 0.5)

    def test_a_contact_lost_while_up_stops_lowers_opens_and_aborts(self):
        rig = Rig(cog=0.0, lose_contact_at=0.01)
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED, out.message)
        self.assertIn('contact lost in LIFT of attempt 1', out.message)
        self.assertIn('more force', out.message)
        self.assertIn('object lowered', out.message)
        self.assertEqual(out.attempts, 1)
        self.assertAlmostEqual(rig.gripper.release_z[-1], rig.grasp_z(), places=6)
        self.assertFalse(rig.gripper.holding)
        # The stop comes contact_loss_time after the first such frame, within a frame.
        first = next(f.time for f in rig.detector.frames if f.state == ep.LOSING_CONTACT)
        stop_time, stop_z = rig.arm.stops[0]
        self.assertGreaterEqual(stop_time - first, 0.2 - 1e-9)
        self.assertLess(stop_time - first, 0.2 + FRAME + 1e-9)
        self.assertLess(stop_z, rig.grasp_z() + 0.05)

    def test_a_short_dip_of_the_contact_is_ignored(self):
        for phase_lift in (0.01, 0.055):   # in the lift, and in the extra lift after the first hold
            rig = Rig(cog=0.0, lose_contact_at=phase_lift, loss_frames=4)   # 0.16 s < contact_loss_time
            out = rig.run()
            self.assertEqual(out.status, ep.SUCCEEDED, out.message)
            self.assertEqual(rig.detector.lost_frames, 4)
            self.assertTrue(rig.gripper.holding)

    def test_a_contact_lost_on_the_table_is_left_to_settle(self):
        # Before the lift a lost contact is the grasp settling (or the settle timeout's to judge), never a stop.
        rig = Rig(cog=0.0, lose_contact_at=-1.0, loss_frames=6)
        out = rig.run()
        self.assertEqual(out.status, ep.SUCCEEDED, out.message)

    def test_no_stable_contact_times_out(self):
        rig = Rig(cog=0.0, never_stable=True)
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('no stable contact', out.message)
        self.assertFalse(rig.gripper.holding)

    def test_unknown_direction_aborts_before_moving(self):
        rig = Rig(cog=0.0)

        def no_sign(grasp, axis):
            raise ValueError('no tf')
        out = rig.run(direction_sign=no_sign)
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('no tf', out.message)
        self.assertEqual(rig.arm.motions, 0)
        self.assertEqual(out.attempts, 0)

    def test_holding_at_start_is_refused_without_motion(self):
        rig = Rig(cog=0.0)
        rig.gripper.holding = True
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('holding something', out.message)
        self.assertEqual(rig.arm.motions, 0)
        self.assertTrue(rig.gripper.holding)

    def test_exception_aborts_and_leaves_the_robot_safe(self):
        rig = Rig(cog=0.0)
        original = rig.arm.move_line

        def move_line(pose, speed):
            if rig.feedback and rig.feedback[-1].phase == 'LIFT':
                raise RuntimeError('boom')
            return original(pose, speed)
        rig.arm.move_line = move_line
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('internal error', out.message)
        self.assertIn('boom', out.message)
        self.assertFalse(rig.gripper.holding)
        tracebacks = [text for level, text, _ in rig.logs if 'Traceback' in text]
        self.assertEqual(len(tracebacks), 1, rig.logs)
        self.assertIn("RuntimeError: boom", tracebacks[0])
        self.assertIn('move_line', tracebacks[0])   # the frame that raised

    def test_a_bug_while_making_safe_is_logged_with_its_traceback(self):
        rig = Rig(cog=0.0)
        original = rig.arm.move_line

        def move_line(pose, speed):
            if rig.feedback and rig.feedback[-1].phase == 'LIFT':
                raise ep.ArmError('trajectory aborted')      # a driver's fault: no traceback
            return original(pose, speed)

        def release(width):
            raise KeyError('missing joint')                   # a bug: its traceback is logged
        rig.arm.move_line = move_line
        rig.gripper.release = release
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('trajectory aborted', out.message)
        self.assertIn('could not open the gripper', out.message)
        tracebacks = [text for level, text, _ in rig.logs if 'Traceback' in text]
        self.assertEqual(len(tracebacks), 1, rig.logs)
        self.assertIn('opening the gripper', tracebacks[0])
        self.assertIn("KeyError: 'missing joint'", tracebacks[0])

    def test_feedback_every_frame_while_lifting(self):
        rig = Rig(cog=0.0)
        rig.run(settings(first_hold=1.0, final_hold=1.0))
        lift_and_hold = [f for f in rig.feedback if f.phase in ('LIFT', 'HOLD')]
        watched = [f for f in rig.detector.frames if f.state >= ep.STABLE]
        self.assertGreater(len(lift_and_hold), 0.8 * len(watched))


class DriverLossTest(unittest.TestCase):
    """Each driver lost in each phase of a two-attempt goal (the first attempt unstable): noticed within the
    adapter's timeout plus a poll, the goal aborted naming it, the object never left in the air with the
    gripper open, a lost gripper never commanded, a held-up object kept when the arm is lost."""

    def run_lost(self, driver, phase):
        rig = Rig(cog=0.05)
        rig.lose = (driver, phase)
        out = rig.run(settings(first_hold=1.0, final_hold=1.0))
        self.assertIsNotNone(rig.lost_at, 'phase %s never entered' % phase)
        return rig, out

    def assert_never_dropped(self, rig):
        for z in rig.gripper.release_z:   # the fingers let go of the object only at the table
            self.assertLess(z - rig.grasp_z(), 0.003 + 1e-9)

    def test_every_driver_in_every_phase(self):
        for driver in ('arm', 'gripper', 'tactile'):
            for phase in ep.PHASES:
                with self.subTest(driver=driver, phase=phase):
                    rig, out = self.run_lost(driver, phase)
                    self.assertEqual(out.status, ep.ABORTED, out.message)
                    # Noticed in the phase of the loss or the next one (CLOSE lasts less than the timeout).
                    self.assertIn('%s lost in ' % ep.DRIVER_LABELS[driver], out.message)
                    self.assertLessEqual(rig.noticed_after(), LOSS_TIMEOUT + 2 * FRAME + 1e-6)
                    self.assert_never_dropped(rig)
                    up = rig.arm.tcp_z() - rig.grasp_z() > 0.003
                    if rig.gripper.holding and up:
                        self.assertEqual(driver, 'arm', 'only a lost arm may leave the object up: %s' % out.message)
                        self.assertIn('keeps holding', out.message)
                    elif driver == 'gripper':
                        self.assertIn('gripper not opened', out.message)
                        self.assertNotIn('could not open', out.message)   # a lost gripper is not commanded
                    else:
                        self.assertFalse(rig.gripper.holding, out.message)
                        self.assertIn('gripper open', out.message)

    def test_arm_lost_before_the_lift_opens_the_gripper_on_the_table(self):
        # The object never left the table: opening is safe, and the message must not claim otherwise.
        for phase in ('CLOSE', 'SETTLE'):
            with self.subTest(phase=phase):
                rig, out = self.run_lost('arm', phase)
                self.assertNotIn('could not lower', out.message)
                self.assertNotIn('keeps holding', out.message)
                self.assertFalse(rig.gripper.holding)
                self.assertAlmostEqual(rig.gripper.release_z[-1], rig.grasp_z(), places=6)

    def test_arm_lost_mid_lift_keeps_holding_and_says_how_high(self):
        rig = Rig(cog=0.0)
        original = rig.arm.move_line

        def move_line(pose, speed):
            motion = original(pose, speed)
            if rig.feedback and rig.feedback[-1].phase == 'LIFT':
                rig.lost_at = rig.clock.t + 1.0
                rig.clock_loss = True
            return motion
        rig.arm.move_line = move_line
        rig.detector_orig = rig.detector.wait_frame

        def wait_frame(after, timeout):
            if getattr(rig, 'clock_loss', False) and rig.clock.t >= rig.lost_at:
                rig.arm.live.lose()
            return rig.detector_orig(after, timeout)
        rig.detector.wait_frame = wait_frame
        out = rig.run()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('arm driver lost in LIFT', out.message)
        self.assertIn('keeps holding', out.message)
        self.assertRegex(out.message, r'the object \d+ mm up')
        self.assertTrue(rig.gripper.holding)
        self.assertGreater(rig.arm.tcp_z() - rig.grasp_z(), 0.015)

    def test_no_success_when_the_gripper_is_lost_in_the_last_hold(self):
        rig = Rig(cog=0.0)
        holds = []

        def on_feedback(fb, original=rig._on_feedback):
            original(fb)
            if fb.phase == 'HOLD' and (not holds or holds[-1] != rig.feedback[-2].phase):
                holds.append(fb.phase)
            if rig.lost_at is None and len(holds) == 2 and fb.phase == 'HOLD':
                rig.lost_at = rig.clock.t
                rig.gripper.live.lose()
        rig._on_feedback = on_feedback
        out = rig.run(settings(first_hold=1.0, final_hold=1.0))
        self.assertEqual(out.status, ep.ABORTED, out.message)
        self.assertFalse(out.success)
        self.assertIn('gripper driver lost in HOLD', out.message)
        self.assertIn('object lowered back to the table', out.message)
        self.assertAlmostEqual(rig.arm.tcp_z(), rig.grasp_z(), places=6)

    def test_a_dead_driver_refuses_the_goal_before_any_motion(self):
        for driver in ('arm', 'gripper', 'tactile'):
            with self.subTest(driver=driver):
                rig = Rig(cog=0.0)
                live = {'arm': rig.arm, 'gripper': rig.gripper, 'tactile': rig.detector}[driver].live
                live.lose()
                rig.clock.t += LOSS_TIMEOUT
                out = rig.run()
                self.assertEqual(out.status, ep.ABORTED)
                self.assertIn('before the goal started', out.message)
                self.assertEqual(rig.arm.motions, 0)
                self.assertEqual(rig.gripper.calls, [])

    def test_a_driver_still_connecting_at_the_start_is_waited_for(self):
        rig = Rig(cog=0.0)
        rig.arm.live.lose()
        rig.clock.t += LOSS_TIMEOUT
        original = rig.clock.sleep

        def sleep(dt):   # the restarted driver connects 1 s into the goal
            original(dt)
            if rig.clock.t >= rig.start + 1.0:
                rig.arm.live.lost_at = None
        rig.clock.sleep = sleep
        out = rig.run(settings(first_hold=1.0, final_hold=1.0))
        self.assertEqual(out.status, ep.SUCCEEDED, out.message)

    def test_a_hung_gripper_call_is_noticed_and_the_gripper_left_alone(self):
        rig = Rig(cog=0.0)
        release = threading.Event()

        def hung_grasp(force):
            rig.lost_at = rig.clock.t
            rig.gripper.live.lose()
            while not release.is_set():      # the fake clock runs on (about in real time) while the call hangs
                rig.clock.t += 0.001
                time.sleep(0.001)
            return True, 'late'
        rig.gripper.grasp = hung_grasp
        try:
            out = rig.run()
        finally:
            release.set()
        self.assertEqual(out.status, ep.ABORTED)
        self.assertIn('gripper driver lost in CLOSE', out.message)
        self.assertIn('gripper not opened', out.message)
        self.assertLessEqual(rig.noticed_after(), LOSS_TIMEOUT + 0.05)

    def test_object_length_outside_the_range_is_refused_before_motion(self):
        for length in (0.0, -0.1, float('nan'), 1e6, 0.01):
            with self.subTest(length=length):
                rig = Rig(cog=0.0)
                out = rig.run(length=length)
                self.assertEqual(out.status, ep.ABORTED)
                self.assertIn('outside [0.02, 1] m', out.message)
                self.assertEqual(rig.arm.motions, 0)
                self.assertEqual(rig.gripper.calls, [])


if __name__ == '__main__':
    unittest.main()
