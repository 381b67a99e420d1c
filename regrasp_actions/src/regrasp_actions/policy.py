"""Where to grasp next along the object's principal axis after an unstable grasp (no ROS).

Offsets ``s`` are metres along the principal axis from the geometric centre, clamped to
[-(L/2 - margin), +(L/2 - margin)]. The first grasp is at s = 0. After an unstable attempt the caller
passes its offset and its *axis-signed* peak angle: positive means the centre of gravity lies on the +axis
side of the grasp (the caller maps the detector's sign with `regrasp_actions.geometry.direction_sign`),
so the next grasp moves towards +. Stability itself is the caller's decision; a policy is only asked after
unstable attempts.

Two policies, selectable by name (`make_policy`):

- `PaperPolicy` ('paper'): the rule of the paper (Sec. "closed-loop control"): first regrasp step 0.4 L in
  the measured direction, later steps L/6; "if the rotation orientation changes during two regrasps ... the
  robot then takes the updated step in the backward direction ... and we further reduce the step size by a
  factor of 0.5", and again at each further flip. Ambiguities resolved here (see `PaperPolicy`).
- `SecantPolicy` ('secant', the default): the measured angle grows with the distance to the centre of
  gravity (the torque m g (c - s)) until the gel slips; it treats angle(s) as a decreasing function whose
  root is the centre of gravity: a model-based or paper-sized first step, then secant steps on the two
  attempts nearest the root, and once the sign has flipped, regula falsi (Illinois) inside the bracket with
  a bisection safeguard. Saturated or inconsistent angles fall back to the paper's steps or to bisection.

Both never propose an offset within ``repeat_tolerance`` of one already rejected, never leave the allowed
range, and return None when no admissible new offset is left (the centre of gravity lies beyond the reach
of the fingers, or between two rejected grasps closer together than twice the tolerance): the caller
should then give up.
"""
import collections
import math

Attempt = collections.namedtuple('Attempt', 'offset angle saturated next_offset rule')
"""One unstable attempt: its offset (m), axis-signed angle (rad), whether it counted as saturated, the offset
proposed after it (None: nothing left) and the rule that chose it ('first', 'secant', 'regula_falsi',
'bisection', 'paper', 'paper_flip', 'model', 'exhausted')."""

POLICIES = ('paper', 'secant')


def censored(peak, threshold, ratio=1.5):
    """True when an unstable attempt's |peak| stayed under ratio x threshold: the lift was stopped as soon as the
    angle crossed the threshold, so its size says nothing of the distance, only its sign tells (next_offset's
    ``saturated``)."""
    return abs(peak) < ratio * threshold


def _sign(value):
    return 1.0 if value > 0 else -1.0


class RegraspPolicy(object):
    """Common part: the allowed range, the history, the no-repeat and clamping safeguards.

    ``length``: object length L (m, > 0). ``margin``: how far the grasp point must stay inside either end
    (m, >= 0, < L/2). ``first_step``: first regrasp step as a fraction of L (paper: 0.4). ``later_step``:
    later steps as a fraction of L (paper: 1/6). ``repeat_tolerance``: offsets closer than this (m) to a
    rejected one count as the same grasp. ``saturation_angle``: |angle| (rad) at or above which an attempt
    counts as saturated (the gel slipped; the angle no longer measures the torque), besides the caller's
    ``saturated`` flag.
    """

    name = 'base'

    def __init__(self, length, margin=0.015, first_step=0.4, later_step=1.0 / 6.0, repeat_tolerance=0.002,
                 saturation_angle=math.radians(20.0)):
        length, margin = float(length), float(margin)
        if not (math.isfinite(length) and length > 0):
            raise ValueError('object length is %r m; it must be > 0' % length)
        if not (math.isfinite(margin) and 0.0 <= margin < length / 2):
            raise ValueError('margin is %r m; it must be in [0, L/2) = [0, %g)' % (margin, length / 2))
        for label, value in (('first_step', first_step), ('later_step', later_step),
                             ('repeat_tolerance', repeat_tolerance), ('saturation_angle', saturation_angle)):
            if not (math.isfinite(float(value)) and float(value) > 0):
                raise ValueError('%s is %r; it must be > 0' % (label, value))
        self.length = length
        self.margin = margin
        self.limit = length / 2 - margin
        self.first_step = float(first_step) * length
        self.later_step = float(later_step) * length
        self.repeat_tolerance = float(repeat_tolerance)
        self.saturation_angle = float(saturation_angle)
        self.history = []

    # Interface ------------------------------------------------------------------------------------------

    def first_offset(self):
        """The first grasp: the geometric centre."""
        return 0.0

    def next_offset(self, offset, signed_angle, saturated=False):
        """Record an unstable attempt at ``offset`` with axis-signed peak angle ``signed_angle`` (rad, != 0).

        Returns the next offset (m, inside the allowed range, not a rejected one), or None when none is left.
        """
        offset, angle = float(offset), float(signed_angle)
        if not math.isfinite(offset):
            raise ValueError('offset is %r; it must be finite' % offset)
        if not math.isfinite(angle) or angle == 0.0:
            raise ValueError('signed_angle is %r; an unstable attempt needs a finite, non-zero angle to say which '
                             'way the centre of gravity lies' % angle)
        saturated = bool(saturated) or abs(angle) >= self.saturation_angle
        self.history.append(Attempt(offset, angle, saturated, None, ''))
        proposal, rule = self._propose()
        if proposal is not None:
            proposal = self.clamp(proposal)
            if self.is_rejected(proposal):
                proposal, rule = None, 'exhausted'
        else:
            rule = 'exhausted'
        self.history[-1] = self.history[-1]._replace(next_offset=proposal, rule=rule)
        return proposal

    def _propose(self):
        """(offset or None, rule name) from self.history; implemented by each policy."""
        raise NotImplementedError

    # Helpers --------------------------------------------------------------------------------------------

    def clamp(self, offset):
        return max(-self.limit, min(self.limit, float(offset)))

    def rejected_offsets(self):
        return [a.offset for a in self.history]

    def is_rejected(self, offset):
        return any(abs(offset - r) < self.repeat_tolerance for r in self.rejected_offsets())

    def _admissible_near(self, candidate, low, high):
        """The offset nearest ``candidate`` in [low, high] (within the allowed range) that is not rejected.

        Searched on a grid of half the repeat tolerance; None when the interval holds no such offset.
        """
        low, high = max(low, -self.limit), min(high, self.limit)
        if low > high:
            return None
        candidate = min(high, max(low, candidate))
        if not self.is_rejected(candidate):
            return candidate
        step = self.repeat_tolerance / 2.0
        count = int(math.ceil((high - low) / step)) + 1
        for k in range(1, count + 1):
            for trial in (candidate + k * step, candidate - k * step):
                if low <= trial <= high and not self.is_rejected(trial):
                    return trial
        return None


class PaperPolicy(RegraspPolicy):
    """The paper's step rule.

    Ambiguities resolved:
    - "reduce the step size by a factor of 0.5" at a flip halves the *later* step size in force (L/6 ->
      L/12 -> L/24 ...; "further" reduces the sequence 0.4 L -> L/6), also when the flip comes right after
      the 0.4 L step (``halve_from='later'``, the default). ``halve_from='last'`` halves the step just taken
      instead (a flip after the 0.4 L step goes back 0.2 L, to the midpoint), and that halved size carries on.
    - Without a flip the step size stays as it is (the paper halves only at flips); the direction is always
      the latest measured one, so after a flip the step is "backward".
    - The paper does not say what to do at the ends; offsets are clamped to the allowed range, and where the
      clamped step would repeat a rejected offset the step is halved (up to 4 times) before giving up.
    """

    name = 'paper'

    def __init__(self, length, margin=0.015, halve_from='later', **kw):
        super(PaperPolicy, self).__init__(length, margin, **kw)
        if halve_from not in ('later', 'last'):
            raise ValueError("halve_from is %r; it must be 'later' or 'last'" % (halve_from,))
        self.halve_from = halve_from
        self.step = self.later_step

    def _propose(self):
        h = self.history
        current = h[-1]
        direction = _sign(current.angle)
        rule = 'paper'
        if len(h) == 1:
            size = self.first_step
            rule = 'first'
        else:
            if _sign(h[-2].angle) != direction:
                taken = abs(current.offset - h[-2].offset)
                base = taken if (self.halve_from == 'last' and len(h) == 2) else self.step
                self.step = 0.5 * base
                rule = 'paper_flip'
            size = self.step
        for _ in range(5):
            candidate = self.clamp(current.offset + direction * size)
            if not self.is_rejected(candidate):
                return candidate, rule
            size *= 0.5
        return None, rule


class SecantPolicy(RegraspPolicy):
    """Safeguarded secant / regula falsi on (offset, axis-signed angle); the root is the centre of gravity.

    - First regrasp: with ``prior_slope`` (rad of angle per m of distance to the centre of gravity) and an
      unsaturated first angle, a Newton step |a| / prior_slope, between ``min_step`` and the paper's 0.4 L;
      with ``prior_slope=None`` or a saturated first angle, the paper's 0.4 L. The default 3 rad/m is m g /
      k_gel for 0.3 kg (the middle of 0.1-0.6 kg household objects) on a gel of 1 N m/rad (the simulated
      GelSight's torsional stiffness: 0.3 kg held 3 cm off its centre of gravity turns 5 degrees). A prior
      that is too steep only shortens the step (the next attempt is on the same side and the secant takes
      over); one too shallow overshoots (the flip brackets the centre of gravity). When the lift is stopped
      at detection the angles hover just above the threshold and this step becomes ~thr/prior, i.e. about
      0.03-0.05 m: a bisection-like step that beats 0.4 L when the centre of gravity lies well inside.
    - A saturated frontier (the caller flags an angle that was censored: the lift stopped as soon as it
      crossed the threshold, so its size says nothing about the distance; or the gel slipped) with
      ``censored_bisection`` (default): the centre of gravity lies between the frontier and the object's end,
      and the next grasp halves that interval (first regrasp included). In tactile_sim's physics with a
      realistic 30-70 ms detection latency this takes 1.99 grasps on average against 2.24 without it and 2.54
      for the paper's rule (300 random objects, regrasp_actions' policy_benchmark model).
    - No flip yet (all angles one sign, the centre of gravity lies beyond the frontier, the attempt nearest
      it): secant through the frontier and the attempt next to it, if both are unsaturated and the slope has
      the right sign (|a| shrinks towards the frontier); the step is at least ``min_step`` and at most
      max(``max_extrapolation`` x the distance between the two attempts, L/6), and at most L/2. Otherwise
      (saturated, wrong-signed or flat) the paper's later step L/6.
    - Once a flip is seen the centre of gravity is bracketed by the innermost positive and negative attempts;
      every later proposal stays inside that bracket, at least max(repeat_tolerance, ``guard`` x width) from
      its ends: regula falsi with the Illinois modification (when the two latest attempts replaced the same
      end, the other end's angle is halved, again at each repeat), or bisection when an end is saturated or
      the measurements contradict each other (a positive attempt on the + side of a negative one).
    """

    name = 'secant'

    def __init__(self, length, margin=0.015, prior_slope=3.0, min_step=0.005, max_extrapolation=3.0, guard=0.1,
                 censored_bisection=True, **kw):
        super(SecantPolicy, self).__init__(length, margin, **kw)
        self.censored_bisection = bool(censored_bisection)
        if prior_slope is not None and not (math.isfinite(float(prior_slope)) and float(prior_slope) > 0):
            raise ValueError('prior_slope is %r rad/m; it must be > 0 (or None for the paper first step)'
                             % (prior_slope,))
        if not (0.0 < guard < 0.5):
            raise ValueError('guard is %r; it must be in (0, 0.5)' % (guard,))
        self.prior_slope = None if prior_slope is None else float(prior_slope)
        self.min_step = max(float(min_step), self.repeat_tolerance)
        self.max_extrapolation = float(max_extrapolation)
        self.guard = float(guard)
        self._ends = None           # history indices (lo, hi) of the bracket at the last proposal
        self._weights = [1.0, 1.0]  # Illinois factors of the lo / hi ends
        self._kept = [0, 0]         # how many proposals in a row each end survived unchanged

    def _propose(self):
        h = self.history
        positive = [a for a in h if a.angle > 0]
        negative = [a for a in h if a.angle < 0]
        if positive and negative:
            return self._bracketed(positive, negative)
        return self._one_sided(1.0 if positive else -1.0, positive or negative)

    def _one_sided(self, direction, same):
        """All attempts on one side: the centre of gravity lies beyond the frontier in ``direction``."""
        ordered = sorted(same, key=lambda a: direction * a.offset)
        frontier = ordered[-1]
        bound = self.limit if direction > 0 else -self.limit
        if direction * (bound - frontier.offset) < self.repeat_tolerance:
            return None, 'exhausted'
        if frontier.saturated and self.censored_bisection:
            # The angle says only which side the centre of gravity is on (the lift was stopped at the threshold,
            # or the gel slipped): it lies between the frontier and the end of the object; halve that.
            candidate = 0.5 * (frontier.offset + bound)
            low, high = sorted((frontier.offset + direction * self.repeat_tolerance, bound))
            return self._admissible_near(candidate, low, high), 'end_bisection'
        if len(self.history) == 1:
            if self.prior_slope is not None and not frontier.saturated:
                step = min(self.first_step, max(self.min_step, abs(frontier.angle) / self.prior_slope))
                return frontier.offset + direction * step, 'model'
            return frontier.offset + direction * self.first_step, 'first'
        step, rule = self.later_step, 'paper'
        inner = ordered[-2] if len(ordered) > 1 else None
        if inner is not None and not (frontier.saturated or inner.saturated):
            ds = frontier.offset - inner.offset
            slope = (frontier.angle - inner.angle) / ds
            # Decreasing through the root, and not so flat that the secant runs off (|a| must shrink towards it).
            if slope < 0 and abs(frontier.angle) < abs(inner.angle):
                newton = -frontier.angle / slope
                cap = min(max(self.max_extrapolation * abs(ds), self.later_step), self.length / 2)
                step, rule = min(cap, max(self.min_step, abs(newton))), 'secant'
        candidate = self.clamp(frontier.offset + direction * step)
        if direction > 0:
            low, high = frontier.offset + self.repeat_tolerance, self.limit
        else:
            low, high = -self.limit, frontier.offset - self.repeat_tolerance
        return self._admissible_near(candidate, low, high), rule

    def _bracketed(self, positive, negative):
        h = self.history
        index = {id(a): i for i, a in enumerate(h)}
        i_lo = index[id(max(positive, key=lambda a: a.offset))]   # centre of gravity above it
        i_hi = index[id(min(negative, key=lambda a: a.offset))]   # centre of gravity below it
        consistent = h[i_lo].offset < h[i_hi].offset
        if not consistent:
            # Contradiction (noise): trust the latest attempt and the latest one of the other sign.
            last = len(h) - 1
            other = next(i for i in range(last, -1, -1) if _sign(h[i].angle) != _sign(h[last].angle))
            i_lo, i_hi = sorted((last, other), key=lambda i: h[i].offset)
        lo, hi = h[i_lo], h[i_hi]
        width = hi.offset - lo.offset
        delta = min(max(self.repeat_tolerance, self.guard * width), width / 2)
        if width < 2 * self.repeat_tolerance:
            return None, 'exhausted'
        self._update_illinois(i_lo, i_hi)
        if consistent and not (lo.saturated or hi.saturated):
            a_lo = self._weights[0] * lo.angle
            a_hi = self._weights[1] * hi.angle
            candidate = lo.offset + width * a_lo / (a_lo - a_hi)
            rule = 'regula_falsi'
        else:
            candidate = 0.5 * (lo.offset + hi.offset)
            rule = 'bisection'
        candidate = min(hi.offset - delta, max(lo.offset + delta, candidate))
        return self._admissible_near(candidate, lo.offset + self.repeat_tolerance,
                                     hi.offset - self.repeat_tolerance), rule

    def _update_illinois(self, lo, hi):
        """Illinois: when the two latest attempts fell on the same side, the other end's angle weight is halved.

        ``lo``, ``hi`` are history indices. An end that survives a second proposal in a row (or the older end of
        the first bracket, surviving its first) means the two latest attempts replaced the same end.
        """
        if self._ends is None:
            newest = len(self.history) - 1
            self._kept = [0 if end == newest else 1 for end in (lo, hi)]
            self._ends = (lo, hi)
            return
        for i, end in enumerate((lo, hi)):
            if end == self._ends[i]:
                self._kept[i] += 1
                if self._kept[i] >= 2:
                    self._weights[i] *= 0.5
            else:
                self._kept[i] = 0
                self._weights[i] = 1.0
        self._ends = (lo, hi)


def make_policy(name, length, margin=0.015, **kw):
    """A policy by name ('paper' or 'secant'); ``kw`` are its keyword parameters."""
    if name == 'paper':
        return PaperPolicy(length, margin, **kw)
    if name == 'secant':
        return SecantPolicy(length, margin, **kw)
    raise ValueError('unknown regrasp policy %r; choose one of %s' % (name, ', '.join(POLICIES)))
