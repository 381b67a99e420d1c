"""GelSight frame renderer (no ROS): what the sensor's camera sees of its gel, with ground truth.

A frame is the lit gel (three coloured side lights, slowly drifting and flickering), a grid of dark
markers printed on it, and, while something presses on it, the imprint of the object's surface, shaded by
the lights. The markers follow the gel's surface: they spread radially while the object presses, turn
about the centre of rotation and shift with the gel's twist and shear in the stick region, lag behind at
the contact rim, decay elastically outside the contact, and stretch along their motion under shear. The
imprint follows the object, which may turn further than the gel (rotational slip) or slide (translational
slip). Every effect has a switch in `Effects`.

Image frame: x right, y down, pixels; angles about +z (into the gel) are positive clockwise in the image.
"""
import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np


@dataclass
class SensorConfig:
    """Camera and gel of one sensor model. `PRESETS` holds the two of this lab."""

    name: str = 'mini'
    width: int = 320
    height: int = 240
    fps: float = 25.0
    rows: int = 7
    cols: int = 9
    spacing: float = 43.0          # px between markers; 0 = fit the grid to the image
    dot_radius: float = 8.5        # px
    dot_darkness: float = 0.78     # 0..1, how much light a marker takes away
    dot_edge: float = 4.0          # px over which a dot's edge fades in (the real Mini's: 4-6 px)
    dot_relief: float = 12.0       # grey levels of the side lights' colours on a dot's rim (the print's relief)
    irregularity: float = 0.6      # px, std of the printed grid's position error
    grid_angle: float = 0.0        # rad, rotation of the printed grid
    grid_offset: tuple = (0.0, 0.0)  # px, the printed grid's centre from the image's (within half a spacing)
    mm_per_px: float = 0.058       # gel surface scale (GelSight Mini: ~18.6 mm over 320 px)
    noise_std: float = 1.5         # grey levels of camera noise
    jpeg_quality: int = 85         # MJPEG-like compression, 0 = none
    flicker: float = 0.01          # relative std of the per-frame illumination gain
    drift: float = 3.0             # grey levels per 10 s of slow illumination drift

    def validate(self):
        if self.width < 64 or self.height < 48:
            raise ValueError('image %dx%d is too small (at least 64x48)' % (self.width, self.height))
        if self.rows < 2 or self.cols < 2:
            raise ValueError('the marker grid needs at least 2x2 markers')
        if not 1.0 <= self.dot_radius <= 40.0:
            raise ValueError('dot_radius is %g px; it must be in [1, 40]' % self.dot_radius)
        if not 0.5 <= self.dot_edge <= self.dot_radius:
            raise ValueError('dot_edge is %g px; it must be in [0.5, dot_radius = %g]'
                             % (self.dot_edge, self.dot_radius))
        if not 0.0 <= self.jpeg_quality <= 100:
            raise ValueError('jpeg_quality must be in [0, 100]')
        if max(abs(v) for v in self.grid_offset) > 0.5 * self.grid_spacing():
            raise ValueError('grid_offset (%g, %g) px is more than half a spacing (%g px)' %
                             (self.grid_offset[0], self.grid_offset[1], 0.5 * self.grid_spacing()))

    def grid_spacing(self):
        if self.spacing > 0:
            return self.spacing
        return min(self.width / (self.cols + 0.5), self.height / (self.rows + 0.5))


PRESETS = {
    # GelSight Mini after the usual 15% crop and resize: 320x240 at 25 fps. Its dots as the real recordings show them
    # (../shared/data/gelsight_mini_wiggle, first frames of 15 videos): 7.1-9.9 px radius, 41-44 px apart, 38-48 of
    # them in view, the grid running past the image's edges. 7 rows x 9 columns at 43 px cover the image.
    'mini': SensorConfig(),
    # An R1.5-style GelSight as in the paper: 640x480 at 30 fps, 10 rows x 14 columns.
    'r15': SensorConfig(name='r15', width=640, height=480, fps=30.0, rows=10, cols=14, spacing=0.0, dot_radius=6.5,
                        dot_edge=1.0, dot_relief=0.0, mm_per_px=0.039, noise_std=2.0, jpeg_quality=80),
}


@dataclass
class Effects:
    """Switches for the phenomena a real gel shows."""

    rim_lag: bool = True          # markers at the contact rim lag behind the stick region
    outside_decay: bool = True    # the gel around the contact is dragged along, decaying with distance
    radial_press: bool = True     # markers spread out while the object presses in
    stretch: bool = True          # dots stretch along their motion under shear
    breathing: bool = True        # the indentation changes with the load during the lift
    shading: bool = True          # the imprint of the object, shaded by the lights
    texture: bool = True          # surface texture of the object inside the imprint
    noise: bool = True
    flicker: bool = True
    drift: bool = True
    compression: bool = True


# An elliptic contact whose axes differ by less than this ratio is round: its outline holds almost no angle, and
# under rotational slip its markers follow the gel, not the object.
ROUND_AXIS_RATIO = 1.2


def is_round(shape, half_length, half_width):
    """Whether a contact of this shape and these half axes (px) is round (ROUND_AXIS_RATIO)."""
    short, long_ = sorted((half_length, half_width))
    return shape == 'ellipse' and long_ < ROUND_AXIS_RATIO * short


@dataclass
class Contact:
    """The object's imprint on the gel, in the reference (unloaded) gel frame, pixels."""

    center: tuple = (160.0, 120.0)   # px, also the centre of rotation (the grasp point)
    half_length: float = 80.0        # px, along the object's axis
    half_width: float = 40.0         # px, across it
    axis_angle: float = 0.0          # rad, direction of the object's axis in the image
    shape: str = 'rect'              # 'rect' (flat face), 'ellipse' (rounded), 'strip' (edge or cylinder)
    depth: float = 0.6               # mm, full indentation
    texture_seed: int = 0
    # A moving outline (a mat peeling off, a rounded edge rolling): at GelState.sweep = 1 the contact's outline has
    # moved by this much over the gel, while the object (its texture) has not. It never turns on its own: the outline
    # of a rigid object is fixed to it, so an outline that turns is the object turning.
    sweep_shift: tuple = (0.0, 0.0)  # px
    # Rim adhesion: the share of the object's motion beyond the gel's (rotational or translational slip) that the
    # markers at the contact's rim follow, as the gel there sticks to the slipping object; 0..1.
    adhesion: float = 0.0


@dataclass
class GelState:
    """Everything that moves in one frame."""

    time: float = 0.0
    press: float = 0.0               # 0..1, indentation as a fraction of Contact.depth (0 = no contact)
    gel_angle: float = 0.0           # rad, twist of the gel's stick region about the centre of rotation
    object_angle: float = 0.0        # rad, rotation of the object (its imprint)
    gel_shift: tuple = (0.0, 0.0)    # px, elastic shear of the stick region
    object_shift: tuple = (0.0, 0.0)  # px, shift of the imprint (shear plus translational slip)
    load: float = 0.0                # 0..1, share of the weight carried (drives breathing)
    sweep: float = 0.0               # 0..1, how far the outline has moved (Contact.sweep_shift)
    phase: str = 'no_contact'


@dataclass
class FrameTruth:
    """Ground truth of a rendered frame."""

    time: float
    phase: str
    gel_angle: float
    object_angle: float
    center_of_rotation: tuple
    translation: tuple               # px, shift of the stick region (gel shear)
    reference_markers: np.ndarray    # (N, 2) px, printed positions
    markers: np.ndarray              # (N, 2) px, where the dots are drawn in this frame
    visible: np.ndarray              # (N,) bool, dot centre inside the image
    in_contact: np.ndarray           # (N,) bool, reference position inside the contact
    contact_mask: np.ndarray = field(repr=False, default=None)  # (H, W) bool, the imprint

    def to_dict(self):
        """JSON-friendly summary (markers as lists; the contact mask as its area and bounding box)."""
        ys, xs = np.nonzero(self.contact_mask) if self.contact_mask is not None else ([], [])
        return {
            'time': self.time, 'phase': self.phase, 'gel_angle': self.gel_angle,
            'object_angle': self.object_angle, 'center_of_rotation': list(self.center_of_rotation),
            'translation': list(self.translation), 'markers': np.round(self.markers, 3).tolist(),
            'visible': self.visible.tolist(), 'in_contact': self.in_contact.tolist(),
            'contact_area': int(len(xs)),
            'contact_bbox': [int(min(xs)), int(min(ys)), int(max(xs)), int(max(ys))] if len(xs) else [],
        }


# Light directions (image x, y) of the blue, green and red lights, and how much each colours a slope (BGR).
LIGHTS = ((-1.0, 0.0), (0.0, -1.0), (1.0, 0.0))
LIGHT_GAINS = np.array([[1.0, 0.2, 0.5], [0.2, 1.0, 0.3], [0.6, 0.3, 1.0]], np.float32)


def _light(img, gx, gy):
    """Adds to `img` (BGR, float) the colours the side lights give a surface of slopes (gx, gy) in grey levels."""
    for k, (lx, ly) in enumerate(LIGHTS):
        slope = gx * lx + gy * ly
        for ch in range(3):
            img[..., ch] += LIGHT_GAINS[k, ch] * slope


def _rotation(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


class GelSightRenderer:
    """Renders frames of one sensor with one printed marker grid; deterministic for a given seed."""

    def __init__(self, config=None, effects=None, seed=0):
        self.config = config or PRESETS['mini']
        self.config.validate()
        self.effects = effects or Effects()
        self.rng = np.random.default_rng(seed)
        self.reference = self._print_grid()
        self.dot_radii = self.config.dot_radius * (1.0 + 0.06 * self.rng.standard_normal(len(self.reference)))
        self.background = self._lighting()
        self._drift_color = self.rng.standard_normal(3)
        yy, xx = np.mgrid[0:self.config.height, 0:self.config.width].astype(np.float32)
        self._xx, self._yy = xx, yy
        self._start = None  # time of the first frame: drift grows from there, whatever clock `time` is on

    def _print_grid(self):
        c = self.config
        spacing = c.grid_spacing()
        xs = (np.arange(c.cols) - (c.cols - 1) / 2.0) * spacing
        ys = (np.arange(c.rows) - (c.rows - 1) / 2.0) * spacing
        grid = np.array([(x, y) for y in ys for x in xs], float)
        grid = grid @ _rotation(c.grid_angle).T
        grid += np.array([c.width / 2.0, c.height / 2.0]) + np.asarray(c.grid_offset, float)
        return grid + self.rng.normal(0.0, c.irregularity, grid.shape)

    def _lighting(self):
        """The unloaded gel: three coloured side lights (BGR) falling off across the image."""
        c = self.config
        yy, xx = np.mgrid[0:c.height, 0:c.width].astype(np.float32)
        u, v = xx / c.width, yy / c.height
        jitter = self.rng.uniform(-0.1, 0.1, 6)
        img = np.empty((c.height, c.width, 3), np.float32)
        img[..., 0] = 150 + 55 * (1 - u) * (1 + jitter[0]) + 20 * v         # blue light from the left
        img[..., 1] = 120 + 60 * (1 - v) * (1 + jitter[1]) + 10 * u         # green light from the top
        img[..., 2] = 95 + 70 * u * (1 + jitter[2]) + 30 * v * (1 + jitter[3])  # red light from the right
        # A soft vignette, as the gel is lit from its edges.
        r2 = ((u - 0.5) ** 2 + (v - 0.5) ** 2)
        img *= (1.0 - 0.25 * r2)[..., None]
        return img

    # Geometry -----------------------------------------------------------------------------------------
    @staticmethod
    def _norm_radius(points, center, angle, half_length, half_width, shape):
        """Normalised radius of points in a contact frame: < 1 inside, 1 on the rim."""
        d = (np.asarray(points, float) - np.asarray(center, float)) @ _rotation(angle)
        x, y = d[..., 0] / half_length, d[..., 1] / half_width
        if shape == 'ellipse':
            return np.sqrt(x * x + y * y)
        # Flat faces and edges: a superellipse, nearly a rectangle with rounded corners.
        return (np.abs(x) ** 8 + np.abs(y) ** 8) ** 0.125

    @staticmethod
    def outline_center(contact, state):
        """The centre of the contact's outline on the gel in this frame, before the object's own motion: the
        contact's, moved by its sweep (the outline keeps the contact's axis)."""
        return np.asarray(contact.center, float) + state.sweep * np.asarray(contact.sweep_shift, float)

    def marker_positions(self, contact, state):
        """Where the markers are in this frame (the truth), from the reference grid."""
        p = self.reference
        if contact is None or state.press <= 0.0:
            return p.copy(), np.zeros(len(p), bool)
        e = self.effects
        # The gel turns about the grasp point; what is pressed is the outline's inside, wherever it has swept to.
        center = np.asarray(contact.center, float)
        outline_center = self.outline_center(contact, state)
        rho = self._norm_radius(p, outline_center, contact.axis_angle, contact.half_length, contact.half_width,
                                contact.shape)
        inside = rho <= 1.0
        u = np.zeros_like(p)

        if e.radial_press:
            # Spreading under the indentation: grows towards the rim, decays outside it.
            amplitude = state.press * contact.depth / self.config.mm_per_px * 0.12
            radial = p - outline_center
            norm = np.linalg.norm(radial, axis=1, keepdims=True)
            radial = np.divide(radial, norm, out=np.zeros_like(radial), where=norm > 1e-9)
            profile = np.where(inside, rho, np.exp(-(rho - 1.0) / 0.4))
            u += amplitude * profile[:, None] * radial

        # Rigid motion of the stick region about the centre of rotation, weighted towards the rim and outside.
        weight = np.ones(len(p))
        stick = 0.65
        rim = np.clip((rho - stick) / (1.0 - stick), 0.0, 1.0)
        if e.rim_lag:
            lag = 0.35
            weight = np.where(inside, 1.0 - lag * rim, 1.0 - lag)
        outside_weight = weight * (np.exp(-(rho - 1.0) / 0.35) if e.outside_decay else 0.0)
        weight = np.where(inside, weight, outside_weight)
        moved = (p - center) @ _rotation(state.gel_angle).T + center + np.asarray(state.gel_shift, float)
        u += weight[:, None] * (moved - p)
        if contact.adhesion > 0.0:
            # The rim sticks to the object where it slips on past the gel: the rim's markers follow part of that.
            carried = (p - center) @ _rotation(state.object_angle).T + center + np.asarray(state.object_shift, float)
            share = np.where(inside, contact.adhesion * rim, 0.0)
            u += share[:, None] * (carried - moved)
        return p + u, inside

    def imprint(self, contact, state):
        """The imprint's normalised radius over its bounding box: (rho, (x0, y0, x1, y1)), or None.

        The imprint is the contact's outline (moved by its sweep) turned by the object's angle and shifted with it
        (not with the gel).
        """
        if contact is None or state.press <= 0.0:
            return None
        c = self.config
        center = self.outline_center(contact, state)
        # The object turns about the grasp point and carries the outline with it.
        grasp = np.asarray(contact.center, float)
        center = grasp + _rotation(state.object_angle) @ (center - grasp) + np.asarray(state.object_shift, float)
        angle = contact.axis_angle + state.object_angle
        ext_x = abs(contact.half_length * math.cos(angle)) + abs(contact.half_width * math.sin(angle)) + 4
        ext_y = abs(contact.half_length * math.sin(angle)) + abs(contact.half_width * math.cos(angle)) + 4
        x0, x1 = max(0, int(center[0] - ext_x)), min(c.width, int(center[0] + ext_x) + 2)
        y0, y1 = max(0, int(center[1] - ext_y)), min(c.height, int(center[1] + ext_y) + 2)
        if x1 - x0 < 2 or y1 - y0 < 2:
            # Out of the image, or a sliver at its border too thin to shade: nothing seen.
            return np.zeros((0, 0), np.float32), (0, 0, 0, 0)
        pts = np.stack([self._xx[y0:y1, x0:x1], self._yy[y0:y1, x0:x1]], axis=-1)
        rho = self._norm_radius(pts, center, angle, contact.half_length, contact.half_width, contact.shape)
        return rho.astype(np.float32), (x0, y0, x1, y1)

    # Rendering ----------------------------------------------------------------------------------------
    def scene(self, contact, state, dots=True):
        """The frame before the camera's effects (flicker, noise, compression): (bgr float32 image, contact mask,
        marker positions, which are in contact). Deterministic: it draws no random numbers (its first call starts the
        drift's clock, as render's does). Without `dots`, the markers are not drawn (what the gel shows under them)."""
        c, e = self.config, self.effects
        img = self.background.copy()
        if self._start is None:
            self._start = state.time
        if e.drift:
            elapsed = state.time - self._start
            img += (self._drift_color * c.drift * elapsed / 10.0).astype(np.float32)
        mask = np.zeros((c.height, c.width), bool)
        imprint = self.imprint(contact, state)
        if imprint is not None and imprint[0].size:
            rho, (x0, y0, x1, y1) = imprint
            mask[y0:y1, x0:x1] = rho <= 1.0
            if e.shading:
                self._shade(img[y0:y1, x0:x1], contact, state, rho, x0, y0)

        markers, inside = self.marker_positions(contact, state)
        if dots:
            self._draw_markers(img, markers)
        return img, mask, markers, inside

    def render(self, contact, state):
        """Returns (bgr uint8 image, FrameTruth) for one frame."""
        c, e = self.config, self.effects
        img, mask, markers, inside = self.scene(contact, state)
        if e.flicker:
            img *= 1.0 + c.flicker * self.rng.standard_normal()
        if e.noise:
            img += c.noise_std * self.rng.standard_normal(img.shape, dtype=np.float32)
        out = np.clip(img, 0, 255).astype(np.uint8)
        if e.compression and c.jpeg_quality > 0:
            ok, buf = cv2.imencode('.jpg', out, [cv2.IMWRITE_JPEG_QUALITY, int(c.jpeg_quality)])
            out = cv2.imdecode(buf, cv2.IMREAD_COLOR)

        visible = ((markers[:, 0] >= 0) & (markers[:, 0] < c.width) & (markers[:, 1] >= 0) &
                   (markers[:, 1] < c.height))
        cor = tuple(contact.center) if contact is not None else (float('nan'), float('nan'))
        truth = FrameTruth(time=state.time, phase=state.phase, gel_angle=state.gel_angle,
                           object_angle=state.object_angle, center_of_rotation=cor,
                           translation=tuple(state.gel_shift), reference_markers=self.reference.copy(),
                           markers=markers, visible=visible, in_contact=inside, contact_mask=mask)
        return out, truth

    def _shade(self, img, contact, state, rho, x0, y0):
        """Lights the indentation in `img` (the imprint's box at x0, y0): a flat-topped dent whose slopes catch
        the coloured side lights."""
        e = self.effects
        depth = state.press
        if e.breathing:
            # The grip settles as the weight comes on: the dent deepens a little and wavers.
            depth *= 1.0 + 0.08 * state.load + 0.02 * state.load * math.sin(2 * math.pi * 1.3 * state.time)
        edge = 0.18 if contact.shape != 'ellipse' else 0.6
        t = np.clip((1.0 - rho) / edge, 0.0, 1.0)
        height = depth * t * t * (3.0 - 2.0 * t)
        gy, gx = np.gradient(height.astype(np.float32))
        scale = 900.0 * contact.depth
        _light(img, gx * scale, gy * scale)
        inside = height > 0
        img[inside] += np.array([8.0, 6.0, 14.0], np.float32) * height[inside, None] / max(depth, 1e-6)
        if e.texture:
            # Grain of the object's surface, fixed to the object: it turns and slides with it.
            center = np.asarray(contact.center, float) + np.asarray(state.object_shift, float)
            angle = contact.axis_angle + state.object_angle
            h, w = rho.shape
            xs = self._xx[y0:y0 + h, x0:x0 + w] - center[0]
            ys = self._yy[y0:y0 + h, x0:x0 + w] - center[1]
            along = xs * math.cos(angle) + ys * math.sin(angle)
            across = -xs * math.sin(angle) + ys * math.cos(angle)
            rng = np.random.default_rng(contact.texture_seed)
            f1, f2, ph = rng.uniform(0.15, 0.35), rng.uniform(0.02, 0.06), rng.uniform(0, 2 * math.pi)
            grain = np.sin(across * f1 + 0.4 * np.sin(along * f2) + ph)
            img[inside] += (6.0 * grain[inside] * (height[inside] / max(depth, 1e-6)))[:, None]

    def _draw_markers(self, img, markers):
        """Dark dots with soft edges whose rims catch the side lights, stretched along their displacement when the
        gel shears."""
        c, e = self.config, self.effects
        spacing = c.grid_spacing()
        h, w = img.shape[:2]
        for i, (mx, my) in enumerate(markers):
            r = self.dot_radii[i]
            disp = markers[i] - self.reference[i]
            stretch = 1.0
            direction = (1.0, 0.0)
            mag = float(np.hypot(*disp))
            if e.stretch and mag > 1e-6:
                stretch = min(1.5, 1.0 + 0.6 * mag / spacing)
                direction = (disp[0] / mag, disp[1] / mag)
            ra, rb = r * math.sqrt(stretch), r / math.sqrt(stretch)
            reach = int(math.ceil(max(ra, rb) + 0.5 * c.dot_edge)) + 2
            x0, x1 = max(0, int(mx) - reach), min(w, int(mx) + reach + 2)
            y0, y1 = max(0, int(my) - reach), min(h, int(my) + reach + 2)
            if x0 >= x1 or y0 >= y1:
                continue
            xs = self._xx[y0:y1, x0:x1] - mx
            ys = self._yy[y0:y1, x0:x1] - my
            a = xs * direction[0] + ys * direction[1]
            b = -xs * direction[1] + ys * direction[0]
            # Signed distance to the ellipse's rim, approximately, in pixels; the edge fades in over dot_edge.
            q = np.sqrt((a / ra) ** 2 + (b / rb) ** 2)
            dist = (q - 1.0) * min(ra, rb)
            cover = np.clip(0.5 - dist / c.dot_edge, 0.0, 1.0)
            patch = img[y0:y1, x0:x1]
            patch *= (1.0 - c.dot_darkness * cover)[..., None]
            if c.dot_relief > 0.0 and min(cover.shape) >= 2:
                gy, gx = np.gradient(cover)
                _light(patch, gx * (c.dot_relief * c.dot_edge), gy * (c.dot_relief * c.dot_edge))


def with_sensor(name, **changes):
    """A copy of a preset with some fields changed."""
    if name not in PRESETS:
        raise ValueError('unknown sensor %r; known: %s' % (name, ', '.join(sorted(PRESETS))))
    return replace(PRESETS[name], **changes)
