# Tests of relay::conveyor: region properties and the tracker on drawn masks and made-up
# detections (fast), and the detector and the whole perception on frames of a synthetic belt
# drawn by belt_scene.cpp (the GMM at 320x240, 640x480 and 1280x720).
function(relay_conveyor_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE relay::conveyor GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} TEST_PREFIX "conveyor." DISCOVERY_TIMEOUT 30
    PROPERTIES LABELS conveyor)
endfunction()

relay_conveyor_test(conveyor_tracking_test region_properties_test.cpp part_tracker_test.cpp)
relay_conveyor_test(conveyor_perception_test belt_scene.cpp part_detector_test.cpp
  conveyor_perception_test.cpp)
