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
# md5sums match the real packages. Each compat package holds a CATKIN_IGNORE file, so catkin never finds it
# by itself: cloned into src/ of another workspace, next to the real packages, nothing is duplicated or
# shadowed. This top-level file (used only when this repository is its own source space) enables a compat
# package, by add_subdirectory() ahead of the workspace's packages, only when the real one exists nowhere:
# neither as a package of this source space nor installed in a ROS prefix of the environment.
find_program(_catkin_find_pkg catkin_find_pkg PATHS /usr/bin /opt/ros/noetic/bin)
set(_compat_enabled "")
foreach(_pkg control_msgs wsg_50_common)
  set(_found "")
  if(_catkin_find_pkg)
    execute_process(COMMAND ${_catkin_find_pkg} ${_pkg} "${CMAKE_SOURCE_DIR}"
                    RESULT_VARIABLE _res OUTPUT_VARIABLE _out ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(_res EQUAL 0)
      set(_found "this source space (${_out})")
    endif()
  endif()
  foreach(_prefix ${_prefixes} /opt/ros/$ENV{ROS_DISTRO} /usr)
    # Our own devel and install spaces hold the compat copy of an earlier build: they do not count.
    string(FIND "${_prefix}" "${CMAKE_BINARY_DIR}" _inside_build)
    if(NOT _found AND NOT _inside_build EQUAL 0 AND EXISTS "${_prefix}/share/${_pkg}/package.xml")
      set(_found "${_prefix}")
    endif()
  endforeach()
  if(_found)
    message(STATUS "compat/${_pkg} not built: the real ${_pkg} is in ${_found}")
  else()
    message(STATUS "compat/${_pkg} built: no ${_pkg} found in this source space or an installed prefix")
    list(APPEND _compat_enabled ${_pkg})
  endif()
endforeach()

# What catkin's toplevel.cmake does (project(), find catkin, catkin_workspace()), with the enabled compat packages
# added first so that the workspace's packages find them with find_package(catkin COMPONENTS ...).
project(Project)
set(CATKIN_TOPLEVEL TRUE)
get_filename_component(_catkin_config_dir "${_catkin_toplevel}" DIRECTORY)
set(CATKIN_TOPLEVEL_FIND_PACKAGE TRUE)
find_package(catkin REQUIRED NO_POLICY_SCOPE PATHS "${_catkin_config_dir}" NO_DEFAULT_PATH)
unset(CATKIN_TOPLEVEL_FIND_PACKAGE)
foreach(_pkg ${_compat_enabled})
  add_subdirectory(compat/${_pkg} "${CMAKE_BINARY_DIR}/compat/${_pkg}")
endforeach()
catkin_workspace()
