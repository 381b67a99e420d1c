cmake_minimum_required(VERSION 3.0.2)
project(tactile_regrasp)

find_package(catkin REQUIRED)
catkin_package()

install(FILES gelsight_demo.launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  # Every launch file of this folder; the demo needs a video argument to resolve.
  roslaunch_add_file_check(. video:=demo.avi)
endif()
