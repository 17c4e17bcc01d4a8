// The coordinator lock (coordinator_locks): one live coordinator per campaign.
#include "store_internal.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <iomanip>
#include <sstream>

namespace cafarm::store {

using detail::unix_now;
using detail::Stmt;
using detail::random_token;

std::string local_host_name() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) return "host";
  return host;
}

bool CoordinatorLock::live() const {
  const bool gone_here = host == local_host_name() && kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
  return !gone_here && heartbeat_age_s < kCoordinatorLockStaleS;
}

std::string Store::acquire_coordinator(std::int64_t id, const std::string& host, std::int64_t pid) {
  if (mode_ == Mode::read_only) throw StoreError(path_ + ": opened read-only");
  const std::string token = random_token();
  in_transaction([&] {
    if (const auto held = coordinator_lock(id); held && held->live()) {
      std::ostringstream m;
      m << path_ << ": campaign " << id << " is being coordinated by " << held->host << " pid " << held->pid
        << " (heard from " << std::fixed << std::setprecision(1) << std::max(0.0, held->heartbeat_age_s)
        << " s ago): stop that coordinator first, or wait " << kCoordinatorLockStaleS << " s if it is gone";
      throw StoreError(m.str());
    }
    Stmt put(db_, "INSERT OR REPLACE INTO coordinator_locks (campaign_id, host, pid, token, heartbeat_at) VALUES (?, ?, ?, ?, ?)");
    put.bind(1, id).bind(2, host).bind(3, pid).bind(4, token).bind(5, unix_now());
    put.run();
  });
  return token;
}

void Store::heartbeat_coordinator(std::int64_t id, const std::string& token) {
  Stmt s(db_, "UPDATE coordinator_locks SET heartbeat_at = ? WHERE campaign_id = ? AND token = ?");
  s.bind(1, unix_now()).bind(2, id).bind(3, token);
  s.run();
  if (sqlite3_changes(db_) == 0)
    throw StoreError(path_ + ": campaign " + std::to_string(id) +
                     ": another coordinator has taken it over (this one stalled past the lock's heartbeat)");
}

std::optional<CoordinatorLock> Store::coordinator_lock(std::int64_t id) const {
  Stmt s(db_, "SELECT host, pid, heartbeat_at FROM coordinator_locks WHERE campaign_id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return CoordinatorLock{s.text(0), s.i64(1), unix_now() - s.f64(2)};
}

void Store::release_coordinator(std::int64_t id, const std::string& token) noexcept {
  try {
    Stmt s(db_, "DELETE FROM coordinator_locks WHERE campaign_id = ? AND token = ?");
    s.bind(1, id).bind(2, token);
    s.run();
  } catch (...) {
    // Leaving the row costs only the next coordinator's wait for staleness.
  }
}

}  // namespace cafarm::store
