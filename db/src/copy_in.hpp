#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "relay/db/connection.hpp"

// The COPY FROM STDIN protocol both COPY writers speak (text and binary); private to relay::db.
namespace relay::db::copy_in {

// Runs `copy_sql` and checks the server is now waiting for COPY data; returns the server's
// answer (whose PQbinaryTuples says which format it expects).
Result start(Connection& conn, const std::string& copy_sql);
// Sends a chunk of COPY data; throws ConnectionError when the connection fails.
void send(Connection& conn, std::string_view data);
// Ends the COPY and returns how many rows it stored; throws DbError with the server's error.
std::int64_t end(Connection& conn);
// Ends the COPY as failed: the server stores none of it.
void abort(Connection& conn, const std::string& reason);

}  // namespace relay::db::copy_in
