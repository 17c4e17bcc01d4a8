#pragma once
// The coordinator's job leases (issue 13). Each batch of jobs goes out under a
// lease id drawn here (JobBatch::lease_id), the worker echoes it with its
// results, and a result counts only from the worker that holds the job's
// lease, under that lease id: a stranger's result under its own or a guessed
// worker id, or a late answer of a lease that expired or was taken back, is
// not stored. Leases are not part of the stored results, so the digest does
// not depend on them. On an unsecured domain a participant that reads the
// batches can still copy a lease (docs/farm.md, the trust model).
#include <chrono>
#include <cstdint>
#include <random>
#include <string>
#include <unordered_map>

namespace cafarm::farm {

struct Lease {
  std::string worker_id;
  std::uint64_t lease_id = 0;
  std::chrono::steady_clock::time_point leased_at;
  double time_limit_s = 0.0;  // its batch's JobBatch::job_time_limit_s [s]
};

class LeaseTable {
 public:
  using Map = std::unordered_map<std::uint64_t, Lease>;  // job -> its lease

  // A new lease id: 64 bits of std::random_device (the kernel's or the CPU's
  // generator), not a seeded engine whose next outputs a worker could compute
  // from the lease ids it was given. Never 0, what a sender that knows no lease sends.
  std::uint64_t new_lease_id();

  // Hands `job` out under `lease`, replacing any lease it had.
  void hand_out(std::uint64_t job, Lease lease) { leases_[job] = std::move(lease); }
  void release(std::uint64_t job) { leases_.erase(job); }
  const Lease* find(std::uint64_t job) const;
  // The acceptance rule: may a result for `job` from `worker` under `lease_id` count?
  bool held_by(std::uint64_t job, const std::string& worker, std::uint64_t lease_id) const;

  std::size_t size() const { return leases_.size(); }
  Map::const_iterator begin() const { return leases_.begin(); }
  Map::const_iterator end() const { return leases_.end(); }

 private:
  Map leases_;
  std::random_device source_;
};

}  // namespace cafarm::farm
