#pragma once

#include <optional>
#include <string>

#include "relay/db/connection.hpp"
#include "test_database.hpp"

namespace relay::testing {

// A login provisioned in a test database the way the product provisions them
// (relay_provision_login, schema/006). Roles are cluster-wide, so its name is unique to the
// run, and it is dropped at the end (its sessions must be closed by then).
class TestLogin {
 public:
  TestLogin(const TestDatabase& database, const std::string& kind,
            std::optional<int> robot_id = std::nullopt,
            std::optional<int> connection_limit = std::nullopt);
  TestLogin(const TestLogin&) = delete;
  TestLogin& operator=(const TestLogin&) = delete;
  ~TestLogin();

  const std::string& name() const { return name_; }
  // The test database's DSN as this login.
  std::string dsn() const { return database_.dsn() + " user=" + name_; }
  db::Connection connect() const { return db::Connection(dsn()); }

 private:
  const TestDatabase& database_;
  std::string name_;
};

}  // namespace relay::testing
