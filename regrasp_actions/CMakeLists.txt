cmake_minimum_required(VERSION 3.0.2)
project(regrasp_actions)

find_package(catkin REQUIRED)

catkin_python_setup()

# The Regrasp action is in tactile_regrasp_msgs.
catkin_package()

catkin_install_python(PROGRAMS scripts/held_bias scripts/policy_benchmark scripts/sim_trials scripts/regrasp_server
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # Names, types, order, constants and md5sums of our interfaces and of the external drivers' (INTERFACES.md).
  catkin_add_nosetests(test/test_interfaces.py)
  # The ROS-free policy, UR5e kinematics and grasp geometry.
  catkin_add_nosetests(test/unit)
  # sim_trials ends its running trial on SIGTERM / SIGINT (one real trial of the simulated lab).
  catkin_add_nosetests(test/test_sim_trials_signals.py)
  # The server against tactile_sim's fake UR5e and WSG50 and a scripted rotation detector (test/scripted_world.py).
  find_package(rostest REQUIRED)
  add_rostest(test/regrasp_stable.test)
  add_rostest(test/regrasp_unstable.test)
  add_rostest(test/regrasp_faults.test)
  add_rostest(test/arm_stop.test)
  # Wsg50Gripper through the real wsg_50_driver on tactile_sim's WSG50 emulator, when wsg_50_driver is available.
  find_package(wsg_50_driver QUIET)
  if(wsg_50_driver_FOUND)
    add_rostest(test/gripper_driver.test ARGS drop:=rst)
    add_rostest(test/gripper_driver.test ARGS drop:=fin)
  else()
    message(STATUS "${PROJECT_NAME}: wsg_50_driver not found; test/gripper_driver.test (the adapter on the real driver) is skipped")
  endif()
endif()
