// What the host signs is what the arm verifies: a signed arm command stored with
// issue_arm_command and fetched back by the arm's own statement verifies bit for bit, and a row
// changed in the database afterwards does not.
#include <gtest/gtest.h>

#include <string>

#include "arm_sql.hpp"
#include "arm_test_support.hpp"
#include "relay/db/transaction.hpp"
#include "relay/signing/command_signature.hpp"
#include "relay/signing/key_files.hpp"
#include "test_database.hpp"
#include "test_login.hpp"

namespace relay {
namespace {

TEST(ArmSignedRoundTrip, AStoredSignedCommandVerifiesAndAChangedRowDoesNot) {
  testing::TestDatabase database;
  testing::TestLogin host(database, "host");
  testing::TestLogin arm3(database, "arm", 3);
  const signing::KeyPair pair = signing::generate_key_pair("cell-host");
  const signing::CommandSigner signer(pair.key_id, pair.secret_key);
  signing::SignatureVerifier verifier;
  verifier.add_key(pair.key_id, pair.public_key);

  db::Connection writer = host.connect();
  // Targets whose shortest decimal text is long, so any rounding on the way shows.
  signing::ArmCommand pick = arm_test::pick_command(writer, 3, 77);
  pick.base_deg = 86.79000000000001;
  pick.shoulder_deg = -0.1 - 0.2;
  pick.elbow_deg = 1.0 / 3.0;
  signing::ArmCommand place = arm_test::pick_command(writer, 3, 77);
  place.gripper = std::string(signing::kGripperOpen);
  place.part_id.reset();
  place.rule = "";
  {
    db::Transaction tx(writer);
    const std::int64_t first =
        writer.exec(arm_sql::kReserveArmSeqsSql, db::Params().add(3).add(2)).int64(0, 0);
    pick.seq = first;
    place.seq = first + 1;
    signer.sign_in_place(pick);
    signer.sign_in_place(place);
    EXPECT_EQ(arm_test::issue(writer, pick), pick.seq);
    EXPECT_EQ(arm_test::issue(writer, place), place.seq);
    tx.commit();
  }

  db::Connection arm = arm3.connect();
  arm.exec("SET extra_float_digits = 3");
  const std::int64_t after =
      arm.exec(arm_sql::kArmLastHandledSeqSql, db::Params().add(3)).int64(0, 0);
  db::Result fetched = arm.exec(arm_sql::kArmFetchSql, db::Params().add(3).add(after).add(10));
  ASSERT_EQ(fetched.rows(), 2);
  const signing::ArmCommand read_pick = arm_test::fetched_command(fetched, 0, 3);
  const signing::ArmCommand read_place = arm_test::fetched_command(fetched, 1, 3);
  EXPECT_EQ(read_pick.base_deg, pick.base_deg);
  EXPECT_EQ(read_pick.shoulder_deg, pick.shoulder_deg);
  EXPECT_EQ(read_pick.elbow_deg, pick.elbow_deg);
  EXPECT_EQ(read_pick.at_pick_time, pick.at_pick_time);
  EXPECT_EQ(read_pick.part_id, pick.part_id);
  EXPECT_FALSE(read_place.part_id.has_value());
  EXPECT_EQ(verifier.verify(read_pick), signing::Verification::kValid);
  EXPECT_EQ(verifier.verify(read_place), signing::Verification::kValid);
  // The database's clock came with the rows, for judging the lease.
  EXPECT_GE(fetched.int64(1, 12), arm_test::us_of(pick.issued_at));

  // Someone with the owner's rights moves the target and the pick time after signing.
  db::Connection owner = database.connect();
  owner.exec("UPDATE arm_commands SET base_deg = base_deg + 0.5 WHERE seq = $1",
             db::Params().add(pick.seq));
  owner.exec("UPDATE arm_commands SET at_pick_time = at_pick_time + interval '1 ms' WHERE seq = $1",
             db::Params().add(place.seq));
  fetched = arm.exec(arm_sql::kArmFetchSql, db::Params().add(3).add(after).add(10));
  ASSERT_EQ(fetched.rows(), 2);
  EXPECT_EQ(verifier.verify(arm_test::fetched_command(fetched, 0, 3)),
            signing::Verification::kBadSignature);
  EXPECT_EQ(verifier.verify(arm_test::fetched_command(fetched, 1, 3)),
            signing::Verification::kBadSignature);

  // An unsigned row reads back as unsigned, never as malformed.
  arm_test::issue(writer, arm_test::pick_command(writer, 3, 78));
  fetched = arm.exec(arm_sql::kArmFetchSql, db::Params().add(3).add(place.seq).add(10));
  ASSERT_EQ(fetched.rows(), 1);
  EXPECT_EQ(verifier.verify(arm_test::fetched_command(fetched, 0, 3)),
            signing::Verification::kUnsigned);
}

}  // namespace
}  // namespace relay
