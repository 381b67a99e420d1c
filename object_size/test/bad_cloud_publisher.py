#!/usr/bin/env python3
"""Publishes malformed PointCloud2 messages on `points` at 2 Hz for the nodelet's bad-input rostest.

`~kind` (str): `no_z` (fields x, y only), `short_data` (data shorter than width x height x point_step),
`float64` (x, y, z as FLOAT64).
"""
import struct

import rospy
from sensor_msgs.msg import PointCloud2, PointField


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
    return msg


def main():
    rospy.init_node('bad_cloud_publisher')
    kind = rospy.get_param('~kind', 'no_z')
    pub = rospy.Publisher('points', PointCloud2, queue_size=2)
    rate = rospy.Rate(2.0)
    while not rospy.is_shutdown():
        msg = make(kind)
        msg.header.stamp = rospy.Time.now()
        pub.publish(msg)
        rate.sleep()


if __name__ == '__main__':
    try:
        main()
    except rospy.ROSInterruptException:
        pass
