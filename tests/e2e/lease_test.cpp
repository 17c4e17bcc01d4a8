// The coordinator's acceptance rule for results (coordinator/leases.hpp): no
// processes (it lives in the farm library, hence in this binary).
#include <gtest/gtest.h>

#include <set>

#include "leases.hpp"

namespace cafarm::farm {
namespace {

TEST(LeaseTable, AResultCountsOnlyFromTheHolderUnderItsLease) {
  LeaseTable leases;
  const std::uint64_t first = leases.new_lease_id();
  leases.hand_out(7, Lease{"worker-a", first, std::chrono::steady_clock::now()});
  EXPECT_TRUE(leases.held_by(7, "worker-a", first));
  EXPECT_FALSE(leases.held_by(7, "worker-b", first)) << "another worker id with the lease copied";
  EXPECT_FALSE(leases.held_by(7, "worker-a", 0)) << "the holder's id without a lease";
  EXPECT_FALSE(leases.held_by(7, "worker-a", first + 1)) << "the holder's id with a wrong lease";
  EXPECT_FALSE(leases.held_by(8, "worker-a", first)) << "a job that is not leased";
  // Re-issued (expired, or its worker lost): the old lease no longer counts, not even from the same worker.
  leases.release(7);
  EXPECT_FALSE(leases.held_by(7, "worker-a", first));
  const std::uint64_t second = leases.new_lease_id();
  leases.hand_out(7, Lease{"worker-a", second, std::chrono::steady_clock::now()});
  EXPECT_FALSE(leases.held_by(7, "worker-a", first)) << "a late answer of the expired lease";
  EXPECT_TRUE(leases.held_by(7, "worker-a", second));
  leases.hand_out(7, Lease{"worker-b", leases.new_lease_id(), std::chrono::steady_clock::now()});
  EXPECT_FALSE(leases.held_by(7, "worker-a", second)) << "handed to another worker";
  EXPECT_EQ(leases.size(), 1u);
}

TEST(LeaseTable, LeaseIdsAreDistinctNonZeroAndUseAll64Bits) {
  LeaseTable leases;
  std::set<std::uint64_t> ids;
  std::set<std::uint64_t> high_words;
  for (int i = 0; i < 10000; ++i) {
    const std::uint64_t id = leases.new_lease_id();
    EXPECT_NE(id, 0u);
    ids.insert(id);
    high_words.insert(id >> 32);
  }
  EXPECT_EQ(ids.size(), 10000u);
  EXPECT_GT(high_words.size(), 9900u) << "the high 32 bits must be random too";
}

}  // namespace
}  // namespace cafarm::farm
