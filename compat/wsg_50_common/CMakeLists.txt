cmake_minimum_required(VERSION 3.0.2)
project(wsg_50_common)

find_package(catkin REQUIRED COMPONENTS message_generation)

add_message_files(FILES Cmd.msg Status.msg)
add_service_files(FILES Conf.srv Incr.srv Move.srv)
generate_messages(DEPENDENCIES)

# Found by rospack in the devel space although this folder carries CATKIN_IGNORE (see ../README.md): a copy
# of package.xml and the definitions in devel/share/wsg_50_common, put on ROS_PACKAGE_PATH by an environment hook.
file(COPY package.xml msg srv DESTINATION ${CATKIN_DEVEL_PREFIX}/share/${PROJECT_NAME})
catkin_add_env_hooks(50.compat_${PROJECT_NAME} SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)

catkin_package(CATKIN_DEPENDS message_runtime)
