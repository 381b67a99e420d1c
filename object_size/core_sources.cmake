# The ROS-free core and its gtests, relative to this package: read by CMakeLists.txt, standalone/CMakeLists.txt and
# the sanitizer build (../sanitize/CMakeLists.txt), so that all build the same files. Every src/core/*.cpp must be
# listed here.
set(CORE_SOURCES src/core/estimator.cpp src/core/measure.cpp src/core/synthetic.cpp src/core/table.cpp)
set(CORE_TESTS test/gtest_main.cpp test/test_estimator.cpp test/test_steps.cpp)
