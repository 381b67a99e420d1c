# Top-level CMakeLists.txt of this catkin source space.
#
# catkin_init_workspace would symlink catkin's toplevel.cmake with an absolute path that only holds on
# one machine; this file finds it instead, so the same checkout builds on Debian (ROS from /usr) and on
# Ubuntu with ROS Noetic (/opt/ros/noetic).
cmake_minimum_required(VERSION 3.0.2)
project(tactile_regrasp_workspace NONE)

# ROS Python is the system interpreter; a pyenv or conda python3 first on PATH has no catkin_pkg.
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter with the ROS modules")
endif()

set(_catkin_cmake_dirs "")
if(DEFINED ENV{ROS_DISTRO})
  list(APPEND _catkin_cmake_dirs "/opt/ros/$ENV{ROS_DISTRO}/share/catkin/cmake")
endif()
string(REPLACE ":" ";" _prefixes "$ENV{CMAKE_PREFIX_PATH}")
foreach(_prefix ${_prefixes})
  list(APPEND _catkin_cmake_dirs "${_prefix}/share/catkin/cmake")
endforeach()
list(APPEND _catkin_cmake_dirs /opt/ros/noetic/share/catkin/cmake /usr/share/catkin/cmake)

set(_catkin_toplevel "")
foreach(_dir ${_catkin_cmake_dirs})
  if(NOT _catkin_toplevel AND EXISTS "${_dir}/toplevel.cmake")
    set(_catkin_toplevel "${_dir}/toplevel.cmake")
  endif()
endforeach()
if(NOT _catkin_toplevel)
  message(FATAL_ERROR "catkin's toplevel.cmake was not found in: ${_catkin_cmake_dirs}. "
                      "Run scripts/setup (or make setup) to install ROS, or source /opt/ros/<distro>/setup.bash.")
endif()

# compat/ carries definitions of external driver interfaces (control_msgs, wsg_50_common) whose names and
# md5sums match the real packages. Build one only where the real package is not installed, so that it
# never shadows it. Our own devel space is skipped: it holds the compat package from an earlier build.
set(_compat_skip "")
foreach(_pkg control_msgs wsg_50_common)
  set(_found "")
  foreach(_prefix ${_prefixes} /opt/ros/$ENV{ROS_DISTRO} /usr)
    string(FIND "${_prefix}" "${CMAKE_BINARY_DIR}" _inside_build)
    if(NOT _found AND NOT _inside_build EQUAL 0 AND EXISTS "${_prefix}/share/${_pkg}/package.xml")
      set(_found "${_prefix}")
    endif()
  endforeach()
  if(_found)
    message(STATUS "compat/${_pkg} skipped: the real ${_pkg} is installed in ${_found}")
    list(APPEND _compat_skip ${_pkg})
  else()
    message(STATUS "compat/${_pkg} built: no installed ${_pkg} found")
  endif()
endforeach()
# catkin 0.8 reads CATKIN_BLACKLIST_PACKAGES; newer releases call it CATKIN_DENYLIST_PACKAGES.
set(CATKIN_BLACKLIST_PACKAGES "${_compat_skip}" CACHE STRING "Packages to exclude (set by CMakeLists.txt)" FORCE)
set(CATKIN_DENYLIST_PACKAGES "${_compat_skip}" CACHE STRING "Packages to exclude (set by CMakeLists.txt)" FORCE)

include("${_catkin_toplevel}")
