cmake_minimum_required(VERSION 3.0.2)
project(rotation_detector)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS cv_bridge geometry_msgs message_generation rosbag sensor_msgs std_msgs)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_message_files(FILES RotationState.msg)
generate_messages(DEPENDENCIES geometry_msgs std_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core
  CATKIN_DEPENDS geometry_msgs message_runtime std_msgs
  DEPENDS OpenCV
)

include_directories(include ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# ROS-free core: markers, contact, onset, angle, centre of rotation.
add_library(${PROJECT_NAME}_core src/core/detector.cpp src/core/markers.cpp src/core/motion.cpp)
target_link_libraries(${PROJECT_NAME}_core ${OpenCV_LIBRARIES})
target_compile_options(${PROJECT_NAME}_core PRIVATE -O2)

# Offline replay of a bag through the core (used by scripts/evaluate).
add_executable(${PROJECT_NAME}_replay src/tools/replay.cpp)
target_link_libraries(${PROJECT_NAME}_replay ${PROJECT_NAME}_core ${catkin_LIBRARIES} ${OpenCV_LIBRARIES})

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_replay
        ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
catkin_install_python(PROGRAMS scripts/evaluate DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(${PROJECT_NAME}_core_test test/gtest_main.cpp test/motion_test.cpp test/detector_test.cpp)
  target_link_libraries(${PROJECT_NAME}_core_test ${PROJECT_NAME}_core ${OpenCV_LIBRARIES})
endif()
