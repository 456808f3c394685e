// relay-db for the pick cell: provisioning arm logins and the cell's named history queries.
#include <gtest/gtest.h>

#include <string>

#include "process.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

using testing::line_count;
using testing::relay_db;
using testing::shell_quoted;

TEST(RelayDbArm, BadArmLoginsAndCellQueriesAreOneLineAndExit2) {
  for (const std::string& args :
       {std::string("add-login arm arm3"), std::string("add-login arm arm3 --arm 0"),
        std::string("add-login host h1 --arm 3"),
        std::string("add-login robot r1 --robot 1 --arm 3"),
        std::string("add-login arm a1 --arm three"), std::string("query arm-picks --arm seven"),
        std::string("query belt-speed --bucket-s fast"),
        std::string("query parts-per-minute --cell x")}) {
    const auto r = relay_db(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_EQ(line_count(r.output), 1) << args << ": " << r.output;
    EXPECT_EQ(r.output.rfind("relay-db: error: ", 0), 0u) << args << ": " << r.output;
  }
}

TEST(RelayDbArm, AddLoginProvisionsAnArmLoginForItsArm) {
  testing::TestDatabase database;
  const std::string name = "arm_" + testing::unique_suffix();
  const auto r =
      relay_db("add-login arm " + name + " --arm 3 --db " + shell_quoted(database.dsn()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("arm login " + name + " in relay_arm for arm 3, connection limit 4"),
            std::string::npos)
      << r.output;
  db::Connection owner = database.connect();
  EXPECT_EQ(owner.exec("SELECT arm_id FROM arm_logins WHERE role_name = $1", db::Params().add(name))
                .int64(0, 0),
            3);
  owner.exec("DROP OWNED BY " + name);
  owner.exec("DROP ROLE " + name);
}

TEST(RelayDbArm, TheCellQueriesAreListedAndAnswerAsTheAnalyst) {
  const auto list = relay_db("query --list");
  ASSERT_EQ(list.exit_code, 0) << list.output;
  for (const char* name : {"parts-per-minute", "belt-speed", "arm-picks", "arm-commands"}) {
    EXPECT_NE(list.output.find(name), std::string::npos) << name;
  }

  testing::TestDatabase database;
  testing::TestLogin analyst(database, "analyst");
  db::Connection owner = database.connect();
  owner.exec(
      "INSERT INTO part_observations VALUES "
      "(2, 1, '2026-12-17 10:00:10+00', 100, 50, 73.5, 36.8), "
      "(2, 1, '2026-12-17 10:01:05+00', 300, 50, 220.6, 36.8), "
      "(2, 2, '2026-12-17 10:01:30+00', 20, 60, 14.7, 44.1)");
  owner.exec(
      "INSERT INTO belt_speed_estimates VALUES (2, '2026-12-17 10:00:10+00', 16.5, 1), "
      "(2, '2026-12-17 10:00:40+00', 17.5, 1), (2, '2026-12-17 10:01:10+00', 17.0, 2)");
  const std::string db = " --format csv --db " + shell_quoted(analyst.dsn());
  auto r = relay_db("query parts-per-minute --cell 2" + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Minute 10:00: part 1, new; minute 10:01: parts 1 and 2, of them part 2 new.
  EXPECT_NE(r.output.find("2026-12-17 10:00:00+00,1,1,1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2026-12-17 10:01:00+00,2,1,2"), std::string::npos) << r.output;

  r = relay_db("query belt-speed --cell 2 --bucket-s 60" + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2026-12-17 10:00:00+00,2,17.000,16.500,17.500"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("2026-12-17 10:01:00+00,1,17.000,17.000,17.000"), std::string::npos)
      << r.output;

  // A bucket the function refuses is the user's input: one line, exit 2.
  r = relay_db("query belt-speed --cell 2 --bucket-s 0" + db);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is not in 1..86400"), std::string::npos) << r.output;

  r = relay_db("query arm-picks --arm 3" + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(line_count(r.output), 1) << r.output;  // the header: no pick commands yet
  r = relay_db("query arm-commands --arm 3" + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

}  // namespace
}  // namespace relay
