cmake_minimum_required(VERSION 3.0.2)
project(rotation_detector)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS cv_bridge diagnostic_msgs diagnostic_updater dynamic_reconfigure geometry_msgs
                                        image_transport nodelet pluginlib rosbag roscpp sensor_msgs std_msgs std_srvs
                                        tactile_regrasp_msgs)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video videoio)

generate_dynamic_reconfigure_options(cfg/Thresholds.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core
  CATKIN_DEPENDS dynamic_reconfigure geometry_msgs std_msgs tactile_regrasp_msgs
  DEPENDS OpenCV
)

include_directories(include ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# ROS-free core: markers, contact, onset, angle, centre of rotation; input checks. Its files are listed once, in
# core_sources.cmake (shared with the sanitizer build).
include(${CMAKE_CURRENT_SOURCE_DIR}/core_sources.cmake)
add_library(${PROJECT_NAME}_core ${CORE_SOURCES})
target_link_libraries(${PROJECT_NAME}_core ${OpenCV_LIBRARIES})
target_compile_options(${PROJECT_NAME}_core PRIVATE -O2)

# The ROS layer.
add_library(${PROJECT_NAME}_nodelet src/nodelet/rotation_detector_nodelet.cpp)
target_link_libraries(${PROJECT_NAME}_nodelet ${PROJECT_NAME}_core ${catkin_LIBRARIES} ${OpenCV_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelet ${PROJECT_NAME}_gencfg ${catkin_EXPORTED_TARGETS})

# Offline replay of a bag through the core (used by scripts/evaluate).
add_executable(${PROJECT_NAME}_replay src/tools/replay.cpp)
target_link_libraries(${PROJECT_NAME}_replay ${PROJECT_NAME}_core ${catkin_LIBRARIES} ${OpenCV_LIBRARIES})
add_dependencies(${PROJECT_NAME}_replay ${PROJECT_NAME}_gencfg)

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelet ${PROJECT_NAME}_replay
        ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
catkin_install_python(PROGRAMS scripts/benchmark scripts/evaluate scripts/plot_twist scripts/scan_videos
                      DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  find_package(rostest REQUIRED)
  roslaunch_add_file_check(launch)
  if(NOT TACTILE_SHARED_DATA)
    get_filename_component(TACTILE_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
  endif()
  # A real GelSight Mini recording through driver + detector (skipped where ../shared/data is absent).
  add_rostest(test/real_video.test ARGS data_dir:=${TACTILE_SHARED_DATA} DEPENDENCIES ${PROJECT_NAME}_nodelet)

  catkin_add_gtest(${PROJECT_NAME}_core_test ${CORE_TESTS})
  # evaluate's 95% intervals (Wilson; the bootstrap over grasps).
  catkin_add_nosetests(test/test_evaluate_intervals.py)
  # Bad images (encoding, truncated, step, black, size change) on /diagnostics with their causes and counts.
  add_rostest(test/rejected_frames.test DEPENDENCIES ${PROJECT_NAME}_nodelet)
  # The one table of thresholds: defaults, names, ranges, the parameter server.
  add_rostest_gtest(${PROJECT_NAME}_thresholds_test test/thresholds.test test/test_thresholds.cpp)
  target_link_libraries(${PROJECT_NAME}_thresholds_test ${PROJECT_NAME}_core ${catkin_LIBRARIES} ${OpenCV_LIBRARIES})
  add_dependencies(${PROJECT_NAME}_thresholds_test ${PROJECT_NAME}_gencfg)
  target_link_libraries(${PROJECT_NAME}_core_test ${PROJECT_NAME}_core ${OpenCV_LIBRARIES})
  # Two labelled grasps from the simulated lab (seed 7: both turn, a strip and a flat face), made at build time.
  set(_set ${CMAKE_CURRENT_BINARY_DIR}/test_data/sim_set)
  add_custom_command(OUTPUT ${_set}/labels.json
                     COMMAND ${CATKIN_ENV} rosrun tactile_sim make_dataset --out ${_set} --n 2 --seed 7 --sensor mini
                             --workers 1
                     COMMENT "Simulating two labelled GelSight grasps for the detector's rostests")
  add_custom_target(${PROJECT_NAME}_test_set DEPENDS ${_set}/labels.json)
  add_dependencies(tests ${PROJECT_NAME}_test_set)
  add_rostest(test/detector_bag_hz.test ARGS bag:=${_set}/grasp_0001.bag
              DEPENDENCIES ${PROJECT_NAME}_test_set ${PROJECT_NAME}_nodelet)
  add_rostest(test/detector_bag.test ARGS dataset:=${_set} grasp:=1
              DEPENDENCIES ${PROJECT_NAME}_test_set ${PROJECT_NAME}_nodelet)
endif()
