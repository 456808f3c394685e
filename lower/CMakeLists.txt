add_subdirectory(can)
add_subdirectory(canopen)
