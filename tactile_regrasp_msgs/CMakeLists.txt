cmake_minimum_required(VERSION 3.0.2)
project(tactile_regrasp_msgs)

find_package(catkin REQUIRED COMPONENTS actionlib_msgs geometry_msgs message_generation std_msgs)

add_message_files(FILES ObjectDimensions.msg RotationState.msg)
add_action_files(FILES Regrasp.action)
generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs std_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs geometry_msgs message_runtime std_msgs)

if(CATKIN_ENABLE_TESTING)
  # A planner's workspace: this package alone in a workspace of its own (catkin_make, then the types from Python
  # and C++, an actionlib client on them); about a minute.
  catkin_add_nosetests(test/test_planner_workspace.py)
endif()
