# The ROS-free core and its gtests, relative to this package: read by CMakeLists.txt and by the sanitizer build
# (../sanitize/CMakeLists.txt), so that both build the same files. Every src/core/*.cpp must be listed here.
set(CORE_SOURCES src/core/contact.cpp src/core/detector.cpp src/core/input.cpp src/core/markers.cpp src/core/motion.cpp)
set(CORE_TESTS test/gtest_main.cpp test/motion_test.cpp test/detector_test.cpp test/input_test.cpp)
