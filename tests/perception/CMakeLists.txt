# Perception tests. Real sample images and video come from the opencv-doc package; tests that
# need them are skipped (with a message) when the directory is missing.
set(RELAY_OPENCV_SAMPLES_DIR "/usr/share/doc/opencv-doc/examples/data" CACHE PATH
    "OpenCV sample data (box.png, graf1.png, vtest.avi, ...) used by perception tests")

function(relay_perception_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE relay::perception GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    RELAY_OPENCV_SAMPLES_DIR="${RELAY_OPENCV_SAMPLES_DIR}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} TEST_PREFIX "perception." DISCOVERY_TIMEOUT 30
    PROPERTIES LABELS perception)
endfunction()

relay_perception_test(perception_surf_test surf_test.cpp)
relay_perception_test(perception_recognition_test recognition_test.cpp grasp_bin_test.cpp)
relay_perception_test(perception_motion_test motion_detector_test.cpp frame_source_test.cpp
  scene_synthesizer_test.cpp dynamic_obstacle_test.cpp)
relay_perception_test(perception_pipeline_test attention_tracker_test.cpp pipeline_test.cpp
  detection_sink_test.cpp)
relay_perception_test(perception_target_test target_geometry_test.cpp perception_runner_test.cpp)
