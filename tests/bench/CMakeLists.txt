# relay-host bench perception as its users run it: a short run on opencv-doc's sample images in a
# temporary working directory, its outputs and its command-line errors.
add_executable(bench_perception_cli_test perception_bench_cli_test.cpp)
target_include_directories(bench_perception_cli_test PRIVATE
  ${PROJECT_SOURCE_DIR}/tests/perception ${OpenCV_INCLUDE_DIRS})
target_link_libraries(bench_perception_cli_test PRIVATE relay_test_support opencv_core opencv_imgcodecs
  GTest::gtest_main)
target_compile_definitions(bench_perception_cli_test PRIVATE
  RELAY_HOST_EXE="$<TARGET_FILE:relay-host>"
  RELAY_OPENCV_SAMPLES_DIR="${RELAY_OPENCV_SAMPLES_DIR}")
add_dependencies(bench_perception_cli_test relay-host)
gtest_discover_tests(bench_perception_cli_test TEST_PREFIX "bench." DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS perception)
