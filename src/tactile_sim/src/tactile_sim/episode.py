"""One simulated grasp from approach to hold, as GelSight frames with ground truth (no ROS).

A `Scenario` fixes everything random about a grasp: the sensor, the object and where it is grasped, the
grip, how the contact lies in the image, the lighting and the timeline. `simulate()` runs the physics
through the timeline and renders a frame at the sensor's rate; `label()` says what happened, with the
definitions the offline evaluation uses: rotational when the object turned by at least 5 degrees,
translational when it slid by 0.5 mm or more without turning that far, stable otherwise (small rotations
and pure pressing included); the onset is the first frame whose true rotation reaches 0.5 degrees.
"""
import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from tactile_sim.physics import GRAVITY, GelSpec, ObjectSpec, make_physics
from tactile_sim.renderer import PRESETS, Contact, Effects, GelSightRenderer, GelState, with_sensor

ROTATION_THRESHOLD = math.radians(5.0)
ONSET_ANGLE = math.radians(0.5)
SLIP_THRESHOLD = 0.0005  # m
KINDS = ('stable', 'rotational', 'translational')
# The harder set's phenomena (make_dataset --hard) and the share of grasps that get each.
HARDER = {'few_markers': 0.2, 'start_in_contact': 0.2, 'moving_outline': 0.2, 'rim_adhesion': 0.25}


@dataclass
class Timeline:
    """Seconds of each phase; the lift goes up at `lift_speed` to `lift_height` and holds. With `pre_touch` the
    recording starts with the object already pressed on the gel (a recording, or a detector reset, that starts in
    contact), for that long, before it comes free for the approach."""

    pre_touch: float = 0.0
    approach: float = 0.3
    press: float = 0.3
    settle: float = 0.8
    lift_speed: float = 0.03
    lift_height: float = 0.05
    hold: float = 1.0

    def duration(self):
        return (self.pre_touch + self.approach + self.press + self.settle + self.lift_height / self.lift_speed +
                self.hold)

    def at(self, t):
        """(phase, press fraction 0..1, lift in m) at time t."""
        if t < self.pre_touch:
            return 'pre_touch', 1.0, 0.0
        t -= self.pre_touch
        if t < self.approach:
            return 'no_contact', 0.0, 0.0
        t -= self.approach
        if t < self.press:
            x = t / self.press
            return 'press', x * x * (3 - 2 * x), 0.0
        t -= self.press
        if t < self.settle:
            return 'settle', 1.0, 0.0
        t -= self.settle
        rise = self.lift_height / self.lift_speed
        if t < rise:
            return 'lift', 1.0, t * self.lift_speed
        return 'hold', 1.0, self.lift_height


@dataclass
class Scenario:
    """Everything random about one grasp."""

    sensor: str = 'mini'
    sensor_changes: dict = field(default_factory=dict)  # fields of the sensor preset changed for this grasp
    seed: int = 0
    obj: ObjectSpec = field(default_factory=ObjectSpec)
    gel: GelSpec = field(default_factory=GelSpec)
    offset: float = 0.0              # m, grasp along the axis from the geometric centre
    force: float = 30.0              # N
    contact: Contact = field(default_factory=Contact)
    axis_sign: float = 1.0           # +1: the object's +axis points along the contact's axis in the image
    effects: Effects = field(default_factory=Effects)
    timeline: Timeline = field(default_factory=Timeline)
    kind: str = ''                   # the class it was drawn for, if any
    harder: list = field(default_factory=list)  # the phenomena of the harder set it has (HARDER), if any

    def sensor_config(self):
        return with_sensor(self.sensor, **self.sensor_changes)

    def to_dict(self):
        d = asdict(self)
        d['contact']['center'] = list(self.contact.center)
        return d


def physics_for(scenario, model='gel'):
    """The physics ``model`` (`tactile_sim.physics.MODELS`) of a scenario; the contact patch follows the imprint
    drawn in the image."""
    cfg = scenario.sensor_config()
    gel = replace(scenario.gel)
    gel.pad_length = 2 * scenario.contact.half_length * cfg.mm_per_px / 1000.0
    gel.pad_height = 2 * scenario.contact.half_width * cfg.mm_per_px / 1000.0
    gel.line_contact = gel.pad_height
    return make_physics(model, scenario.obj, gel, scenario.offset, scenario.force)


def simulate(scenario, render=True):
    """Yields (image or None, FrameTruth or None, PhysicsState, GelState) for each frame of the grasp."""
    cfg = scenario.sensor_config()
    renderer = GelSightRenderer(cfg, scenario.effects, seed=scenario.seed) if render else None
    physics = physics_for(scenario)
    period = 1.0 / cfg.fps
    frames = int(scenario.timeline.duration() / period)
    c = scenario.contact
    # Gravity in the image: perpendicular to the object's axis, pointing down the image.
    down = np.array([-math.sin(c.axis_angle), math.cos(c.axis_angle)])
    px_per_m = 1000.0 / cfg.mm_per_px
    for i in range(frames):
        t = i * period
        phase, press, lift = scenario.timeline.at(t)
        # Before the grasp (pre_touch) the object only rests on the gel: no load, nothing turns.
        state = physics.step(lift, duration=period) if press >= 1.0 and phase != 'pre_touch' else physics.state
        if state.dropped:
            phase, press = 'dropped', 0.0
        # The physics' angle is positive when the +axis side goes down; seen in the image that is a
        # rotation about +z when the +axis points along the image's contact axis (x right, y down).
        gel = GelState(time=t, press=press, gel_angle=scenario.axis_sign * state.gel_angle,
                       object_angle=scenario.axis_sign * state.object_angle,
                       gel_shift=tuple(down * state.gel_shear * px_per_m),
                       object_shift=tuple(down * (state.gel_shear + state.slip_translation) * px_per_m),
                       load=state.load_fraction, phase=phase, sweep=lift / scenario.timeline.lift_height)
        if render:
            image, truth = renderer.render(c if press > 0 else None, gel)
        else:
            image, truth = None, None
        yield image, truth, replace(state), gel


def label(gel_states, physics_states):
    """What happened in a grasp: kind, onset frame, angles (rad, in the image frame) and slip."""
    angles = np.array([g.object_angle for g in gel_states])
    gel_angles = np.array([g.gel_angle for g in gel_states])
    slip = max((p.slip_translation for p in physics_states), default=0.0)
    peak = float(np.max(np.abs(angles))) if len(angles) else 0.0
    onset = next((i for i, a in enumerate(angles) if abs(a) >= ONSET_ANGLE), -1)
    if peak >= ROTATION_THRESHOLD:
        kind = 'rotational'
    elif slip >= SLIP_THRESHOLD:
        kind = 'translational'
    else:
        kind = 'stable'
    return {
        'label': kind, 'onset_frame': onset, 'peak_angle': peak,
        'peak_signed_angle': float(angles[np.argmax(np.abs(angles))]) if len(angles) else 0.0,
        'peak_gel_angle': float(np.max(np.abs(gel_angles))) if len(gel_angles) else 0.0,
        'slip_translation': slip, 'dropped': any(p.dropped for p in physics_states),
        'rotational_slip': any(p.rotating_slip for p in physics_states),
    }


def sample_scenario(rng, sensor='mini', kind=None, tries=60, harder=None):
    """Draws a scenario; with `kind`, one whose physics gives that class (rejection on the physics alone). With
    `harder`, two numpy Generators of their own, the phenomena of HARDER are drawn from them, so that everything else
    is drawn as for the default set: few_markers and start_in_contact from the first, the phenomena added since from
    the second, so that those two draw as in the sets made before."""
    if kind is not None and kind not in KINDS:
        raise ValueError('kind is %r; it must be one of %s' % (kind, ', '.join(KINDS)))
    for _ in range(tries):
        scenario = _draw(rng, sensor, kind)
        if harder is not None:
            _harden(harder, scenario)
        if kind is None:
            return scenario
        result = label(*_physics_only(scenario))
        # A translational slip under a weak grip ends with the object sliding out: that is allowed.
        if result['label'] == kind and (kind == 'translational' or not result['dropped']):
            return scenario
    raise RuntimeError('no %s scenario found in %d draws' % (kind, tries))


def _harden(streams, scenario):
    """Adds HARDER's phenomena to a drawn scenario, each with its share, from the two `streams`."""
    rng, more = streams
    spacing = scenario.sensor_config().grid_spacing()
    scenario.harder = []
    if rng.uniform() < HARDER['few_markers']:
        # A small contact (a knob, a corner): one to four markers inside, often none deep inside.
        c = scenario.contact
        c.half_length = rng.uniform(0.6, 1.3) * spacing
        c.half_width = rng.uniform(0.4, 0.9) * spacing
        c.shape = str(rng.choice(['rect', 'ellipse']))
        scenario.harder.append('few_markers')
    if rng.uniform() < HARDER['start_in_contact']:
        # The object already rests on the gel when the recording (or the detector) starts, then comes free.
        t = scenario.timeline
        t.pre_touch = rng.uniform(0.2, 0.8)
        t.approach = max(t.approach, rng.uniform(0.5, 0.8))
        scenario.harder.append('start_in_contact')
    if more.uniform() < HARDER['moving_outline']:
        # The outline moves over the gel during the lift while the object does not (a mat peeling off, a rounded
        # edge rolling): up to a spacing and a half across. It does not turn: a rigid object's outline is fixed to
        # it, so an outline that turns is the object turning (the real wooden_mat recordings: the mat's straight edge
        # turns ~60 deg because the mat does). The sets made before drew a turn of up to 12 deg here, the truth
        # without it; the draw stays, so that every other draw of a seed is as it was then.
        c = scenario.contact
        direction = more.uniform(0.0, 2.0 * math.pi)
        distance = more.uniform(0.3, 1.5) * spacing
        c.sweep_shift = (distance * math.cos(direction), distance * math.sin(direction))
        more.uniform(-1.0, 1.0)
        scenario.harder.append('moving_outline')
    if more.uniform() < HARDER['rim_adhesion']:
        # The rim's gel sticks to the object where it slips past the gel (only seen when it slips).
        scenario.contact.adhesion = more.uniform(0.2, 0.7)
        scenario.harder.append('rim_adhesion')


def _physics_only(scenario):
    gels, states = [], []
    for _, _, state, gel in simulate(scenario, render=False):
        gels.append(gel)
        states.append(state)
    return gels, states


def _draw(rng, sensor, kind):
    cfg = PRESETS[sensor]
    w, h = cfg.width, cfg.height
    shape = str(rng.choice(['bar', 'box', 'cylinder']))
    length = rng.uniform(0.12, 0.40)
    width = rng.uniform(0.015, 0.06)
    height = width if shape == 'cylinder' else rng.uniform(0.015, 0.08)
    mass = rng.uniform(0.05, 0.8)
    cog = rng.uniform(-0.3, 0.3) * length
    friction = rng.uniform(0.6, 1.3)
    force = rng.uniform(20.0, 60.0)
    gel = GelSpec(torsional_stiffness=rng.uniform(0.7, 1.4), shear_stiffness=rng.uniform(1.5e4, 3e4))

    # The imprint in the image: a flat face, a rounded one, or a thin edge with only a few markers inside.
    style = rng.choice(['rect', 'ellipse', 'strip'], p=[0.45, 0.3, 0.25]) if shape != 'cylinder' else 'strip'
    spacing = cfg.grid_spacing()
    half_length = rng.uniform(0.25, 0.6) * w
    if style == 'strip':
        half_width = rng.uniform(0.12, 0.45) * spacing
    else:
        half_width = rng.uniform(0.12, 0.32) * h
    center = [w / 2 + rng.uniform(-0.15, 0.15) * w, h / 2 + rng.uniform(-0.15, 0.15) * h]
    if rng.uniform() < 0.15:
        # Partly outside the field of view.
        center[1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.35, 0.5) * h + h / 2
    contact = Contact(center=tuple(center), half_length=half_length, half_width=half_width,
                      axis_angle=rng.normal(0.0, math.radians(8)), shape=str(style),
                      depth=rng.uniform(0.35, 0.8), texture_seed=int(rng.integers(1 << 30)))

    # Where to grasp: near the centre of gravity for stable grasps, away from it for rotational ones.
    k, m = gel.torsional_stiffness, mass
    near = 0.8 * ROTATION_THRESHOLD * k / (m * GRAVITY)   # |c - s| below which the gel turns < 4 deg
    if kind == 'stable':
        distance = rng.uniform(0.0, near)
    elif kind == 'rotational':
        distance = rng.uniform(1.1 * near, max(1.2 * near, 0.45 * length))
    elif kind == 'translational':
        distance = rng.uniform(0.0, 0.5 * near)
        # A slippery object held too lightly for its weight: it slides.
        mass = rng.uniform(0.4, 0.8)
        force = rng.uniform(5.0, 10.0)
        friction = float(np.clip(rng.uniform(0.6, 0.9) * mass * GRAVITY / (2 * force), 0.2, 2.0))
    else:
        distance = rng.uniform(0.0, 0.45 * length)
    offset = cog - rng.choice([-1.0, 1.0]) * distance
    limit = length / 2 - 0.01
    offset = float(np.clip(offset, -limit, limit))

    obj = ObjectSpec(shape=shape, length=length, width=width, height=height, mass=mass, cog_offset=cog,
                     friction=friction)
    timeline = Timeline(approach=rng.uniform(0.2, 0.5), press=rng.uniform(0.2, 0.45),
                        settle=rng.uniform(0.6, 1.2), lift_speed=rng.uniform(0.02, 0.05), lift_height=0.05,
                        hold=rng.uniform(0.8, 1.5))
    effects = Effects()
    # A different gel of the same model: its own grid print, dots, camera noise and compression.
    base = PRESETS[sensor]
    changes = {'rows': int(base.rows + rng.integers(-1, 2)), 'cols': int(base.cols + rng.integers(-1, 2)),
               'dot_radius': float(base.dot_radius * rng.uniform(0.8, 1.2)),
               'irregularity': float(rng.uniform(0.2, 1.2)), 'grid_angle': float(rng.normal(0.0, math.radians(1))),
               'noise_std': float(rng.uniform(0.8, 2.5)), 'jpeg_quality': int(rng.integers(70, 96)),
               'flicker': float(rng.uniform(0.0, 0.02)), 'drift': float(rng.uniform(0.0, 5.0))}
    seed = int(rng.integers(1 << 30))
    if base.spacing > 0:
        # A grid printed at its own pitch and place (real Minis: 41-44 px apart, the grid not centred), drawn from
        # a stream of its own so that every other draw of a seed is what it was before the grid had these.
        grid = np.random.default_rng([seed, 1])
        spacing = base.spacing * grid.uniform(0.95, 1.03)
        changes['spacing'] = float(spacing)
        changes['grid_offset'] = tuple(float(v) for v in grid.uniform(-0.5, 0.5, 2) * spacing)
    return Scenario(sensor=sensor, sensor_changes=changes, seed=seed, obj=obj, gel=gel,
                    offset=offset, force=float(force), contact=contact, axis_sign=float(rng.choice([-1.0, 1.0])),
                    effects=effects, timeline=timeline, kind=kind or '')
