cmake_minimum_required(VERSION 3.0.2)
project(tactile_sim)

# Python only: the library in src/tactile_sim, thin node scripts in scripts/.
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

file(GLOB _scripts RELATIVE ${PROJECT_SOURCE_DIR} scripts/*)
catkin_install_python(PROGRAMS ${_scripts} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every test/unit/test_*.py: the ROS-free modules, without a master.
  catkin_add_nosetests(test/unit)
  # rostests: one line each.
  add_rostest(test/fake_ur.test)
endif()
