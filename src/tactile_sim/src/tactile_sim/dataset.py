"""Labelled GelSight datasets: one rosbag per simulated grasp, and a labels file.

Each bag holds the frames on `/gelsight/image_raw` (sensor_msgs/Image, bgr8, frame gelsight_optical_frame,
stamped at the sensor's rate) and the ground truth of every frame on `/tactile_sim/truth` (std_msgs/String,
JSON: gel and object angle in rad, centre of rotation and translation in px, phase, marker positions).
`labels.json` lists every grasp: bag, sensor, label (stable / rotational / translational), onset frame,
per-frame angles and the scenario that made it. Needs rosbag and the message Python modules, not a master.
"""
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import rosbag
import rospy
from sensor_msgs.msg import Image
from std_msgs.msg import String

from tactile_sim import episode

IMAGE_TOPIC = '/gelsight/image_raw'
TRUTH_TOPIC = '/tactile_sim/truth'
FRAME_ID = 'gelsight_optical_frame'
START = 1000.0  # s, stamp of every bag's first frame


def plan(n, seed, sensor='both', mix=(0.45, 0.45, 0.10)):
    """The grasps to make: (index, sensor, kind, seed) with the kinds in proportion `mix`."""
    if sensor not in ('mini', 'r15', 'both'):
        raise ValueError("sensor is %r; it must be mini, r15 or both" % sensor)
    rng = np.random.default_rng(seed)
    kinds = rng.choice(episode.KINDS, size=n, p=mix)
    sensors = ['mini', 'r15'] * n if sensor == 'both' else [sensor] * n
    return [(i, sensors[i], str(kinds[i]), int(rng.integers(1 << 31))) for i in range(n)]


def image_message(image, stamp, seq=0, frame_id=FRAME_ID):
    """A bgr8 sensor_msgs/Image of a rendered frame, stamped `stamp` (rospy.Time or seconds)."""
    msg = Image()
    msg.header.stamp = stamp if isinstance(stamp, rospy.Time) else rospy.Time.from_sec(stamp)
    msg.header.seq = seq
    msg.header.frame_id = frame_id
    msg.height, msg.width = image.shape[:2]
    msg.encoding = 'bgr8'
    msg.is_bigendian = 0
    msg.step = msg.width * 3
    msg.data = np.ascontiguousarray(image).tobytes()
    return msg


def grasp_scenario(sensor, kind, seed, hard=False):
    """The scenario of one grasp of a plan() (its sensor, kind and seed). With `hard`, the phenomena of
    episode.HARDER too, from a stream of their own (the rest of the grasp is the default set's)."""
    rng = np.random.default_rng(seed)
    # Two streams: the phenomena added to the harder set later draw apart, so the first ones draw as before.
    harder = (np.random.default_rng([seed, 16]), np.random.default_rng([seed, 16, 2])) if hard else None
    return episode.sample_scenario(rng, sensor, kind, harder=harder)


def labelled_scenario(labels, index):
    """The scenario of grasp `index` of a dataset, from its labels (labels.json): drawn again from the dataset's
    seed, as make_dataset drew it."""
    _, sensor, kind, seed = plan(labels['count'], labels['seed'], labels['sensor'])[index]
    return grasp_scenario(sensor, kind, seed, labels.get('hard', False))


def make_grasp(out_dir, index, sensor, kind, seed, hard=False):
    """Simulates one grasp into `out_dir`/grasp_NNNN.bag; returns its labels entry (see grasp_scenario)."""
    scenario = grasp_scenario(sensor, kind, seed, hard)
    name = 'grasp_%04d.bag' % index
    fps = scenario.sensor_config().fps
    gels, states, frames, inside = [], [], 0, 0
    # LZ4 chunks: half the size of a plain bag (a 200-grasp --hard set is ~14 GB plain).
    with rosbag.Bag(os.path.join(out_dir, name + '.part'), 'w', compression=rosbag.Compression.LZ4) as bag:
        for i, (image, truth, state, gel) in enumerate(episode.simulate(scenario)):
            stamp = rospy.Time.from_sec(START + i / fps)
            bag.write(IMAGE_TOPIC, image_message(image, stamp, i), stamp)
            record = truth.to_dict()
            if gel.phase in ('settle', 'lift', 'hold'):
                inside = max(inside, int(np.count_nonzero(truth.in_contact & truth.visible)))
            record.update(frame=i, slip_translation=state.slip_translation, rotating_slip=state.rotating_slip)
            bag.write(TRUTH_TOPIC, String(data=json.dumps(record)), stamp)
            gels.append(gel)
            states.append(state)
            frames += 1
    os.replace(os.path.join(out_dir, name + '.part'), os.path.join(out_dir, name))
    result = episode.label(gels, states)
    return {
        'bag': name, 'index': index, 'sensor': sensor, 'drawn_as': kind, 'fps': fps, 'frames': frames,
        'width': scenario.sensor_config().width, 'height': scenario.sensor_config().height,
        'label': result['label'], 'onset_frame': result['onset_frame'],
        'peak_angle_deg': math.degrees(result['peak_signed_angle']),
        'angles': [g.object_angle for g in gels], 'gel_angles': [g.gel_angle for g in gels],
        'phases': [g.phase for g in gels], 'rotational_slip': result['rotational_slip'],
        'slip_translation': result['slip_translation'], 'dropped': result['dropped'],
        'markers_inside': inside, 'harder': list(scenario.harder), 'scenario': scenario.to_dict(),
    }


def _make(args):
    return make_grasp(*args)


def make_dataset(out_dir, n, seed, sensor='both', workers=None, progress=None, hard=False):
    """Writes n grasps and labels.json into out_dir, in parallel; returns the labels. With `hard`, the harder set:
    grasps drawn as without it, with episode.HARDER's phenomena added to some (a grasp whose phenomena change its
    class draws again, so it may differ from the default set's)."""
    os.makedirs(out_dir, exist_ok=True)
    jobs = [(out_dir,) + p + (hard,) for p in plan(n, seed, sensor)]
    workers = workers or os.cpu_count() or 1
    entries = []
    start = time.monotonic()
    if workers == 1:
        results = map(_make, jobs)
    else:
        pool = ProcessPoolExecutor(workers)
        results = pool.map(_make, jobs)
    for k, entry in enumerate(results, 1):
        entries.append(entry)
        if progress:
            progress(k, n, time.monotonic() - start)
    if workers != 1:
        pool.shutdown()
    entries.sort(key=lambda e: e['index'])
    labels = {
        'version': 1, 'seed': seed, 'sensor': sensor, 'count': len(entries), 'hard': bool(hard),
        'rotation_threshold_deg': math.degrees(episode.ROTATION_THRESHOLD),
        'onset_angle_deg': math.degrees(episode.ONSET_ANGLE),
        'image_topic': IMAGE_TOPIC, 'truth_topic': TRUTH_TOPIC,
        'angle_convention': 'rad about +z of gelsight_optical_frame (clockwise in the image); object angle',
        'grasps': entries,
    }
    with open(os.path.join(out_dir, 'labels.json.part'), 'w') as f:
        json.dump(labels, f)
    os.replace(os.path.join(out_dir, 'labels.json.part'), os.path.join(out_dir, 'labels.json'))
    return labels
