# The ROS-free core and its gtests, relative to this package: read by CMakeLists.txt and by the sanitizer build
# (../sanitize/CMakeLists.txt), so that both build the same files. Every src/core/*.cpp must be listed here.
set(CORE_SOURCES src/core/exit_status.cpp src/core/frame_processing.cpp src/core/frame_source.cpp
                 src/core/image_decoding.cpp)
set(CORE_TESTS test/gtest_main.cpp test/frame_processing_test.cpp test/frame_source_test.cpp
               test/image_decoding_test.cpp)
