cmake_minimum_required(VERSION 3.0.2)
project(tactile_regrasp)

find_package(catkin REQUIRED)
catkin_package()

catkin_install_python(PROGRAMS scripts/regrasp_demo DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES gelsight_demo.launch sim.launch stack.launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  find_package(rostest REQUIRED)
  # Every launch file of this folder; the demo needs a video argument to resolve.
  roslaunch_add_file_check(. video:=demo.avi)
  # The whole loop in the simulated lab: object measured, regrasp until the grasp holds, near the hidden centre of
  # gravity.
  add_rostest(test/sim_regrasp.test)
endif()
