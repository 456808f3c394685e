#include "test_login.hpp"

namespace relay::testing {

TestLogin::TestLogin(const TestDatabase& database, const std::string& kind,
                     std::optional<int> robot_id, std::optional<int> connection_limit)
    : database_(database), name_(kind + "_" + unique_suffix()) {
  db::Connection owner = database_.connect();
  owner.exec("SELECT relay_provision_login($1, $2, $3::integer, $4::integer)",
             db::Params().add(name_).add(kind).add(robot_id).add(connection_limit));
}

TestLogin::~TestLogin() {
  try {
    db::Connection owner = database_.connect();
    // Identifiers cannot be parameters; the name is ours (kind_digits).
    owner.exec("DROP OWNED BY " + name_);
    owner.exec("DROP ROLE " + name_);
  } catch (const std::exception&) {
    // A role left behind by a crashed test does no harm beyond its name.
  }
}

}  // namespace relay::testing
