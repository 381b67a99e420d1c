cmake_minimum_required(VERSION 3.0.2)
project(tactile_regrasp_common)

# Python only, no ROS imports: src/tactile_regrasp_common.
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

if(CATKIN_ENABLE_TESTING)
  catkin_add_nosetests(test)
endif()
