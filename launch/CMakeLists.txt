cmake_minimum_required(VERSION 3.0.2)
project(tactile_regrasp)

find_package(catkin REQUIRED)
catkin_package()

catkin_install_python(PROGRAMS scripts/regrasp_demo scripts/static_transforms
                      DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES gelsight_demo.launch replay.launch robot.launch sim.launch stack.launch
        DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  find_package(rostest REQUIRED)
  # Every Python import of every package of this repository is declared in its package.xml (rosdep keys).
  catkin_add_nosetests(test/test_dependencies.py)
  # Every launch file of this folder: the demo needs a video and replay a bag to resolve; robot.launch is checked
  # without the hardware drivers, which are not installed here (it names them when they are asked for).
  roslaunch_add_file_check(. video:=demo.avi bag:=check.bag ur:=false wsg:=false kinect:=false)
  # The whole loop in the simulated lab: object measured, regrasp until the grasp holds, near the hidden centre of
  # gravity.
  add_rostest(test/sim_regrasp.test)
  # The same with the real wsg_50_driver (nalt/wsg50-ros-pkg, source only) on tactile_sim's WSG50 emulator, when it
  # is in the workspace (scripts/vendor_workspace builds one that has it).
  find_package(wsg_50_driver QUIET)
  if(wsg_50_driver_FOUND)
    add_rostest(test/sim_regrasp.test ARGS wsg:=driver)
    # Its connection to the gripper dropped while the object is up: the goal aborts, the object ends on the table.
    add_rostest(test/sim_wsg_drop.test ARGS drop:=rst)
    add_rostest(test/sim_wsg_drop.test ARGS drop:=fin)
  else()
    message(STATUS "${PROJECT_NAME}: wsg_50_driver not found; test/sim_regrasp.test wsg:=driver is skipped")
  endif()
  # Issue 12: each fault in each phase of an attempt (the driver killed, the stream stopped, a cancel), then a
  # fresh goal.
  foreach(_fault cancel gripper arm tactile)
    add_rostest(test/fault_matrix.test ARGS fault:=${_fault})
  endforeach()
endif()
