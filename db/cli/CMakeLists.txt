# relay-db: migrations, logins, operator commands, named history queries, the write benchmark
# and the latency benchmark (which runs relay-lower and relay-sim-drive as processes, never links
# them).
add_library(relay_dbcli
  src/table_printer.cpp
  src/named_queries.cpp
  src/scan_rows.cpp
  src/write_methods.cpp
  src/migrate_command.cpp
  src/query_command.cpp
  src/login_names.cpp
  src/add_login_command.cpp
  src/command_issue.cpp
  src/operator_command.cpp
  src/write_bench_report.cpp
  src/bench_writes_command.cpp
  src/can_frame_log.cpp
  src/latency_probe.cpp
  src/notify_round.cpp
  src/robot_rig.cpp
  src/bench_backlog.cpp
  src/bench_latency_command.cpp
  src/fault_figures.cpp
  src/fault_report_command.cpp
  src/bench_history_command.cpp
  src/history_generator.cpp
  src/history_loader.cpp
  src/history_queries.cpp
  src/history_figures.cpp
  src/retention_command.cpp
)
add_library(relay::dbcli ALIAS relay_dbcli)
target_include_directories(relay_dbcli PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(relay_dbcli PUBLIC relay::db relay::cli relay::signing
  PRIVATE relay::report relay::sim_world spdlog::spdlog nlohmann_json::nlohmann_json)

add_executable(relay-db relay_db_main.cpp)
target_link_libraries(relay-db PRIVATE relay::dbcli relay::cli)
install(TARGETS relay-db RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
