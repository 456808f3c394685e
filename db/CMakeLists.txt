# The libpq layer: RAII connections, results, transactions, COPY, pipeline mode, migrations.
add_library(relay_db
  src/error.cpp
  src/result.cpp
  src/params.cpp
  src/connection.cpp
  src/transaction.cpp
  src/copy_in.cpp
  src/array_text.cpp
  src/copy_stream.cpp
  src/copy_writer.cpp
  src/binary_copy_writer.cpp
  src/staged_copy.cpp
  src/pipeline.cpp
  src/dsn.cpp
  src/session_options.cpp
  src/tls_policy.cpp
  src/session_config.cpp
  src/command_issue.cpp
  src/migrator.cpp
)
add_library(relay::db ALIAS relay_db)
target_include_directories(relay_db PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(relay_db PUBLIC relay::shared relay::cli PkgConfig::LIBPQ PRIVATE spdlog::spdlog)
target_compile_definitions(relay_db PRIVATE
  RELAY_SCHEMA_DIR_SOURCE="${RELAY_SCHEMA_DIR_SOURCE}"
  RELAY_SCHEMA_DIR_INSTALLED="${RELAY_SCHEMA_DIR_INSTALLED}"
  RELAY_PG_LOCAL_DIR="${RELAY_PG_LOCAL_DIR}")
