# Plain CMake build of the ROS-free core, its gtest and the two tools, for work outside catkin:
#   cmake -S object_size/standalone -B /tmp/os_build -DCMAKE_BUILD_TYPE=Release && make -C /tmp/os_build -j2
cmake_minimum_required(VERSION 3.12)
# C as well: PCL surface finds VTK, whose MPI target needs the C language enabled.
project(object_size_standalone C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
add_compile_options(-Wall -Wextra)

get_filename_component(PKG_DIR "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
get_filename_component(SHARED_DATA "${PKG_DIR}/../../shared/data" ABSOLUTE)

# The core needs common, kdtree, search, sample_consensus, filters, segmentation and surface; io is for the tools'
# PCD files. find_package(PCL ... io) drags in VTK, whose Debian config fails without MPI, so pcl_io is found as a
# plain library.
find_package(PCL 1.10 REQUIRED COMPONENTS common kdtree search sample_consensus filters segmentation surface)
find_library(PCL_IO_LIBRARIES NAMES pcl_io HINTS ${PCL_LIBRARY_DIRS} REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(GTest)

include(${PKG_DIR}/core_sources.cmake)
list(TRANSFORM CORE_SOURCES PREPEND ${PKG_DIR}/)
list(TRANSFORM CORE_TESTS PREPEND ${PKG_DIR}/)
add_library(object_size_core ${CORE_SOURCES})
target_include_directories(object_size_core PUBLIC ${PKG_DIR}/include ${PCL_INCLUDE_DIRS})
target_compile_definitions(object_size_core PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(object_size_core PUBLIC ${PCL_COMMON_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_SEARCH_LIBRARIES}
                                              ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
                                              ${PCL_SEGMENTATION_LIBRARIES} ${PCL_SURFACE_LIBRARIES} Eigen3::Eigen)

add_executable(object_size_evaluate_mosd ${PKG_DIR}/src/tools/evaluate_mosd.cpp)
target_link_libraries(object_size_evaluate_mosd object_size_core ${PCL_IO_LIBRARIES})
target_compile_definitions(object_size_evaluate_mosd PRIVATE OBJECT_SIZE_DATA_DIR="${SHARED_DATA}")

add_executable(object_size_benchmark ${PKG_DIR}/src/tools/benchmark.cpp)
target_link_libraries(object_size_benchmark object_size_core ${PCL_IO_LIBRARIES})
target_compile_definitions(object_size_benchmark PRIVATE OBJECT_SIZE_DATA_DIR="${SHARED_DATA}")

if(GTest_FOUND)
  enable_testing()
  # The project's shared gtest main.
  add_executable(object_size_test ${CORE_TESTS})
  target_link_libraries(object_size_test object_size_core GTest::gtest)
  add_test(NAME object_size_test COMMAND object_size_test)
endif()
