#include "leases.hpp"

namespace cafarm::farm {

std::uint64_t LeaseTable::new_lease_id() {
  static_assert(sizeof(std::random_device::result_type) == 4, "two draws make one 64-bit lease id");
  std::uint64_t id = 0;
  while (id == 0) id = (static_cast<std::uint64_t>(source_()) << 32) | source_();
  return id;
}

const Lease* LeaseTable::find(std::uint64_t job) const {
  const auto it = leases_.find(job);
  return it == leases_.end() ? nullptr : &it->second;
}

bool LeaseTable::held_by(std::uint64_t job, const std::string& worker, std::uint64_t lease_id) const {
  const Lease* lease = find(job);
  return lease != nullptr && lease->worker_id == worker && lease->lease_id == lease_id;
}

}  // namespace cafarm::farm
