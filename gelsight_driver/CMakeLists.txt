cmake_minimum_required(VERSION 3.0.2)
project(gelsight_driver)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS camera_info_manager diagnostic_msgs diagnostic_updater image_transport
                                        nodelet pluginlib roscpp sensor_msgs)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
# libjpeg directly, for a JPEG decoder that fails on truncated or corrupt data where OpenCV's only warns.
find_package(JPEG REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core
  CATKIN_DEPENDS camera_info_manager diagnostic_msgs diagnostic_updater image_transport nodelet pluginlib roscpp
                 sensor_msgs
  DEPENDS OpenCV
)

include_directories(include ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS} ${JPEG_INCLUDE_DIRS})

# ROS-free core: sources, crop/resize, backoff. Shared, so the node and the nodelet see one exit status. Its files
# are listed once, in core_sources.cmake (shared with the sanitizer build).
include(${CMAKE_CURRENT_SOURCE_DIR}/core_sources.cmake)
add_library(${PROJECT_NAME}_core SHARED ${CORE_SOURCES})
target_link_libraries(${PROJECT_NAME}_core ${OpenCV_LIBRARIES} ${JPEG_LIBRARIES})

add_library(${PROJECT_NAME}_nodelet src/nodelet/gelsight_nodelet.cpp)
target_link_libraries(${PROJECT_NAME}_nodelet ${PROJECT_NAME}_core ${catkin_LIBRARIES} ${OpenCV_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelet ${catkin_EXPORTED_TARGETS})

add_executable(${PROJECT_NAME}_node src/node/gelsight_driver_node.cpp)
target_link_libraries(${PROJECT_NAME}_node ${PROJECT_NAME}_core ${catkin_LIBRARIES})

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_node ${PROJECT_NAME}_nodelet
        ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
catkin_install_python(PROGRAMS scripts/make_test_video scripts/frame_monitor
                      DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  find_package(rostest REQUIRED)
  roslaunch_add_file_check(launch)

  catkin_add_gtest(${PROJECT_NAME}_core_test ${CORE_TESTS})
  target_link_libraries(${PROJECT_NAME}_core_test ${PROJECT_NAME}_core ${OpenCV_LIBRARIES})

  # A synthetic 640x480 MJPG video at 30 fps, made at build time, for the replay rostests.
  set(_video ${CMAKE_CURRENT_BINARY_DIR}/test_data/synthetic_640x480_30fps.avi)
  add_custom_command(OUTPUT ${_video}
                     COMMAND ${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/make_test_video ${_video}
                             --width 640 --height 480 --fps 30 --frames 90
                     DEPENDS scripts/make_test_video
                     COMMENT "Rendering the synthetic GelSight test video")
  add_custom_target(${PROJECT_NAME}_test_video DEPENDS ${_video})
  add_dependencies(tests ${PROJECT_NAME}_test_video)

  # Where ../shared/data is: the real GelSight Mini recordings (tests skip with a message where absent).
  if(NOT TACTILE_SHARED_DATA)
    get_filename_component(TACTILE_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
  endif()

  add_rostest(test/replay_hz.test ARGS video:=${_video} DEPENDENCIES ${PROJECT_NAME}_test_video
                                                                    ${PROJECT_NAME}_nodelet ${PROJECT_NAME}_node)
  add_rostest(test/replay.test ARGS video:=${_video} data_dir:=${TACTILE_SHARED_DATA}
              DEPENDENCIES ${PROJECT_NAME}_test_video ${PROJECT_NAME}_nodelet)
  add_rostest(test/bad_sources.test DEPENDENCIES ${PROJECT_NAME}_test_video ${PROJECT_NAME}_node)
  add_rostest(test/corrupt_sources.test DEPENDENCIES ${PROJECT_NAME}_node)
endif()
