"""A simulated Azure Kinect above the table (no ROS, numpy only).

Renders the organised point cloud that an Azure Kinect in NFOV unbinned mode, mounted above the table,
would give of the table, the floor around it and one object, by casting one ray per pixel.

Frames and units: metres, radians. The world frame is ``base_link`` (UR5e base, REP-103, z up). The
camera frame is ``depth_camera_link`` with the optical convention of the Azure Kinect ROS driver's point
cloud: z out of the lens, x right and y down in the image. A point ``p_cam`` maps to
``p_base = R p_cam + t`` with the camera's ``rotation`` R and ``translation`` t (the tf
base_link -> depth_camera_link).

Camera model (``KinectCamera``): pinhole, no lens distortion, 640 x 576 pixels, fx = fy = 504 px,
cx = 319.5, cy = 287.5 (the optical axis through the image centre; pixel (u, v) looks along
((u - cx) / fx, (v - cy) / fy, 1)). That is 64.8 x 59.5 degrees for the rectified pinhole image (the
75 x 65 degrees of the data sheet include the lens distortion that the driver's cloud undoes), a pixel
footprint of 2.0 mm at 1 m. Valid depth z in [0.5, 3.86] m. The NFOV valid region is a hexagon: with
nu = (u - cx) / (W / 2) and nv = (v - cy) / (H / 2) a pixel is inside iff |nu| + corner_cut |nv| <= 1
(corner_cut = 0.45: full width in the middle row, 55 % of it in the top and bottom rows, ~22 % of the
pixels invalid). Default mount: 1 m above the table looking straight down at (0.6, 0): translation
(0.6, 0, table height + 1), roll/pitch/yaw (pi, 0, -pi/2) (R = Rz(yaw) Ry(pitch) Rx(roll), as tf), which
puts image right along -y of base_link and image down along -x (the robot at the bottom of the image).

Scene: the table is a box from the floor (z = -0.75) up to its top z = ``height`` (default 0.0) over
x in [0.2, 1.0], y in [-0.5, 0.5]; the floor is the plane z = -0.75. The object (``SceneObject``) is a
``box`` or ``bar`` (length along its own x, width along y, height along z; slab intersection) or a
``cylinder`` lying on its side (axis along its own x, cross-section an ellipse of semi-axes width / 2
and height / 2, i.e. a circle of diameter width = height; quadratic plus the end-cap slab). It lies on
the table with the centre of its footprint at (x, y), turned by yaw about z, its geometric centre half
its height above the table; a full 3D pose (``z`` and ``orientation``) replaces that, e.g. while lifted.

Noise model (``NoiseModel``, only with ``noise=True``):
- range noise: Gaussian along the ray, sigma(r) = sigma0 + sigma2 r^2 with r the range in m
  (defaults 1 mm + 1 mm/m^2: 2.0 mm at 1 m, 4.1 mm at 1.75 m, 15.9 mm at 3.86 m);
- depth quantisation: z is rounded to ``depth_step`` (1 mm, the driver's uint16 millimetre depth image),
  adding depth_step^2 / 12 to the variance (std 2.02 mm instead of 2.0 mm at 1 m);
- flying pixels: a pixel whose true range differs from a 4-neighbour's by more than
  edge_abs + edge_rel r (5 mm + 1 % of the range) is at a depth discontinuity and is invalidated (both
  sides of the jump, as the sensor's invalidation filter does); a fraction ``flying_fraction`` (default 0)
  of them is instead kept at a range drawn uniformly between the nearest and farthest range of its 3x3
  neighbourhood (the mixed-pixel outliers that slip through on a real sensor);
- grazing incidence: |cos| of the angle between the ray and the surface normal < min_cos_incidence
  (0.1, about 84 degrees) gives no return;
- dropouts: a fraction ``dropout`` (0.5 %) of the pixels, uniformly at random.
Without noise the cloud is the exact ray-cast geometry; the field-of-view hexagon and the depth range
still apply. Deterministic for a given seed: the same random numbers are drawn whatever the scene.
"""
import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Optional, Tuple

import numpy as np

from tactile_regrasp_common.transforms import (matrix_to_quaternion, quaternion_to_matrix, rpy_to_matrix,
                                               rpy_to_quaternion)

SHAPES = ('box', 'cylinder', 'bar')

# Per-pixel ground-truth labels.
LABEL_INVALID = 0
LABEL_TABLE = 1      # table top, table sides or floor
LABEL_OBJECT = 2

# Per-pixel surface hit by the ray, before any invalidation.
SURFACE_NONE = 0
SURFACE_FLOOR = 1
SURFACE_TABLE_TOP = 2
SURFACE_TABLE_SIDE = 3
SURFACE_OBJECT = 4

DEFAULT_CAMERA_RPY = (math.pi, 0.0, -math.pi / 2)
DEFAULT_CAMERA_HEIGHT = 1.0   # m above the table top

# Keeps ray directions away from exact zeros in the slab divisions (no 0 * inf = nan).
_TINY = 1e-12


def _finite(name, value):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError('%s is %r; it must be a finite number' % (name, value))
    return value


def _color(name, value):
    rgb = tuple(int(c) for c in value)
    if len(rgb) != 3 or not all(0 <= c <= 255 for c in rgb):
        raise ValueError('%s is %r; it must be three integers in [0, 255]' % (name, value))
    return rgb


@dataclass
class Table:
    """The table (a box from the floor up to its top) and the floor around it, in base_link."""

    height: float = 0.0        # m, z of the table top; the top plane is z = height
    x_min: float = 0.2         # m, table top extent in base_link
    x_max: float = 1.0
    y_min: float = -0.5
    y_max: float = 0.5
    floor_z: float = -0.75     # m, the floor plane; below the table top
    top_color: Tuple[int, int, int] = (185, 150, 110)
    side_color: Tuple[int, int, int] = (140, 110, 80)
    floor_color: Tuple[int, int, int] = (105, 105, 110)

    def validate(self):
        """Raises ValueError naming the first bad field."""
        for name in ('height', 'x_min', 'x_max', 'y_min', 'y_max', 'floor_z'):
            _finite('table ' + name, getattr(self, name))
        if not self.x_min < self.x_max:
            raise ValueError('table x_min (%g) must be below x_max (%g)' % (self.x_min, self.x_max))
        if not self.y_min < self.y_max:
            raise ValueError('table y_min (%g) must be below y_max (%g)' % (self.y_min, self.y_max))
        if not self.floor_z < self.height:
            raise ValueError('floor_z (%g) must be below the table height (%g)' % (self.floor_z, self.height))
        for name in ('top_color', 'side_color', 'floor_color'):
            _color('table ' + name, getattr(self, name))

    @property
    def plane(self):
        """(a, b, c, d) of the table top a x + b y + c z + d = 0 in base_link, normal up."""
        return np.array([0.0, 0.0, 1.0, -self.height])

    def contains(self, x, y):
        return self.x_min <= x <= self.x_max and self.y_min <= y <= self.y_max


@dataclass
class SceneObject:
    """The object on (or above) the table.

    ``box`` / ``bar``: length along its own x, width along y, height along z. ``cylinder``: lying on its side,
    axis along its own x, width = height = diameter (an elliptic cross-section if they differ). Default
    pose: on the table, footprint centre at (x, y), yaw about z. ``z`` (its geometric centre in base_link)
    and ``orientation`` (quaternion x, y, z, w of its frame in base_link) override that when set.
    """

    shape: str = 'box'
    length: float = 0.25       # m, (0, 2]
    width: float = 0.04        # m, (0, 2]
    height: float = 0.04       # m, (0, 2]
    x: float = 0.6             # m, base_link
    y: float = 0.0             # m, base_link
    yaw: float = 0.3           # rad, about z of base_link
    z: Optional[float] = None  # m, geometric centre; None: on the table (table height + height / 2)
    orientation: Optional[Tuple[float, float, float, float]] = None   # None: yaw only
    color: Tuple[int, int, int] = (200, 55, 40)

    KEYS = ('shape', 'length', 'width', 'height', 'x', 'y', 'yaw', 'z', 'orientation', 'color')

    def validate(self):
        """Raises ValueError naming the first bad field."""
        if self.shape not in SHAPES:
            raise ValueError('shape is %r; it must be one of %s' % (self.shape, ', '.join(SHAPES)))
        for name in ('length', 'width', 'height'):
            value = _finite(name, getattr(self, name))
            if not 0.0 < value <= 2.0:
                raise ValueError('%s is %g m; it must be in (0, 2]' % (name, value))
        for name in ('x', 'y', 'yaw'):
            _finite(name, getattr(self, name))
        if self.z is not None:
            _finite('z', self.z)
        if self.orientation is not None:
            if len(self.orientation) != 4:
                raise ValueError('orientation is %r; it must be a quaternion (x, y, z, w)' % (self.orientation,))
            quaternion_to_matrix(self.orientation)
        _color('color', self.color)

    @classmethod
    def from_dict(cls, values):
        """From a parameter dict; missing keys take the defaults, unknown keys (mass, friction...) are ignored.

        Raises ValueError naming the bad key.
        """
        if not isinstance(values, dict):
            raise ValueError('the object description must be a dict with keys %s, not %r'
                             % (', '.join(cls.KEYS[:7]), values))
        kwargs = {}
        for key in cls.KEYS:
            if key not in values:
                continue
            value = values[key]
            try:
                if key == 'shape':
                    value = str(value)
                elif key in ('orientation', 'color'):
                    value = tuple(float(v) if key == 'orientation' else int(v) for v in value)
                elif not (key == 'z' and value is None):
                    if isinstance(value, bool):
                        raise TypeError('a bool')
                    value = float(value)
            except (TypeError, ValueError) as err:
                raise ValueError('object key %r is %r: %s' % (key, values[key], err))
            kwargs[key] = value
        obj = cls(**kwargs)
        obj.validate()
        return obj

    def with_pose(self, position, quaternion):
        """A copy at a full 3D pose: geometric centre ``position`` (x, y, z), ``quaternion`` (x, y, z, w)."""
        rot = quaternion_to_matrix(quaternion)
        yaw = math.atan2(rot[1, 0], rot[0, 0])
        return replace(self, x=float(position[0]), y=float(position[1]), z=float(position[2]), yaw=yaw,
                       orientation=tuple(float(v) for v in quaternion))

    def pose(self, table_height=0.0):
        """(centre (3,), R (3, 3)) of the object frame in base_link; R's columns are its axes."""
        z = table_height + self.height / 2 if self.z is None else self.z
        rot = rpy_to_matrix(0.0, 0.0, self.yaw) if self.orientation is None else quaternion_to_matrix(self.orientation)
        return np.array([self.x, self.y, z], dtype=float), rot


@dataclass
class Scene:
    table: Table = field(default_factory=Table)
    obj: Optional[SceneObject] = field(default_factory=SceneObject)   # None: an empty table


@dataclass
class NoiseModel:
    """Sensor imperfections; see the module docstring."""

    sigma0: float = 0.001            # m, range noise at zero range
    sigma2: float = 0.001            # m / m^2, growth with the square of the range
    depth_step: float = 0.001        # m, depth quantisation (0: none)
    dropout: float = 0.005           # fraction of pixels lost at random, [0, 1]
    edge_abs: float = 0.005          # m, depth-discontinuity threshold ...
    edge_rel: float = 0.01           # ... plus this fraction of the range
    min_cos_incidence: float = 0.1   # no return below this |cos| of the incidence angle, [0, 1)
    flying_fraction: float = 0.0     # of the discontinuity pixels, kept at a mixed range, [0, 1]

    def sigma(self, r):
        """Standard deviation (m) of the range noise at range r (m)."""
        return self.sigma0 + self.sigma2 * np.square(r)

    def measured_sigma(self, r):
        """Standard deviation (m) of the measured range at r on a surface facing the camera, quantisation included."""
        return np.sqrt(np.square(self.sigma(r)) + self.depth_step ** 2 / 12.0)

    def validate(self):
        for name in ('sigma0', 'sigma2', 'depth_step', 'edge_abs', 'edge_rel'):
            if not _finite(name, getattr(self, name)) >= 0:
                raise ValueError('%s is %g; it must be >= 0' % (name, getattr(self, name)))
        for name in ('dropout', 'flying_fraction'):
            if not 0.0 <= _finite(name, getattr(self, name)) <= 1.0:
                raise ValueError('%s is %g; it must be in [0, 1]' % (name, getattr(self, name)))
        if not 0.0 <= _finite('min_cos_incidence', self.min_cos_incidence) < 1.0:
            raise ValueError('min_cos_incidence is %g; it must be in [0, 1)' % self.min_cos_incidence)


class KinectCamera(object):
    """Intrinsics and mount of the simulated depth camera (NFOV unbinned); see the module docstring."""

    def __init__(self, translation=(0.6, 0.0, DEFAULT_CAMERA_HEIGHT), rotation=None, fx=504.0, fy=504.0,
                 cx=319.5, cy=287.5, width=640, height=576, min_depth=0.5, max_depth=3.86, corner_cut=0.45):
        self.translation = np.array([_finite('camera translation', v) for v in translation], dtype=float)
        if self.translation.shape != (3,):
            raise ValueError('camera translation must have 3 values, not %r' % (translation,))
        rot = rpy_to_matrix(*DEFAULT_CAMERA_RPY) if rotation is None else np.array(rotation, dtype=float)
        if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
            raise ValueError('camera rotation must be a proper 3x3 rotation matrix')
        self.rotation = rot
        self.fx, self.fy = _finite('fx', fx), _finite('fy', fy)
        self.cx, self.cy = _finite('cx', cx), _finite('cy', cy)
        self.width, self.height = int(width), int(height)
        self.min_depth, self.max_depth = _finite('min_depth', min_depth), _finite('max_depth', max_depth)
        self.corner_cut = _finite('corner_cut', corner_cut)
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError('fx and fy must be > 0 (are %g, %g)' % (self.fx, self.fy))
        if not (self.width > 0 and self.height > 0):
            raise ValueError('width and height must be > 0')
        if not 0 < self.min_depth < self.max_depth:
            raise ValueError('need 0 < min_depth (%g) < max_depth (%g)' % (self.min_depth, self.max_depth))
        if not self.corner_cut >= 0:
            raise ValueError('corner_cut must be >= 0')
        self._rays = None
        self._fov = None

    @classmethod
    def from_rpy(cls, translation, roll, pitch, yaw, **kwargs):
        return cls(translation, rpy_to_matrix(_finite('camera roll', roll), _finite('camera pitch', pitch),
                                              _finite('camera yaw', yaw)), **kwargs)

    @classmethod
    def from_quaternion(cls, translation, quaternion, **kwargs):
        return cls(translation, quaternion_to_matrix(quaternion), **kwargs)

    @property
    def quaternion(self):
        """(x, y, z, w) of the rotation base_link -> depth_camera_link."""
        return matrix_to_quaternion(self.rotation)

    @property
    def shape(self):
        return (self.height, self.width)

    @property
    def rays(self):
        """(H, W, 3) unit ray directions in the camera frame (read-only, cached)."""
        if self._rays is None:
            self._make_rays()
        return self._rays

    def _make_rays(self):
        if self._rays is None:
            u = (np.arange(self.width) - self.cx) / self.fx
            v = (np.arange(self.height) - self.cy) / self.fy
            rays = np.empty((self.height, self.width, 3))
            rays[..., 0] = u[None, :]
            rays[..., 1] = v[:, None]
            rays[..., 2] = 1.0
            rays /= np.linalg.norm(rays, axis=2, keepdims=True)
            self._rays_soa = np.ascontiguousarray(rays.reshape(-1, 3).T)
            rays.flags.writeable = False
            self._rays_soa.flags.writeable = False
            self._rays = rays

    @property
    def rays_soa(self):
        """(3, H * W) the same unit rays, one row per axis (read-only, cached)."""
        self._make_rays()
        return self._rays_soa

    @property
    def fov_mask(self):
        """(H, W) bool, True inside the hexagonal NFOV valid region."""
        if self._fov is None:
            nu = np.abs(np.arange(self.width) - self.cx) / (self.width / 2.0)
            nv = np.abs(np.arange(self.height) - self.cy) / (self.height / 2.0)
            fov = nu[None, :] + self.corner_cut * nv[:, None] <= 1.0
            fov.flags.writeable = False
            self._fov = fov
        return self._fov

    def footprint(self, distance):
        """Size (m) of one pixel at ``distance`` (m) along the optical axis."""
        return distance / min(self.fx, self.fy)

    def to_base(self, points):
        """Points (..., 3) in the camera frame -> base_link (float64)."""
        return np.asarray(points, dtype=float) @ self.rotation.T + self.translation

    def from_base(self, points):
        """Points (..., 3) in base_link -> camera frame (float64)."""
        return (np.asarray(points, dtype=float) - self.translation) @ self.rotation

    def project(self, points_cam):
        """Pixel coordinates (u, v) (..., 2) of camera-frame points."""
        p = np.asarray(points_cam, dtype=float)
        return np.stack([self.fx * p[..., 0] / p[..., 2] + self.cx, self.fy * p[..., 1] / p[..., 2] + self.cy], -1)


def check_scene(scene, camera):
    """Raises ValueError if the scene is inconsistent or the camera is inside it."""
    scene.table.validate()
    if scene.obj is not None:
        scene.obj.validate()
    o = camera.translation
    t = scene.table
    if not o[2] > t.floor_z:
        raise ValueError('the camera (z = %g) must be above the floor (z = %g)' % (o[2], t.floor_z))
    if t.x_min <= o[0] <= t.x_max and t.y_min <= o[1] <= t.y_max and o[2] <= t.height:
        raise ValueError('the camera (%g, %g, %g) is inside the table' % tuple(o))


@dataclass
class RenderResult:
    points: np.ndarray       # (H, W, 3) float32, camera frame, NaN where invalid
    rgb: np.ndarray          # (H, W, 3) uint8, 0 where invalid
    label: np.ndarray        # (H, W) uint8: LABEL_INVALID / LABEL_TABLE / LABEL_OBJECT
    surface: np.ndarray      # (H, W) uint8: SURFACE_* hit by the ray, before invalidation
    true_range: np.ndarray   # (H, W) float64, noise-free range (m) to that surface, inf for none


def _slabs(o, d, lo, hi):
    """Rays o + t d (d: (3, N), no zero components) against the box [lo, hi].

    Returns (t_in, t_out, axis): entry and exit parameters and the axis of the entered face.
    """
    t_in = t_out = axis = None
    for i in range(3):
        inv = 1.0 / d[i]
        a = (lo[i] - o[i]) * inv
        b = (hi[i] - o[i]) * inv
        tmin = np.minimum(a, b)
        tmax = np.maximum(a, b)
        if i == 0:
            t_in, t_out, axis = tmin, tmax, np.zeros(len(tmin), dtype=np.uint8)
        else:
            later = tmin > t_in
            axis[later] = i
            t_in = np.where(later, tmin, t_in)
            t_out = np.minimum(t_out, tmax)
    return t_in, t_out, axis


def _axis_cos(d, axis):
    """|cos| of the incidence on a face normal to ``axis``: |d[axis]| per ray."""
    return np.abs(np.where(axis == 0, d[0], np.where(axis == 1, d[1], d[2])))


def _hit_box(o, d, half):
    """Box centred at the origin with half extents ``half``: (t or inf, |cos| of incidence)."""
    half = np.asarray(half, dtype=float)
    t_in, t_out, axis = _slabs(o, d, -half, half)
    hit = (t_in <= t_out) & (t_in > 0)
    return np.where(hit, t_in, np.inf), _axis_cos(d, axis)


def _hit_cylinder(o, d, half_length, a, b):
    """Cylinder along x, |x| <= half_length, (y / a)^2 + (z / b)^2 <= 1: (t or inf, |cos| of incidence)."""
    oy, oz = o[1] / a, o[2] / b
    dy, dz = d[1] / a, d[2] / b
    qa = dy * dy + dz * dz
    qb = 2.0 * (oy * dy + oz * dz)
    qc = oy * oy + oz * oz - 1.0
    disc = qb * qb - 4.0 * qa * qc
    root = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide='ignore', invalid='ignore'):
        tc_in = (-qb - root) / (2.0 * qa)
        tc_out = (-qb + root) / (2.0 * qa)
    # A ray parallel to the axis (qa = 0) is inside the infinite cylinder for all t or for none.
    parallel = qa < 1e-18
    if parallel.any():
        tc_in = np.where(parallel, np.where(qc <= 0, -np.inf, np.inf), tc_in)
        tc_out = np.where(parallel, np.where(qc <= 0, np.inf, -np.inf), tc_out)
    miss = (disc < 0) & ~parallel
    tx1 = (-half_length - o[0]) / d[0]
    tx2 = (half_length - o[0]) / d[0]
    tx_in = np.minimum(tx1, tx2)
    tx_out = np.maximum(tx1, tx2)
    t_in = np.maximum(tc_in, tx_in)
    t_out = np.minimum(tc_out, tx_out)
    hit = ~miss & (t_in <= t_out) & (t_in > 0)
    t = np.where(hit, t_in, np.inf)
    # Incidence: on the end cap where the slab was entered last, else on the curved surface.
    tt = np.where(hit, t_in, 0.0)
    ny = (o[1] + tt * d[1]) / (a * a)
    nz = (o[2] + tt * d[2]) / (b * b)
    with np.errstate(divide='ignore', invalid='ignore'):
        cos_side = np.abs(ny * d[1] + nz * d[2]) / np.sqrt(ny * ny + nz * nz)
    cos = np.where(tx_in >= tc_in, np.abs(d[0]), np.nan_to_num(cos_side))
    return t, cos


def _discontinuities(r, thr):
    """(H, W) bool: pixels whose range jumps by more than thr against a 4-neighbour."""
    edge = np.zeros(r.shape, dtype=bool)
    with np.errstate(invalid='ignore'):
        jump = np.abs(r[:, 1:] - r[:, :-1]) > np.minimum(thr[:, 1:], thr[:, :-1])
        edge[:, 1:] |= jump
        edge[:, :-1] |= jump
        jump = np.abs(r[1:, :] - r[:-1, :]) > np.minimum(thr[1:, :], thr[:-1, :])
        edge[1:, :] |= jump
        edge[:-1, :] |= jump
    return edge


def _neighbourhood_min_max(r):
    """(H, W) min and max of the finite ranges in each 3x3 neighbourhood (the pixel's own if none)."""
    h, w = r.shape
    own = np.where(np.isfinite(r), r, np.nan)
    pad = np.pad(own, 1, constant_values=np.nan)
    stack = np.stack([pad[i:i + h, j:j + w] for i in range(3) for j in range(3)])
    with warnings.catch_warnings():
        # All-NaN neighbourhoods (no return around) are expected; they stay NaN.
        warnings.simplefilter('ignore', RuntimeWarning)
        lo = np.nanmin(stack, axis=0)
        hi = np.nanmax(stack, axis=0)
    return lo, hi


def _as_rng(rng):
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(rng)


def _cast_floor(o, d, table, t_best, surface, cos_inc):
    """Intersects the rays with the floor, seen from above, and keeps the hits nearer than the best so far.

    Updates ``t_best``, ``surface`` and ``cos_inc`` in place.
    """
    if o[2] > table.floor_z:
        t = np.where(d[2] < 0, (table.floor_z - o[2]) / d[2], np.inf)
        closer = t < t_best
        t_best[closer] = t[closer]
        surface[closer] = SURFACE_FLOOR
        cos_inc[closer] = np.abs(d[2][closer])


def _cast_table(o, d, table, t_best, surface, cos_inc):
    """Intersects the rays with the table (a box from the floor to its top) and keeps the nearer hits.

    A hit on the top face counts as the table top, any other face as a table side. Updates ``t_best``,
    ``surface`` and ``cos_inc`` in place.
    """
    lo = np.array([table.x_min, table.y_min, table.floor_z])
    hi = np.array([table.x_max, table.y_max, table.height])
    t_in, t_out, axis = _slabs(o, d, lo, hi)
    closer = (t_in <= t_out) & (t_in > 0) & (t_in < t_best)
    t_best[closer] = t_in[closer]
    surface[closer] = np.where(axis[closer] == 2, SURFACE_TABLE_TOP, SURFACE_TABLE_SIDE)
    cos_inc[closer] = _axis_cos(d[:, closer], axis[closer])


def _cast_object(o, d, obj, table_height, t_best, surface, cos_inc):
    """Intersects the rays with the object and keeps the nearer hits.

    Works in the object's own frame and only for the rays that pass its bounding sphere. Updates ``t_best``,
    ``surface`` and ``cos_inc`` in place.
    """
    centre, rot = obj.pose(table_height)
    rel = centre - o
    along = rel @ d
    radius = 0.5 * math.sqrt(obj.length ** 2 + obj.width ** 2 + obj.height ** 2) + 1e-6
    near = rel @ rel - along * along <= radius * radius
    near &= (along > 0) | (rel @ rel <= radius * radius)
    idx = np.flatnonzero(near)
    if idx.size:
        o_obj = rot.T @ (o - centre)
        d_obj = rot.T @ d[:, idx]
        d_obj[np.abs(d_obj) < _TINY] = _TINY
        if obj.shape == 'cylinder':
            t, cos = _hit_cylinder(o_obj, d_obj, obj.length / 2, obj.width / 2, obj.height / 2)
        else:
            t, cos = _hit_box(o_obj, d_obj, (obj.length / 2, obj.width / 2, obj.height / 2))
        closer = t < t_best[idx]
        sel = idx[closer]
        t_best[sel] = t[closer]
        surface[sel] = SURFACE_OBJECT
        cos_inc[sel] = cos[closer]


def _cast_rays(scene, camera):
    """Casts one ray per pixel at the floor, the table and the object, keeping the nearest hit.

    Returns flat (H * W,) arrays: the range to the surface hit (inf for none), which surface (SURFACE_*)
    and the |cos| of the incidence angle there.
    """
    n_pix = camera.shape[0] * camera.shape[1]
    # Structure of arrays (3, N): contiguous rows keep the per-axis arithmetic fast.
    d = camera.rotation @ camera.rays_soa
    d[np.abs(d) < _TINY] = _TINY
    o = camera.translation
    table = scene.table

    t_best = np.full(n_pix, np.inf)
    surface = np.zeros(n_pix, dtype=np.uint8)
    cos_inc = np.zeros(n_pix)
    _cast_floor(o, d, table, t_best, surface, cos_inc)
    _cast_table(o, d, table, t_best, surface, cos_inc)
    if scene.obj is not None:
        _cast_object(o, d, scene.obj, table.height, t_best, surface, cos_inc)
    return t_best, surface, cos_inc


def _add_noise(t_best, hit, valid, cos_inc, z_unit, shape, model, rng):
    """Applies the sensor imperfections of ``model`` to the true ranges ``t_best`` of an (H, W) image.

    Range noise, invalidation at depth discontinuities (or a mixed range for the kept flying pixels),
    random dropouts, no return at grazing incidence, depth quantisation. Returns the measured ranges and
    the validity mask, which is ``valid`` narrowed in place.
    """
    model.validate()
    h, w = shape
    n_pix = h * w
    gen = _as_rng(rng)
    # Always the same draws, in the same order: reproducible for a seed whatever the scene.
    gauss = gen.standard_normal(n_pix)
    drop = gen.random(n_pix)
    fly_pick = gen.random(n_pix)
    fly_mix = gen.random(n_pix)
    r_map = t_best.reshape(h, w)
    edge = _discontinuities(r_map, model.edge_abs + model.edge_rel * r_map).reshape(-1)
    r_hit = np.where(hit, t_best, 0.0)
    r = np.where(hit, r_hit + model.sigma(r_hit) * gauss, np.inf)
    flying = edge & (fly_pick < model.flying_fraction)
    valid &= ~edge | flying
    if model.flying_fraction > 0:
        near_r, far_r = _neighbourhood_min_max(r_map)
        mixed = (near_r + fly_mix.reshape(h, w) * (far_r - near_r)).reshape(-1)
        flying &= np.isfinite(mixed)
        r = np.where(flying, mixed, r)
    valid &= drop >= model.dropout
    valid &= cos_inc >= model.min_cos_incidence
    valid &= r > 0
    if model.depth_step > 0:
        zq = np.round(np.where(valid, r, 0.0) * z_unit / model.depth_step) * model.depth_step
        r = np.where(valid, zq / z_unit, r)
    return r, valid


def _colours(scene, surface, cos_inc, valid):
    """(H * W, 3) uint8 colour per pixel: the colour of the surface hit, shaded, 0 where invalid."""
    table = scene.table
    colors = np.zeros((5, 3))
    colors[SURFACE_FLOOR] = table.floor_color
    colors[SURFACE_TABLE_TOP] = table.top_color
    colors[SURFACE_TABLE_SIDE] = table.side_color
    if scene.obj is not None:
        colors[SURFACE_OBJECT] = scene.obj.color
    # Lambert-like shading with the light at the camera; no clipping needed (shade <= 1).
    shade = 0.55 + 0.45 * np.minimum(cos_inc, 1.0)
    rgb = (colors[surface] * shade[:, None] + 0.5).astype(np.uint8)
    rgb[~valid] = 0
    return rgb


def render(scene, camera, rng=None, noise=True, noise_model=None):
    """Ray-casts the scene; returns a RenderResult (cloud in the camera frame plus ground truth).

    ``rng``: a numpy Generator or a seed (None: fresh entropy). ``noise=False`` gives the exact geometry.
    """
    model = NoiseModel() if noise_model is None else noise_model
    h, w = camera.shape
    rays_cam = camera.rays.reshape(-1, 3)
    z_unit = rays_cam[:, 2]
    t_best, surface, cos_inc = _cast_rays(scene, camera)

    hit = np.isfinite(t_best)
    valid = hit & camera.fov_mask.reshape(-1)
    r = t_best
    if noise:
        r, valid = _add_noise(t_best, hit, valid, cos_inc, z_unit, (h, w), model, rng)

    with np.errstate(invalid='ignore'):
        z = r * z_unit
        valid &= (z >= camera.min_depth) & (z <= camera.max_depth)

    points = (rays_cam * np.where(valid, r, np.nan)[:, None]).astype(np.float32)
    label = np.zeros(h * w, dtype=np.uint8)
    label[valid] = LABEL_TABLE
    label[valid & (surface == SURFACE_OBJECT)] = LABEL_OBJECT
    rgb = _colours(scene, surface, cos_inc, valid)
    return RenderResult(points=points.reshape(h, w, 3), rgb=rgb.reshape(h, w, 3), label=label.reshape(h, w),
                        surface=surface.reshape(h, w), true_range=t_best.reshape(h, w))


def render_cloud(scene, camera, rng=None, noise=True, rgb=False, labels=False, noise_model=None):
    """(H, W, 3) float32 cloud in depth_camera_link, NaN where invalid.

    With ``rgb`` and/or ``labels`` returns a tuple (points[, rgb (H, W, 3) uint8][, label (H, W) uint8]).
    """
    res = render(scene, camera, rng, noise, noise_model)
    if not (rgb or labels):
        return res.points
    out = (res.points,)
    if rgb:
        out += (res.rgb,)
    if labels:
        out += (res.label,)
    return out


@dataclass
class ObjectTruth:
    """What an ideal size estimator outputs for the scene, in base_link."""

    length: float            # m, the longer in-plane extent, along ``axis``
    width: float             # m, the shorter in-plane extent
    height: float            # m, top of the object above the table
    centre: np.ndarray       # (3,) geometric centre
    axis: np.ndarray         # (3,) unit principal axis projected on the table plane (sign: yaw in (-pi/2, pi/2])
    yaw: float               # rad, of the axis about z
    quaternion: np.ndarray   # (x, y, z, w): x along the axis, z up (the ObjectDimensions pose)
    table_plane: np.ndarray  # (a, b, c, d), normal up


def object_truth(scene):
    """The true dimensions and pose of ``scene.obj`` (what ObjectDimensions should say)."""
    obj = scene.obj
    if obj is None:
        raise ValueError('the scene has no object')
    table = scene.table
    centre, rot = obj.pose(table.height)
    length, width, axis = obj.length, obj.width, rot[:, 0]
    if width > length:
        length, width, axis = width, length, rot[:, 1]
    horizontal = np.array([axis[0], axis[1], 0.0])
    norm = np.linalg.norm(horizontal)
    horizontal = horizontal / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])
    yaw = math.atan2(horizontal[1], horizontal[0])
    if yaw > math.pi / 2:
        yaw -= math.pi
    elif yaw <= -math.pi / 2:
        yaw += math.pi
    horizontal = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    # Top: the highest point of the shape above its centre.
    hl, hw, hh = obj.length / 2, obj.width / 2, obj.height / 2
    if obj.shape == 'cylinder':
        rise = abs(rot[2, 0]) * hl + math.hypot(rot[2, 1] * hw, rot[2, 2] * hh)
    else:
        rise = abs(rot[2, 0]) * hl + abs(rot[2, 1]) * hw + abs(rot[2, 2]) * hh
    height = centre[2] + rise - table.height
    quaternion = rpy_to_quaternion(0.0, 0.0, yaw)
    return ObjectTruth(length=length, width=width, height=height, centre=centre, axis=horizontal, yaw=yaw,
                       quaternion=quaternion, table_plane=table.plane)
