"""How much of an object's turn a simulated GelSight frame holds, and how much of it a rigid registration of the
contact map reads (no ROS).

`angle_bound` is the Cramer-Rao bound of the object's angle in one frame: the smallest standard deviation an
unbiased estimator of it can reach from that frame's pixels under the camera's noise alone (Gaussian, the
sensor's noise_std per pixel and channel; the imprint's shift is estimated with it). It says whether the turn is
in the image at all.

`registered_turn` is what a Euclidean ECC registration of the contact map reads between two noise-free frames:
the map rotation_detector registers (ContactMap in contact.cpp: the largest colour change from the free gel over
the channels, the dots left out, a box blur of 0.3 marker spacings, downsized to 160 px across). A turn that is in
the image (a small bound) but that this registration does not read is a model error, not noise: the shading of a
near-round dent under the sensor's fixed lights does not turn with the dent.
"""
import math
from dataclasses import replace

import cv2
import numpy as np

from tactile_sim.renderer import GelSightRenderer


def clean_renderer(scenario, texture=True):
    """The scenario's renderer without the camera's random effects (noise, flicker) and without drift or
    compression; `texture` switches the object's surface grain."""
    effects = replace(scenario.effects, noise=False, flicker=False, drift=False, compression=False,
                      texture=texture)
    return GelSightRenderer(scenario.sensor_config(), effects, seed=scenario.seed)


def _image(renderer, contact, state, dots=True):
    return renderer.scene(contact if state.press > 0 else None, state, dots=dots)[0].astype(np.float64)


def angle_bound(scenario, state, texture=True, step_angle=math.radians(0.2), step_px=0.2):
    """Cramer-Rao bound (deg) of the object's angle in the frame of `state` (a GelState), jointly with the
    imprint's shift; inf where the frame holds no information on it (no contact)."""
    renderer = clean_renderer(scenario, texture)

    def derivative(field, value, step):
        # The frame's central difference in one field of the state (value +- step), per unit of it.
        ahead = _image(renderer, scenario.contact, replace(state, **{field: value + step}))
        behind = _image(renderer, scenario.contact, replace(state, **{field: value - step}))
        return (ahead - behind) / (2 * np.linalg.norm(step))

    shift = np.asarray(state.object_shift, float)
    columns = [derivative('object_angle', state.object_angle, step_angle)]
    columns += [derivative('object_shift', shift, step_px * np.eye(2)[axis]) for axis in range(2)]
    jacobian = np.stack([c.ravel() for c in columns], axis=1)
    information = jacobian.T @ jacobian / scenario.sensor_config().noise_std ** 2
    if not np.all(np.isfinite(information)) or np.linalg.matrix_rank(information) < 3:
        return float('inf')
    return math.degrees(math.sqrt(np.linalg.inv(information)[0, 0]))


def dot_mask(renderer, markers):
    """uint8 mask (255) of the dots at `markers`, two pixels grown, as the detector leaves them out."""
    c = renderer.config
    mask = np.zeros((c.height, c.width), np.uint8)
    for (x, y), radius in zip(markers, renderer.dot_radii):
        if 0 <= x < c.width and 0 <= y < c.height:
            cv2.circle(mask, (int(round(x)), int(round(y))), int(math.ceil(radius)), 255, cv2.FILLED)
    return cv2.dilate(mask, None, iterations=2)


def contact_map(image, reference, dots, spacing):
    """The detector's contact map of `image` against the free gel `reference` (float bgr), leaving out `dots`:
    (map, valid), both float32 at 160 px across."""
    valid = (dots == 0).astype(np.float32)
    change = np.abs(image - reference).max(axis=2).astype(np.float32) * valid
    kernel = max(3, int(spacing * 0.3) | 1)
    share = cv2.blur(valid, (kernel, kernel))
    smooth = cv2.blur(change, (kernel, kernel)) / np.maximum(share, 0.05)
    scale = min(1.0, 160.0 / image.shape[1])
    small = cv2.resize(smooth, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    return small, cv2.resize(share, small.shape[::-1], interpolation=cv2.INTER_AREA)


def registered_turn(scenario, still, turned, dots=True):
    """The turn (deg) a Euclidean ECC registration of the contact map reads from the frame of GelState `still`
    to that of `turned`, both noise-free; with `dots`, the markers are drawn and left out of the map, without,
    not drawn at all. NaN where the registration does not converge."""
    renderer = clean_renderer(scenario)
    contact = scenario.contact
    reference, _, free_markers, _ = renderer.scene(None, replace(still, press=0.0), dots=dots)
    reference = reference.astype(np.float64)
    free_dots = dot_mask(renderer, free_markers) if dots else np.zeros(reference.shape[:2], np.uint8)
    spacing = renderer.config.grid_spacing()

    def frame(state):
        image, mask, markers, _ = renderer.scene(contact, state, dots=dots)
        moved = dot_mask(renderer, markers) if dots else np.zeros_like(free_dots)
        small, valid = contact_map(image.astype(np.float64), reference, moved | free_dots, spacing)
        return small, valid, mask

    template_map, _, mask = frame(still)
    if not mask.any():
        return float('nan')
    scale = template_map.shape[1] / float(mask.shape[1])
    x, y, w, h = cv2.boundingRect(mask.astype(np.uint8))
    x0, y0 = max(0, int(x * scale) - 3), max(0, int(y * scale) - 3)
    x1 = min(template_map.shape[1], int((x + w) * scale) + 3)
    y1 = min(template_map.shape[0], int((y + h) * scale) + 3)
    template = np.ascontiguousarray(template_map[y0:y1, x0:x1])
    image, valid, _ = frame(turned)
    warp = np.array([[1, 0, x0], [0, 1, y0]], np.float32)
    usable = (valid > 0.5).astype(np.uint8) * 255 if dots else None
    try:
        _, warp = cv2.findTransformECC(template, image, warp, cv2.MOTION_EUCLIDEAN,
                                       (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-6), usable, 3)
    except cv2.error:
        return float('nan')
    return math.degrees(math.atan2(warp[1, 0], warp[0, 0]))


def still_and_peak(states, onset_angle=math.radians(0.5)):
    """Indices into a grasp's GelStates: the last frame pressed fully before the object turns by `onset_angle`,
    and the frame of its largest turn; (None, None) where it never turns that far."""
    angles = np.array([abs(s.object_angle) for s in states])
    turned = np.nonzero(angles >= onset_angle)[0]
    if not len(turned):
        return None, None
    pressed = [k for k in range(turned[0]) if states[k].press >= 1.0]
    if not pressed:
        return None, None
    return pressed[-1], int(np.argmax(angles))
