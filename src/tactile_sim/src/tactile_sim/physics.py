"""Grasp physics of the simulated lab (no ROS).

A parallel gripper holds an object (bar, box or cylinder) at offset ``s`` along its principal axis from
the geometric centre; the centre of gravity sits at ``c`` (hidden from the rest of the stack). As the
object leaves the table, gravity loads the contact with a torque ``m g (c - s) cos(theta)`` and a shear
force ``m g``, both ramping in over the first centimetre of lift (one end still rests on the table).

The gels answer elastically: they twist (torsional stiffness) and shear (shear stiffness) in proportion to
the load, and the object turns with them (stick). When the load leaves the friction limit surface
(``(f / f_max)^2 + (tau / tau_max)^2 > 1``) the contact slips: the object turns (or slides) on under its
own weight against kinetic friction while the gel's twist stays at the kinetic friction level, so the gel
sees less rotation than the object makes (the paper's large-angle error). The object stops turning when
gravity's torque falls below kinetic friction (cos theta shrinks as it turns) or when its low end reaches
the table, and sticks again.

Angles in radians, lengths in metres, forces in newtons. Signed angles: positive = the +axis side of the
object goes down (the centre of gravity lies on the +axis side of the grasp).
"""
import math
from dataclasses import dataclass

GRAVITY = 9.81
SHAPES = ('bar', 'box', 'cylinder')
MODELS = ('gel', 'pivot')
"""The physics models: 'gel' is `GraspPhysics` (this module), 'pivot' `tactile_sim.pivot.PivotPhysics`."""
TRIAL_RANGES = {'gel': {'mass': (0.1, 0.6), 'friction': (0.7, 1.1)},
                'pivot': {'mass': (0.05, 1.0), 'friction': (0.4, 1.5)}}
"""Per model, the objects' mass (kg) and friction ranges the closed-loop tools draw from (`sim_trials`,
`held_bias`; `policy_benchmark`'s pivot model): the pivot world's are the wider."""


@dataclass
class ObjectSpec:
    """The grasped object. ``cog_offset`` is the centre of gravity along the axis from the geometric centre."""

    shape: str = 'bar'
    length: float = 0.25       # m, along the principal axis, 0.05-0.6
    width: float = 0.03        # m, across the fingers
    height: float = 0.03       # m, vertical (for a cylinder: its diameter, = width)
    mass: float = 0.3          # kg, 0.01-2
    cog_offset: float = 0.0    # m, |c| < length / 2
    friction: float = 0.9      # static friction coefficient gel-object, 0.2-2

    def validate(self):
        """Raises ValueError naming the first field outside its range."""
        if self.shape not in SHAPES:
            raise ValueError('shape is %r; it must be one of %s' % (self.shape, ', '.join(SHAPES)))
        if not 0.05 <= self.length <= 0.6:
            raise ValueError('length is %g m; it must be in [0.05, 0.6]' % self.length)
        if not (0.002 <= self.width <= 0.1 and 0.002 <= self.height <= 0.2):
            raise ValueError('width/height are %g/%g m; they must be in [0.002, 0.1] / [0.002, 0.2]'
                             % (self.width, self.height))
        if not 0.01 <= self.mass <= 2.0:
            raise ValueError('mass is %g kg; it must be in [0.01, 2]' % self.mass)
        if abs(self.cog_offset) >= self.length / 2:
            raise ValueError('cog_offset is %g m; it must lie inside the object (|c| < length / 2)' % self.cog_offset)
        if not 0.2 <= self.friction <= 2.0:
            raise ValueError('friction is %g; it must be in [0.2, 2]' % self.friction)


@dataclass
class GelSpec:
    """The two finger contacts (one GelSight, one plain pad), taken together."""

    torsional_stiffness: float = 1.0   # N m / rad: a 0.3 kg object held 3 cm off its centre of gravity turns ~5 deg
    shear_stiffness: float = 2.0e4     # N / m
    pad_length: float = 0.018          # m, pad extent along the object axis (GelSight Mini gel ~18 x 14 mm)
    pad_height: float = 0.014          # m, pad extent vertically
    line_contact: float = 0.003        # m, contact height of a cylinder lying on its side
    kinetic_ratio: float = 0.75        # kinetic / static friction
    time_constant: float = 0.03        # s, the gel's elastic response lag
    rotational_damping: float = 0.002  # N m s / rad, viscous loss while slipping
    translational_damping: float = 2.0  # N s / m

    def validate(self):
        for name in ('torsional_stiffness', 'shear_stiffness', 'pad_length', 'pad_height', 'line_contact',
                     'time_constant'):
            if not getattr(self, name) > 0:
                raise ValueError('%s must be > 0' % name)
        if not 0.1 <= self.kinetic_ratio <= 1.0:
            raise ValueError('kinetic_ratio is %g; it must be in [0.1, 1]' % self.kinetic_ratio)


@dataclass
class PhysicsState:
    """What the physics says after a step."""

    time: float = 0.0
    lift: float = 0.0               # m, height of the grasp above its height on the table
    load_fraction: float = 0.0      # 0..1, share of the weight the grasp carries
    object_angle: float = 0.0       # rad, object rotation about the finger axis since the grasp closed
    gel_angle: float = 0.0          # rad, elastic twist of the gel (what its markers show)
    slip_angle: float = 0.0         # rad, object_angle - gel_angle, accumulated rotational slip
    gel_shear: float = 0.0          # m, elastic shear of the gel along gravity
    slip_translation: float = 0.0   # m, accumulated translational slip along gravity
    rotating_slip: bool = False     # slipping rotationally in this step
    translating_slip: bool = False  # slipping translationally in this step
    table_contact: bool = False     # the object's low end rests on the table
    torque: float = 0.0             # N m, gravity torque about the grasp
    dropped: bool = False           # slid out of the grasp


def contact_patch(obj, gel):
    """(length, height) of the contact patch in m: the pad where it overlaps the object's side."""
    along = min(gel.pad_length, obj.length)
    if obj.shape == 'cylinder':
        return along, min(gel.line_contact, obj.height)
    return along, min(gel.pad_height, obj.height)


def mean_contact_radius(length, height, samples=40):
    """Mean distance from the centre over a uniformly pressed rectangle (the lever arm of friction torque)."""
    total = 0.0
    for i in range(samples):
        x = (i + 0.5) / samples - 0.5
        for j in range(samples):
            y = (j + 0.5) / samples - 0.5
            total += math.hypot(x * length, y * height)
    return total / (samples * samples)


class GraspModel(object):
    """What every grasp physics shares: the checked inputs, the friction limits of the two contacts with the
    model's ``lever`` (m, the torque limit's arm), the `PhysicsState`, and step() in sub-steps of ``dt`` over
    the model's ``_integrate(h, lift, force)``."""

    def __init__(self, obj, gel, offset, force, dt=0.001):
        obj.validate()
        gel.validate()
        if abs(offset) > obj.length / 2:
            raise ValueError('grasp offset %g m lies outside the object (half length %g m)' % (offset, obj.length / 2))
        if not 1.0 <= force <= 200.0:
            raise ValueError('grip force is %g N; it must be in [1, 200]' % force)
        self.obj, self.gel, self.offset, self.force, self.dt = obj, gel, offset, force, dt
        self.lever = 0.0
        self.stiffness = gel.torsional_stiffness   # N m / rad of the twist; a model may size it by the contact
        self.state = PhysicsState()

    # Friction limits for the current grip force: two contacts.
    def torque_limit(self, force=None):
        return 2.0 * self.obj.friction * (self.force if force is None else force) * self.lever

    def force_limit(self, force=None):
        return 2.0 * self.obj.friction * (self.force if force is None else force)

    def steady_gel_angle(self):
        """Gel twist once hanging free, if the grasp sticks (ignores the cos term): a quick estimate."""
        return self.obj.mass * GRAVITY * (self.obj.cog_offset - self.offset) / self.stiffness

    def step(self, lift, force=None, duration=None):
        """Advances by ``duration`` s (default dt) with the grasp ``lift`` m above the table and ``force`` N."""
        duration = self.dt if duration is None else duration
        steps = max(1, int(round(duration / self.dt)))
        h = duration / steps
        for _ in range(steps):
            self._integrate(h, lift, self.force if force is None else force)
        return self.state

    def _integrate(self, h, lift, force):
        raise NotImplementedError


class GraspPhysics(GraspModel):
    """Integrates one grasp through a lift. Call step() with the current lift height and grip force."""

    def __init__(self, obj, gel, offset, force, dt=0.001):
        super(GraspPhysics, self).__init__(obj, gel, offset, force, dt)
        patch = contact_patch(obj, gel)
        self.lever = mean_contact_radius(*patch)
        arm = obj.cog_offset - offset
        # Inertia about the grasp axis: a slender body turning about a point |c - s| from its centre of gravity.
        self.inertia = obj.mass * (obj.length ** 2 / 12.0 + arm ** 2 + obj.height ** 2 / 12.0)
        self._omega = 0.0
        self._slip_velocity = 0.0

    def _table_angle_limit(self, lift):
        """Largest rotation before the low (heavy) end of the object touches the table."""
        sign = 1.0 if self.obj.cog_offset >= self.offset else -1.0
        arm = abs(sign * self.obj.length / 2 - self.offset)
        if arm <= 1e-6:
            return math.pi / 2
        # The grasp sits at half height; the end's lower edge drops by arm sin(theta) - h/2 (1 - cos(theta)).
        ratio = min(1.0, max(0.0, lift / arm))
        return math.asin(ratio)

    def _integrate(self, h, lift, force):
        s, obj, gel = self.state, self.obj, self.gel
        s.time += h
        s.lift = lift
        if s.dropped:
            return
        load = min(1.0, max(0.0, lift / 0.01))
        s.load_fraction = load
        weight = obj.mass * GRAVITY * load
        arm = obj.cog_offset - self.offset
        s.torque = weight * arm * math.cos(s.object_angle)
        tau_max, f_max = self.torque_limit(force), self.force_limit(force)
        tau_k, f_k = gel.kinetic_ratio * tau_max, gel.kinetic_ratio * f_max
        alpha = min(1.0, h / gel.time_constant)

        # Translation along gravity: stick (elastic shear) or slip (slides down against kinetic friction).
        if not s.translating_slip:
            s.gel_shear += (weight / gel.shear_stiffness - s.gel_shear) * alpha
        f_elastic = gel.shear_stiffness * s.gel_shear

        # Rotation: stick (elastic twist towards the torque) or slip (turns on against kinetic friction).
        if not s.rotating_slip:
            s.gel_angle += (s.torque / gel.torsional_stiffness - s.gel_angle) * alpha
        tau_elastic = gel.torsional_stiffness * s.gel_angle

        usage = (f_elastic / f_max) ** 2 + (tau_elastic / tau_max) ** 2
        if usage > 1.0:
            # The friction limit surface is left: the larger share of the load decides the kind of slip.
            if abs(tau_elastic) / tau_max >= abs(f_elastic) / f_max:
                s.rotating_slip = True
            else:
                s.translating_slip = True

        if s.translating_slip:
            s.gel_shear = f_k / gel.shear_stiffness
            accel = (weight - f_k - gel.translational_damping * self._slip_velocity) / obj.mass
            self._slip_velocity = max(0.0, self._slip_velocity + accel * h)
            s.slip_translation += self._slip_velocity * h
            if self._slip_velocity <= 0.0 and weight < f_max:
                s.translating_slip = False
            if s.slip_translation > contact_patch(obj, gel)[1] + 0.01:
                s.dropped = True

        if s.rotating_slip:
            direction = 1.0 if (self._omega > 0 or (self._omega == 0 and s.torque > 0)) else -1.0
            # The gel holds kinetic friction's torque; the object turns on. Its angle stays continuous.
            s.gel_angle = direction * tau_k / gel.torsional_stiffness
            accel = (s.torque - direction * tau_k - gel.rotational_damping * self._omega) / self.inertia
            new_omega = self._omega + accel * h
            if new_omega * direction <= 0.0:
                # Stopped turning: it sticks again if friction can hold gravity's torque there.
                new_omega = 0.0
                if abs(s.torque) <= tau_max:
                    s.rotating_slip = False
            self._omega = new_omega
            s.object_angle += self._omega * h
            s.slip_angle = s.object_angle - s.gel_angle
        else:
            s.object_angle = s.slip_angle + s.gel_angle

        limit = self._table_angle_limit(lift)
        s.table_contact = abs(s.object_angle) > limit
        if s.table_contact:
            # The low end rests on the table: it turns no further, and the gel twists only as far as the object.
            sign = 1.0 if s.object_angle > 0 else -1.0
            s.object_angle = sign * limit
            self._omega = 0.0
            if s.rotating_slip:
                # Dragging its end on the table while the contact slips: the gel stays at kinetic friction.
                s.slip_angle = s.object_angle - s.gel_angle
            else:
                s.gel_angle = s.object_angle - s.slip_angle


def make_physics(model, obj, gel, offset, force, dt=0.001):
    """The grasp physics ``model`` ('gel' or 'pivot', `MODELS`) for one grasp; ValueError for another name."""
    if model == 'gel':
        return GraspPhysics(obj, gel, offset, force, dt)
    if model == 'pivot':
        from tactile_sim.pivot import PivotPhysics
        return PivotPhysics(obj, gel, offset, force, dt)
    raise ValueError('physics model is %r; it must be one of %s' % (model, ', '.join(MODELS)))
