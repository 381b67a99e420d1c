# AddressSanitizer + UndefinedBehaviorSanitizer build of the ROS-free cores and their gtests (make sanitize; part of
# make test). A plain CMake project, not a catkin package: no ROS is needed to build or run it.
#   cmake -S sanitize -B build/sanitize && make -C build/sanitize -j2 && ctest --test-dir build/sanitize
# The files come from each package's core_sources.cmake, the list its own CMakeLists.txt builds; a src/core/*.cpp
# missing from that list stops the configure step.
cmake_minimum_required(VERSION 3.13)
# C as well: PCL surface finds VTK, whose MPI target needs the C language enabled.
project(tactile_regrasp_sanitize C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Sanitize)
endif()
# -O1 keeps the gtests fast enough; no recovery, so that any report ends the test with a failure.
set(_sanitize -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_compile_options(${_sanitize} -O1 -g -Wall -Wextra)
add_link_options(${_sanitize})
# The distribution's PCL is built with Eigen's default allocator; with ASan's malloc (16-byte aligned) Eigen must be
# told so, or its aligned new/delete disagree with the library's.
add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)

get_filename_component(SOURCE_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video videoio)
find_package(PCL REQUIRED COMPONENTS common kdtree search sample_consensus filters segmentation surface)
find_package(Eigen3 REQUIRED)
find_package(GTest REQUIRED)
find_package(JPEG REQUIRED)
enable_testing()

# Reads <package>/core_sources.cmake into <package>_CORE_SOURCES / <package>_CORE_TESTS (absolute paths) and fails
# when a file of src/core/ is not in that list.
function(core_package name)
  set(dir ${SOURCE_ROOT}/${name})
  if(NOT EXISTS ${dir}/core_sources.cmake)
    message(FATAL_ERROR "${name}: core_sources.cmake is missing; it lists the core's files for both builds")
  endif()
  include(${dir}/core_sources.cmake)
  list(TRANSFORM CORE_SOURCES PREPEND ${dir}/)
  list(TRANSFORM CORE_TESTS PREPEND ${dir}/)
  file(GLOB _present ${dir}/src/core/*.cpp)
  foreach(_file ${_present})
    if(NOT _file IN_LIST CORE_SOURCES)
      message(FATAL_ERROR "${_file} is not in ${name}/core_sources.cmake: add it there (the package and the "
                          "sanitizer build both read that list)")
    endif()
  endforeach()
  foreach(_file ${CORE_SOURCES} ${CORE_TESTS})
    if(NOT EXISTS ${_file})
      message(FATAL_ERROR "${name}/core_sources.cmake lists ${_file}, which does not exist")
    endif()
  endforeach()
  set(${name}_CORE_SOURCES ${CORE_SOURCES} PARENT_SCOPE)
  set(${name}_CORE_TESTS ${CORE_TESTS} PARENT_SCOPE)
  set(${name}_DIR ${dir} PARENT_SCOPE)
endfunction()

foreach(_package rotation_detector object_size gelsight_driver)
  core_package(${_package})
endforeach()

add_library(rotation_detector_core STATIC ${rotation_detector_CORE_SOURCES})
target_include_directories(rotation_detector_core PUBLIC ${rotation_detector_DIR}/include ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rotation_detector_core PUBLIC ${OpenCV_LIBRARIES})

add_library(object_size_core STATIC ${object_size_CORE_SOURCES})
target_include_directories(object_size_core PUBLIC ${object_size_DIR}/include ${PCL_INCLUDE_DIRS})
target_compile_definitions(object_size_core PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(object_size_core PUBLIC ${PCL_COMMON_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_SEARCH_LIBRARIES}
                                              ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
                                              ${PCL_SEGMENTATION_LIBRARIES} ${PCL_SURFACE_LIBRARIES} Eigen3::Eigen)

add_library(gelsight_driver_core STATIC ${gelsight_driver_CORE_SOURCES})
target_include_directories(gelsight_driver_core PUBLIC ${gelsight_driver_DIR}/include ${OpenCV_INCLUDE_DIRS}
                                                  ${JPEG_INCLUDE_DIRS})
target_link_libraries(gelsight_driver_core PUBLIC ${OpenCV_LIBRARIES} ${JPEG_LIBRARIES})

foreach(_package rotation_detector object_size gelsight_driver)
  add_executable(${_package}_core_test ${${_package}_CORE_TESTS})
  target_link_libraries(${_package}_core_test ${_package}_core GTest::gtest)
  add_test(NAME ${_package}_core_test COMMAND ${_package}_core_test)
endforeach()
# Reports end the test (halt_on_error) with a stack; leaks count too.
set_tests_properties(rotation_detector_core_test object_size_core_test gelsight_driver_core_test
                     PROPERTIES ENVIRONMENT
                     "ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0;UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
