cmake_minimum_required(VERSION 3.0.2)
project(control_msgs)

find_package(catkin REQUIRED COMPONENTS actionlib_msgs message_generation std_msgs trajectory_msgs)

add_message_files(FILES JointTolerance.msg)
add_action_files(FILES FollowJointTrajectory.action)
generate_messages(DEPENDENCIES actionlib_msgs std_msgs trajectory_msgs)

# Found by rospack in the devel space although this folder carries CATKIN_IGNORE (see ../README.md): a copy
# of package.xml and the definitions in devel/share/control_msgs, put on ROS_PACKAGE_PATH by an environment hook.
file(COPY package.xml action msg DESTINATION ${CATKIN_DEVEL_PREFIX}/share/${PROJECT_NAME})
catkin_add_env_hooks(50.compat_${PROJECT_NAME} SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)

catkin_package(CATKIN_DEPENDS actionlib_msgs message_runtime std_msgs trajectory_msgs)
