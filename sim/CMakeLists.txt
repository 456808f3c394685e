# Simulators of the real peers (laser, drives) and the world they share; used by tests and demos.
add_subdirectory(world)
add_subdirectory(laser)
add_subdirectory(drive)
add_subdirectory(robot)
add_subdirectory(firmata)
add_subdirectory(conveyor)
