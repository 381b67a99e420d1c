cmake_minimum_required(VERSION 3.0.2)
project(tactile_sim)

# Python only. The simulated lab (grasp physics, GelSight renderer, fake drivers) arrives with issue 3.
find_package(catkin REQUIRED)
catkin_package()
