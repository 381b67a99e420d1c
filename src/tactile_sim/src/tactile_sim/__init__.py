"""The simulated lab: grasp physics, GelSight renderer, fake UR5e / WSG50 / Azure Kinect drivers.

The modules without `_node` in their name import no ROS and are unit-tested on their own; the `*_node`
modules are the thin ROS layers that the scripts in `scripts/` start.
"""
