cmake_minimum_required(VERSION 3.0.2)
project(tactile_sim)

# Python only: the library in src/tactile_sim, thin node scripts in scripts/.
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS scripts/fake_kinect scripts/fake_ur_driver scripts/fake_wsg_driver scripts/make_dataset
                              scripts/observability
                              scripts/sim_world scripts/wsg50_emulator scripts/wsg50_emulator_port
                      DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every test/unit/test_*.py: the ROS-free modules, without a master.
  catkin_add_nosetests(test/unit)
  # rostests: one line each.
  add_rostest(test/sim_world.test)
  add_rostest(test/fake_kinect.test)
  add_rostest(test/fake_wsg.test)
  add_rostest(test/fake_wsg.test ARGS silent:=true)
  add_rostest(test/fake_wsg.test ARGS nalt:=true)
  add_rostest(test/fake_ur.test)
  # The real wsg_50_driver (nalt/wsg50-ros-pkg, source only) against the WSG50 emulator, when it is in the workspace
  # or an underlay (package.xml test_depend orders it first).
  find_package(wsg_50_driver QUIET)
  if(wsg_50_driver_FOUND)
    add_rostest(test/wsg_driver.test)
  else()
    message(STATUS "${PROJECT_NAME}: wsg_50_driver not found; test/wsg_driver.test (the real driver on the emulator) is skipped")
  endif()
endif()
