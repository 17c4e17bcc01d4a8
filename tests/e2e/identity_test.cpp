// The binding of worker ids to DDS Security identities (bus.hpp: speaks_for,
// worker_id_error): no processes (it lives in the bus library, hence in this binary).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bus.hpp"

namespace cafarm::bus {
namespace {

TEST(Identity, AnIdSpeaksOnlyForTheIdentityItStartsWith) {
  EXPECT_TRUE(speaks_for("node1", "node1.4242-ab12cd"));
  EXPECT_TRUE(speaks_for("node1", "node1.w1-77"));
  EXPECT_FALSE(speaks_for("node1", "node2.4242-ab12cd")) << "another identity's worker";
  EXPECT_FALSE(speaks_for("node1", "node10.x")) << "a longer identity name with the same start";
  EXPECT_FALSE(speaks_for("node10", "node1.x"));
  EXPECT_FALSE(speaks_for("node1", "node1")) << "the bare identity: no job partition node1.<suffix>";
  EXPECT_FALSE(speaks_for("node1", "node1."));
  EXPECT_FALSE(speaks_for("node1", "node1.a.b")) << "a dot in the suffix would name another partition level";
  EXPECT_FALSE(speaks_for("node1", "node1.*")) << "no pattern characters";
  EXPECT_FALSE(speaks_for("node1", "xnode1.a"));
  EXPECT_TRUE(speaks_for("", "any-id.at.all")) << "unsecured: any id";
}

TEST(Identity, WorkerIdsAndIdentityNamesAreCheckedWithTheReason) {
  const Security node1{"/etc/cafarm/identity", "node1"};
  EXPECT_EQ(worker_id_error(node1, "node1.w1"), "");
  EXPECT_NE(worker_id_error(node1, "node2.w1").find("does not speak for the DDS Security identity \"node1\""),
            std::string::npos);
  EXPECT_EQ(worker_id_error(Security{}, "node2.w1"), "") << "unsecured: any id";
  EXPECT_NE(worker_id_error(Security{}, std::string(64, 'a')).find("1 to 63 characters"), std::string::npos);
  EXPECT_NE(worker_id_error(Security{}, "").find("1 to 63 characters"), std::string::npos);
  EXPECT_EQ(identity_name_error("node-1_A"), "");
  for (const std::string& bad : std::vector<std::string>{"", "node.1", "node 1", "*", std::string(41, 'n')})
    EXPECT_NE(identity_name_error(bad).find("allowed 1 to 40 characters"), std::string::npos) << bad;
  EXPECT_EQ(coordinator_security_error(Security{}), "");
  EXPECT_EQ(coordinator_security_error(Security{"/d", kCoordinatorIdentity}), "");
  EXPECT_NE(coordinator_security_error(node1).find("not \"node1\""), std::string::npos);
}

}  // namespace
}  // namespace cafarm::bus
