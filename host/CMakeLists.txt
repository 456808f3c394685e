add_subdirectory(perception)
add_subdirectory(laser)
add_subdirectory(decision)
add_subdirectory(fusion)
