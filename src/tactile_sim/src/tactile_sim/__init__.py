"""The simulated lab: grasp physics, GelSight renderer, fake UR5e / WSG50 / Azure Kinect drivers.

The modules without `_node` in their name import no ROS and are unit-tested on their own
(`test/unit/test_package.py` imports each with ROS blocked); the `*_node` modules are the thin ROS layers that
the scripts in `scripts/` start, and `dataset` writes the labelled sets as rosbags (rosbag and the message
modules, no master).
"""
