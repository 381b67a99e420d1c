"""The simulated lab's world (no ROS): an object on the table, the gripper that grasps and lifts it, the GelSight.

Frames and conventions
- All poses are in `base_link`, metres and radians. The table top is the plane z = ``table_height``.
- The object (an `ObjectSpec` plus ``x``, ``y``, ``yaw`` on the table, as the Kinect's object parameter)
  has its principal axis along its own x, turned by ``yaw`` about z (the Kinect's convention); its width
  is along its own y, its height along z. Its pose is that of its geometric centre (half its height above
  the table while it lies there).
- The grasp point (between the fingertips) is tool0's pose times (0, 0, ``tcp_length``).
- Assumption: the gripper's yaw is ignored; the planner closes the fingers across the object's axis.
  The *finger axis* is therefore the horizontal direction across the object's axis, n = z x a (a = the
  object's axis). A positive physics angle (the object's +axis side goes down, `tactile_sim.physics`)
  is a rotation by +angle about n, and that is how the object turns while held.
- The GelSight image: gravity along the image's +y, the contact centred on the image centre (as
  `tactile_sim.episode.simulate`). The GelSight is mounted on the tool as ``gel_mount`` (the rotation of
  `gelsight_optical_frame` in tool0, default: z along tool0's +y, y along tool0's z); at attach its z axis
  (out of the camera into the gel) in the world decides the sign: ``axis_sign`` = sign(n . z_gel). With
  +1 the object's +axis points along the image's +x and a positive physics angle is a positive rotation
  about z_gel, which is what the detector reports; a gripper turned half a turn about its z sees -1.

Holding: the gripper holds when its force is > 0 and its status says "Holding", or when its width
stopped at the object's width (within 1 mm) with force > 0. Holding with the object between the fingers
attaches it: the grasp offset (along the axis from the geometric centre) and the grasp height are
recorded and the grasp physics starts with the gripper's force: ``physics`` 'gel' (`tactile_sim.physics.
GraspPhysics`, the default) or 'pivot' (`tactile_sim.pivot.PivotPhysics`). No longer holding detaches it: it is put
back on the table below where it is (yaw kept, the turn about the finger axis undone). When the physics
says the object dropped, it is put on the table at once; it attaches again only after a release.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from tactile_regrasp_common.transforms import quaternion_to_matrix
from tactile_sim.episode import Scenario, physics_for
from tactile_sim.physics import MODELS, GelSpec, ObjectSpec
from tactile_sim.renderer import PRESETS, Contact, Effects, GelSightRenderer, GelState

HOLDING = 'Holding'
WIDTH_MARGIN = 0.005      # m, how far outside its width the grasp point may be and still be between the fingers
WIDTH_TOLERANCE = 1.0     # mm, gripper width counted as "stopped at the object"
PRESS_TIME = 0.3          # s, the gel's press ramp after attaching
RISE_SPEED = 0.002        # m/s, the grasp point rising faster than this is the lift phase
RISE_HOLD = 0.25          # s, without a rise for this long the lift has ended (hold)
MAX_STEP = 0.1            # s, longest physics step per update (a stalled caller does not explode the physics)
FORCE_RANGE = (1.0, 200.0)  # N, what GraspPhysics accepts
# gelsight_optical_frame in tool0 (`sim_world` publishes it on tf): x = -x_tool, y = z_tool (down when the tool
# points down), z = y_tool, on the finger 15 mm to tool0's -y at the fingertips.
DEFAULT_GEL_XYZ = (0.0, -0.015, 0.15)
DEFAULT_GEL_QUATERNION = (0.0, 0.70710678, 0.70710678, 0.0)
DEFAULT_GEL_MOUNT = quaternion_to_matrix(DEFAULT_GEL_QUATERNION)


def _rot_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_axis(axis, angle):
    """Rotation matrix about the unit vector ``axis`` by ``angle`` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k.dot(k)


@dataclass
class WorldTruth:
    """Ground truth at one instant (angles in the physics' sign, rad; image quantities in px)."""

    time: float = 0.0
    attached: bool = False
    phase: str = 'no_contact'
    gel_angle: float = 0.0
    object_angle: float = 0.0
    center_of_rotation: tuple = (float('nan'), float('nan'))
    lift: float = 0.0
    grasp_offset: float = float('nan')
    grasp_height: float = float('nan')
    dropped: bool = False
    load_fraction: float = 0.0
    slip_translation: float = 0.0
    image_sign: float = 1.0  # the GelSight sees image_sign x the physics' angles (the detector's sign)

    def to_dict(self):
        def num(v):
            return None if isinstance(v, float) and not math.isfinite(v) else v
        return {'time': self.time, 'attached': self.attached, 'phase': self.phase, 'gel_angle': self.gel_angle,
                'object_angle': self.object_angle,
                'center_of_rotation': [num(float(v)) for v in self.center_of_rotation],
                'lift': self.lift, 'grasp_offset': num(self.grasp_offset), 'grasp_height': num(self.grasp_height),
                'dropped': self.dropped, 'load_fraction': self.load_fraction,
                'slip_translation': self.slip_translation, 'image_sign': self.image_sign}


@dataclass
class _Grasp:
    physics: object
    contact: Contact
    offset: float
    height: float
    start_time: float
    start_z: float
    grasp_point: np.ndarray              # at attach
    centre: np.ndarray                   # object centre at attach
    rotation: np.ndarray                 # object rotation at attach
    finger_axis: np.ndarray
    axis_sign: float = 1.0               # sign(finger_axis . z of the GelSight) at attach
    last_z: float = 0.0
    rise_time: float = -1e9              # s, when the grasp point last rose faster than RISE_SPEED
    extra: dict = field(default_factory=dict)


class World(object):
    """Object, gripper and GelSight. Drive it with `update(t, tool_pose, width, force, status)`."""

    def __init__(self, obj=None, x=0.0, y=0.0, yaw=0.0, table_height=0.0, tcp_length=0.15, sensor='mini',
                 seed=0, gel=None, effects=None, gel_mount=None, physics='gel'):
        self.obj = obj if obj is not None else ObjectSpec()
        if physics not in MODELS:
            raise ValueError('physics is %r; it must be one of %s' % (physics, ', '.join(MODELS)))
        self.physics = physics
        self.obj.validate()
        for name, value in (('x', x), ('y', y), ('yaw', yaw), ('table_height', table_height),
                            ('tcp_length', tcp_length)):
            if not math.isfinite(float(value)):
                raise ValueError('%s is %r; it must be a finite number' % (name, value))
        if sensor not in PRESETS:
            raise ValueError('sensor is %r; it must be one of %s' % (sensor, ', '.join(sorted(PRESETS))))
        self.gel_mount = DEFAULT_GEL_MOUNT.copy() if gel_mount is None else np.asarray(gel_mount, dtype=float)
        if self.gel_mount.shape != (3, 3) or not np.allclose(self.gel_mount.dot(self.gel_mount.T), np.eye(3),
                                                             atol=1e-6):
            raise ValueError('gel_mount must be a 3x3 rotation matrix')
        self.table_height = float(table_height)
        self.tcp_length = float(tcp_length)
        self.sensor = sensor
        self.config = PRESETS[sensor]
        self.gel = gel if gel is not None else GelSpec()
        self.renderer = GelSightRenderer(self.config, effects or Effects(), seed=seed)
        self.yaw = float(yaw)
        self.position = np.array([float(x), float(y), self.table_height + self.obj.height / 2])
        self.rotation = _rot_z(self.yaw)
        self.grasp = None
        self.time = 0.0
        self._need_release = False
        self._dropped = False

    # Geometry ---------------------------------------------------------------------------------------------

    def grasp_point(self, tool_pose):
        """Position of the point between the fingertips for a 4x4 tool0 pose."""
        t = np.asarray(tool_pose, dtype=float)
        return t[:3, 3] + self.tcp_length * t[:3, 2]

    def object_pose(self):
        """(position (3,), rotation 3x3) of the object's geometric centre."""
        return self.position.copy(), self.rotation.copy()

    def object_pose_matrix(self):
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = self.rotation, self.position
        return m

    def object_between_fingers(self, tool_pose):
        """The object's width in mm if the grasp point lies inside it (across: within width/2 + 5 mm), else None."""
        local = self.rotation.T.dot(self.grasp_point(tool_pose) - self.position)
        along, across, up = local
        if (abs(across) < self.obj.width / 2 + WIDTH_MARGIN and abs(along) < self.obj.length / 2
                and abs(up) < self.obj.height / 2):
            return self.obj.width * 1000.0
        return None

    @property
    def attached(self):
        return self.grasp is not None

    # Dynamics ---------------------------------------------------------------------------------------------

    def holds(self, width, force, status):
        """Whether the gripper's status says it holds a part (see the module docstring)."""
        if force is None or not force > 0:
            return False
        if status == HOLDING:
            return True
        return width is not None and abs(width - self.obj.width * 1000.0) <= WIDTH_TOLERANCE

    def update(self, t, tool_pose, width=None, force=0.0, status=''):
        """Advances the world to time ``t`` (s) with the arm at ``tool_pose`` and the gripper's status."""
        dt = min(MAX_STEP, max(0.0, t - self.time))
        self.time = max(self.time, t)
        holding = self.holds(width, force, status)
        if not holding:
            self._need_release = False
            if self.grasp is not None:
                self.detach()
            return
        if self.grasp is None:
            if not self._need_release and self.object_between_fingers(tool_pose) is not None:
                self.attach(tool_pose, force)
            return
        g = self.grasp_point(tool_pose)
        grasp = self.grasp
        lift = float(g[2] - grasp.start_z)
        if dt > 0:
            state = grasp.physics.step(lift, force=float(np.clip(force, *FORCE_RANGE)), duration=dt)
            if (g[2] - grasp.last_z) / dt > RISE_SPEED:
                grasp.rise_time = self.time
            grasp.last_z = float(g[2])
        else:
            state = grasp.physics.state
        if state.dropped:
            self._dropped = True
            self._need_release = True
            self.detach()
            return
        turn = _rot_axis(grasp.finger_axis, state.object_angle)
        down = state.gel_shear + state.slip_translation
        self.rotation = turn.dot(grasp.rotation)
        self.position = g + turn.dot(grasp.centre - grasp.grasp_point) - np.array([0.0, 0.0, down])

    def attach(self, tool_pose, force):
        """Starts a grasp at the current grasp point (the object must be between the fingers)."""
        g = self.grasp_point(tool_pose)
        axis = self.rotation[:, 0]
        offset = float(np.clip(np.dot(g - self.position, axis), -self.obj.length / 2, self.obj.length / 2))
        height = float(g[2] - self.table_height)
        contact = self._contact(offset)
        horizontal = np.array([axis[0], axis[1], 0.0])
        horizontal /= max(1e-9, np.linalg.norm(horizontal))
        finger_axis = np.cross([0.0, 0.0, 1.0], horizontal)
        gel_z = np.asarray(tool_pose, dtype=float)[:3, :3].dot(self.gel_mount[:, 2])
        axis_sign = 1.0 if float(np.dot(finger_axis, gel_z)) >= 0.0 else -1.0
        scenario = Scenario(sensor=self.sensor, obj=self.obj, gel=self.gel, offset=offset,
                            force=float(np.clip(force, *FORCE_RANGE)), contact=contact, axis_sign=axis_sign)
        physics = physics_for(scenario, self.physics)
        self.grasp = _Grasp(physics=physics, contact=contact, offset=offset, height=height, start_time=self.time,
                            start_z=float(g[2]), grasp_point=g, centre=self.position.copy(),
                            rotation=self.rotation.copy(), finger_axis=finger_axis, axis_sign=axis_sign,
                            last_z=float(g[2]))
        self._dropped = False

    def detach(self):
        """Puts the object back on the table below where it is, yaw kept, its turn about the finger axis undone."""
        self.position = np.array([self.position[0], self.position[1], self.table_height + self.obj.height / 2])
        self.rotation = _rot_z(self.yaw)
        self.grasp = None

    def _contact(self, offset):
        """The rect imprint: the object's side band under the pad, centred on the image centre."""
        cfg = self.config
        pad_length = cfg.width * cfg.mm_per_px / 1000.0
        pad_height = cfg.height * cfg.mm_per_px / 1000.0
        half = self.obj.length / 2
        under = min(offset + pad_length / 2, half) - max(offset - pad_length / 2, -half)
        along = max(1e-4, min(pad_length, under))
        vertical = min(pad_height, self.obj.height)
        px = 1000.0 / cfg.mm_per_px
        return Contact(center=(cfg.width / 2.0, cfg.height / 2.0), half_length=along * px / 2,
                       half_width=vertical * px / 2, axis_angle=0.0, shape='rect', depth=0.6)

    # GelSight and truth -----------------------------------------------------------------------------------

    def press(self, t=None):
        if self.grasp is None:
            return 0.0
        t = self.time if t is None else t
        x = min(1.0, max(0.0, (t - self.grasp.start_time) / PRESS_TIME))
        return x * x * (3 - 2 * x)

    def phase(self, t=None):
        if self.grasp is None:
            return 'dropped' if self._dropped else 'no_contact'
        if self.press(t) < 1.0:
            return 'press'
        state = self.grasp.physics.state
        if state.lift < 0.001:
            return 'settle'
        # A tool pose that did not change between two steps may be one that arrived late (the joint states and the
        # world's loop are not in step): the lift only ends after RISE_HOLD without a rise.
        return 'lift' if self.time - self.grasp.rise_time < RISE_HOLD else 'hold'

    def gel_state(self, t=None):
        """The renderer's GelState now (as `tactile_sim.episode.simulate` maps the physics state)."""
        t = self.time if t is None else t
        if self.grasp is None:
            return GelState(time=t, press=0.0, phase=self.phase(t))
        state = self.grasp.physics.state
        px_per_m = 1000.0 / self.config.mm_per_px
        down = np.array([-math.sin(self.grasp.contact.axis_angle), math.cos(self.grasp.contact.axis_angle)])
        sign = self.grasp.axis_sign
        return GelState(time=t, press=self.press(t), gel_angle=sign * state.gel_angle,
                        object_angle=sign * state.object_angle,
                        gel_shift=tuple(down * state.gel_shear * px_per_m),
                        object_shift=tuple(down * (state.gel_shear + state.slip_translation) * px_per_m),
                        load=state.load_fraction, phase=self.phase(t))

    def truth(self, t=None):
        t = self.time if t is None else t
        if self.grasp is None:
            return WorldTruth(time=t, phase=self.phase(t), dropped=self._dropped)
        s = self.grasp.physics.state
        return WorldTruth(time=t, attached=True, phase=self.phase(t), gel_angle=s.gel_angle,
                          object_angle=s.object_angle, center_of_rotation=tuple(self.grasp.contact.center),
                          lift=s.lift, grasp_offset=self.grasp.offset, grasp_height=self.grasp.height,
                          dropped=s.dropped, load_fraction=s.load_fraction, slip_translation=s.slip_translation,
                          image_sign=self.grasp.axis_sign)

    def frame(self, t=None):
        """(bgr image, WorldTruth) of the GelSight now; the image is rendered by `GelSightRenderer`."""
        t = self.time if t is None else t
        gel = self.gel_state(t)
        contact = self.grasp.contact if self.grasp is not None and gel.press > 0 else None
        image, _ = self.renderer.render(contact, gel)
        return image, self.truth(t)


def frame_copies(rng, drop_fraction, duplicate_fraction):
    """How many times to publish a GelSight frame under the camera fault knobs: 0 (dropped), 1, or 2 (doubled)."""
    if not (0.0 <= drop_fraction <= 1.0 and 0.0 <= duplicate_fraction <= 1.0):
        raise ValueError('drop and duplicate fractions must be in [0, 1]')
    x = rng.uniform()
    if x < drop_fraction:
        return 0
    if x < drop_fraction + duplicate_fraction:
        return 2
    return 1
