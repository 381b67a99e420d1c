cmake_minimum_required(VERSION 3.0.2)
project(object_size)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS diagnostic_msgs diagnostic_updater dynamic_reconfigure geometry_msgs
                                        nodelet pcl_conversions pluginlib roscpp sensor_msgs std_msgs
                                        tactile_regrasp_msgs tf2 tf2_eigen tf2_ros visualization_msgs)
# The core needs common, kdtree, search, sample_consensus, filters, segmentation and surface. find_package(PCL ...
# io) drags in VTK, whose Debian config fails without MPI, so the tools find pcl_io as a plain library.
find_package(PCL REQUIRED COMPONENTS common kdtree search sample_consensus filters segmentation surface)
find_package(Eigen3 REQUIRED)
find_library(PCL_IO_LIBRARY NAMES pcl_io HINTS ${PCL_LIBRARY_DIRS})

generate_dynamic_reconfigure_options(cfg/ObjectSize.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core
  CATKIN_DEPENDS dynamic_reconfigure geometry_msgs std_msgs tactile_regrasp_msgs
  DEPENDS EIGEN3 PCL
)

include_directories(include ${catkin_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR})
add_definitions(${PCL_DEFINITIONS})

# ROS-free core: workspace crop, voxels, table plane, clusters, principal axis, extents. Its files are listed once,
# in core_sources.cmake (shared with standalone/ and the sanitizer build).
include(${CMAKE_CURRENT_SOURCE_DIR}/core_sources.cmake)
add_library(${PROJECT_NAME}_core ${CORE_SOURCES})
target_link_libraries(${PROJECT_NAME}_core ${PCL_COMMON_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_SEARCH_LIBRARIES}
                      ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES}
                      ${PCL_SURFACE_LIBRARIES})
target_compile_options(${PROJECT_NAME}_core PRIVATE -O2)

# The ROS layer.
add_library(${PROJECT_NAME}_nodelet src/nodelet/object_size_nodelet.cpp)
target_link_libraries(${PROJECT_NAME}_nodelet ${PROJECT_NAME}_core ${catkin_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelet ${PROJECT_NAME}_gencfg ${catkin_EXPORTED_TARGETS})

# Tools: the real-scene segmentation check and the timing benchmark (rosrun object_size evaluate_mosd | benchmark).
get_filename_component(_default_data "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
if(NOT TACTILE_SHARED_DATA)
  set(TACTILE_SHARED_DATA ${_default_data})
endif()
set(_tools)
if(PCL_IO_LIBRARY)
  foreach(_tool evaluate_mosd benchmark)
    add_executable(${PROJECT_NAME}_${_tool} src/tools/${_tool}.cpp)
    set_target_properties(${PROJECT_NAME}_${_tool} PROPERTIES OUTPUT_NAME ${_tool})
    target_link_libraries(${PROJECT_NAME}_${_tool} ${PROJECT_NAME}_core ${PCL_IO_LIBRARY})
    target_compile_definitions(${PROJECT_NAME}_${_tool} PRIVATE OBJECT_SIZE_DATA_DIR="${TACTILE_SHARED_DATA}")
    list(APPEND _tools ${PROJECT_NAME}_${_tool})
  endforeach()
else()
  message(WARNING "pcl_io not found: ${PROJECT_NAME}'s evaluate_mosd and benchmark tools are not built")
endif()

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelet
        ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
foreach(_tool ${_tools})
  install(TARGETS ${_tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  find_package(rostest REQUIRED)
  roslaunch_add_file_check(launch)
  catkin_add_gtest(${PROJECT_NAME}_core_test ${CORE_TESTS})
  target_link_libraries(${PROJECT_NAME}_core_test ${PROJECT_NAME}_core)
  # The simulated Kinect (tactile_sim) through the nodelet: a box and a lying cylinder, size and centre in base_link.
  add_rostest(test/sim_kinect.test DEPENDENCIES ${PROJECT_NAME}_nodelet)
  add_rostest(test/sim_kinect.test ARGS shape:=cylinder length:=0.2 width:=0.06 height:=0.06 yaw:=-0.7 x:=0.55
              y:=-0.08 DEPENDENCIES ${PROJECT_NAME}_nodelet)
  # A real scene (skipped where ../shared/data is absent), a missing tf, malformed clouds.
  add_rostest(test/pcd_scene.test ARGS data_dir:=${TACTILE_SHARED_DATA} DEPENDENCIES ${PROJECT_NAME}_nodelet)
  add_rostest(test/missing_tf.test DEPENDENCIES ${PROJECT_NAME}_nodelet)
  add_rostest(test/bad_cloud.test ARGS kind:=no_z DEPENDENCIES ${PROJECT_NAME}_nodelet)
  add_rostest(test/bad_cloud.test ARGS kind:=short_data says:=row_step DEPENDENCIES ${PROJECT_NAME}_nodelet)
  add_rostest(test/bad_cloud.test ARGS kind:=float64 says:=FLOAT32 DEPENDENCIES ${PROJECT_NAME}_nodelet)
  add_rostest(test/bad_cloud.test ARGS kind:=big_endian says:=is_bigendian DEPENDENCIES ${PROJECT_NAME}_nodelet)
  add_rostest(test/bad_cloud.test ARGS kind:=no_z interleave:=true expect_none:=false stays:=5
              DEPENDENCIES ${PROJECT_NAME}_nodelet)
endif()
