cmake_minimum_required(VERSION 3.0.2)
project(rotation_detector)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS cv_bridge diagnostic_msgs diagnostic_updater dynamic_reconfigure geometry_msgs
                                        image_transport message_generation nodelet pluginlib rosbag roscpp sensor_msgs
                                        std_msgs std_srvs)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_message_files(FILES RotationState.msg)
generate_messages(DEPENDENCIES geometry_msgs std_msgs)
generate_dynamic_reconfigure_options(cfg/Thresholds.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core
  CATKIN_DEPENDS dynamic_reconfigure geometry_msgs message_runtime std_msgs
  DEPENDS OpenCV
)

include_directories(include ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# ROS-free core: markers, contact, onset, angle, centre of rotation.
add_library(${PROJECT_NAME}_core src/core/detector.cpp src/core/markers.cpp src/core/motion.cpp)
target_link_libraries(${PROJECT_NAME}_core ${OpenCV_LIBRARIES})
target_compile_options(${PROJECT_NAME}_core PRIVATE -O2)

# The ROS layer.
add_library(${PROJECT_NAME}_nodelet src/nodelet/rotation_detector_nodelet.cpp)
target_link_libraries(${PROJECT_NAME}_nodelet ${PROJECT_NAME}_core ${catkin_LIBRARIES} ${OpenCV_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelet ${PROJECT_NAME}_gencfg ${PROJECT_NAME}_generate_messages_cpp)

# Offline replay of a bag through the core (used by scripts/evaluate).
add_executable(${PROJECT_NAME}_replay src/tools/replay.cpp)
target_link_libraries(${PROJECT_NAME}_replay ${PROJECT_NAME}_core ${catkin_LIBRARIES} ${OpenCV_LIBRARIES})

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelet ${PROJECT_NAME}_replay
        ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
catkin_install_python(PROGRAMS scripts/evaluate DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch)
  catkin_add_gtest(${PROJECT_NAME}_core_test test/gtest_main.cpp test/motion_test.cpp test/detector_test.cpp)
  target_link_libraries(${PROJECT_NAME}_core_test ${PROJECT_NAME}_core ${OpenCV_LIBRARIES})
endif()
