#!/usr/bin/env python3
"""Publishes malformed PointCloud2 messages on `points` for the nodelet's bad-input rostest.

`~kind` (str): `no_z` (fields x, y only), `short_data` (data shorter than width x height x point_step),
`float64` (x, y, z as FLOAT64), `big_endian` (is_bigendian set).
`~rate` (float, 5 Hz): clouds per second, within the nodelet's expected input rate so that counting the dropped
clouds as input would show as an OK rate.
`~interleave_good` (bool, false): every other cloud is a well-formed table with a box on it, which is measured.
"""
import struct

import rospy
from sensor_msgs.msg import PointCloud2, PointField


def make_scene():
    """A table 1 m below a camera looking down (the nodelet's default up is -z) and a 10 x 4 x 3 cm box on it."""
    points = []
    for i in range(81):
        for j in range(81):
            x, y = -0.2 + 0.005 * i, -0.2 + 0.005 * j
            on_box = abs(x) <= 0.05 and abs(y) <= 0.02
            points.append((x, y, 0.97 if on_box else 1.0))
    msg = PointCloud2()
    msg.header.frame_id = 'camera'
    msg.height, msg.width = 1, len(points)
    msg.fields = [PointField(n, 4 * i, PointField.FLOAT32, 1) for i, n in enumerate('xyz')]
    msg.point_step = 12
    msg.row_step = 12 * msg.width
    msg.data = b''.join(struct.pack('<3f', *p) for p in points)
    msg.is_dense = True
    return msg


def make(kind):
    msg = PointCloud2()
    msg.header.frame_id = 'camera'
    msg.height, msg.width = 1, 100
    if kind == 'float64':
        msg.fields = [PointField(n, 8 * i, PointField.FLOAT64, 1) for i, n in enumerate('xyz')]
        msg.point_step = 24
        msg.data = struct.pack('<%dd' % 300, *([0.5] * 300))
    else:
        names = 'xy' if kind == 'no_z' else 'xyz'
        msg.fields = [PointField(n, 4 * i, PointField.FLOAT32, 1) for i, n in enumerate(names)]
        msg.point_step = 4 * len(names)
        count = 100 if kind == 'no_z' else 50
        msg.data = struct.pack('<%df' % (count * len(names)), *([0.5] * (count * len(names))))
    msg.row_step = msg.point_step * msg.width
    msg.is_dense = True
    msg.is_bigendian = kind == 'big_endian'
    return msg


def main():
    rospy.init_node('bad_cloud_publisher')
    kind = rospy.get_param('~kind', 'no_z')
    interleave = rospy.get_param('~interleave_good', False)
    pub = rospy.Publisher('points', PointCloud2, queue_size=2)
    rate = rospy.Rate(float(rospy.get_param('~rate', 5.0)))
    good = make_scene()
    n = 0
    while not rospy.is_shutdown():
        msg = good if interleave and n % 2 else make(kind)
        msg.header.stamp = rospy.Time.now()
        pub.publish(msg)
        n += 1
        rate.sleep()


if __name__ == '__main__':
    try:
        main()
    except rospy.ROSInterruptException:
        pass
