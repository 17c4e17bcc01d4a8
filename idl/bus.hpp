#pragma once
// A thin C++ adapter over Cyclone DDS's C API for the farm protocol (farm.idl).
// Callers see plain C++ structs; every DDS return code is checked and turned
// into a DdsError naming the call and dds_strretcode(). QoS objects live only
// inside the functions that create entities. Each endpoint owns one domain
// participant; deleting it (destructor) deletes every entity under it.
//
// Not thread-safe except wake(), which any thread may call to end a wait().
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/build_info.hpp"
#include "sim/job.hpp"

namespace cafarm::bus {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::int32_t kProtocolVersion = 6;  // = PROTOCOL_VERSION in farm.idl

enum class WorkerState : std::uint8_t { idle = 0, busy = 1, stopping = 2 };

struct WorkerStatus {
  std::string worker_id;
  std::string host;
  std::int32_t pid = 0;
  std::int32_t protocol = kProtocolVersion;
  std::string build = cafarm_build();  // the worker's cafarm build (farm.idl: at most 127 characters)
  std::uint32_t capacity = 0;   // jobs the worker can queue now
  std::uint64_t jobs_done = 0;
  std::uint64_t jobs_failed = 0;
  double busy_s = 0.0;          // time inside run_job since start [s]
  WorkerState state = WorkerState::idle;
  std::string campaign;         // token of the campaign it works for; empty when free
};

struct Job {
  std::uint64_t job_number = 0;
  std::uint64_t encounter_index = 0;  // JobSpec::encounter_index
  std::uint32_t spec = 0;             // index into JobBatch::specs
};

// What a job batch may ask as each job's time limit [s] (JobBatch::job_time_limit_s):
// at least 1 s, so no sender can make a worker give up a job of ordinary
// length (a worker stops itself at the limit: worker.hpp), at most 7 days.
inline constexpr double kMinJobTimeLimitS = 1.0;
inline constexpr double kMaxJobTimeLimitS = 604800.0;

struct JobBatch {
  std::string worker_id;
  std::string campaign;
  std::uint64_t lease_id = 0;  // the lease of its jobs (farm.idl): results must carry it back
  // No job of the batch may run longer [s] (farm.idl; CoordinatorOptions::job_timeout_s).
  double job_time_limit_s = kMaxJobTimeLimitS;
  // JobSpec JSON of each (condition, logic) group, encounter_index 0 (farm.idl).
  std::vector<std::string> specs;
  std::vector<Job> jobs;
};

struct Result {
  std::uint64_t job_number = 0;
  std::uint64_t encounter_index = 0;  // the encounter it ran
  std::uint32_t spec = 0;             // the JobBatch::specs entry it ran
  bool ok = false;
  JobResult result;   // when ok
  std::string error;  // exception text when !ok
  double elapsed_s = 0.0;
};

struct ResultBatch {
  std::string worker_id;
  std::string campaign;
  std::uint64_t lease_id = 0;  // JobBatch::lease_id of the batch answered
  std::vector<std::string> specs_run;  // each JobBatch::specs entry as the worker read it
  std::vector<Result> results;
  // Coordinator side, with DDS Security: the identity whose partition it was
  // read from (only that identity may publish there); empty when unsecured.
  std::string identity;
};

// What the coordinator learns about a worker from the status topic.
struct StatusEvent {
  enum class Kind { update, left, lost };  // left: disposed (clean exit); lost: no writers (crash, link cut)
  Kind kind = Kind::update;
  WorkerStatus status;  // only worker_id is meaningful for left/lost
  std::string identity;  // as ResultBatch::identity
};

// DDS Security with roles (docs/deploy.md, section 5): the identity directory
// of one process, made by deploy/security/make-certs.sh (DIR/coordinator, or
// DIR/WORKER of a worker host). The permissions signed into it let the
// coordinator identity alone publish job batches and read status and results,
// and a worker identity read only its own job partitions and publish only into
// its own partition "<farm>.workers.<identity>"; a worker's id is
// "<identity>.<suffix>", so an id is bound to the certificate that may speak for it.
// One identity per process: Cyclone 0.10.2's access-control plugin checks every
// participant of a process against the rights of the first secured one.
struct Security {
  std::string dir;       // the identity directory; empty: no DDS Security
  std::string identity;  // its name (DIR/name, the certificate's CN)
  bool enabled() const { return !dir.empty(); }
};

// The identity the coordinator runs with (make-certs.sh makes DIR/coordinator).
inline constexpr const char* kCoordinatorIdentity = "coordinator";
// Empty when a coordinator may run with `security` (none, or the coordinator identity), else why not.
std::string coordinator_security_error(const Security& security);

// Reads an identity directory: checks that every file is there and that its
// name is an identity name; throws DdsError naming what is missing or wrong.
Security load_security(const std::string& dir);

// The participant QoS properties ("dds.sec.*", value) that join the domain as
// `security`'s identity with Cyclone's plugins; every participant of ours uses them.
std::vector<std::pair<std::string, std::string>> security_properties(const Security& security);

// Empty when `name` can name an identity (1..40 of [A-Za-z0-9_-]), else why not.
std::string identity_name_error(const std::string& name);

// May a sample read from `identity`'s partition speak for `worker_id`? Only
// for ids "<identity>.<suffix>" (suffix: [A-Za-z0-9_-], so an id names one
// job partition of that identity's). Without security (identity empty) any id.
bool speaks_for(const std::string& identity, const std::string& worker_id);

struct BusOptions {
  std::uint32_t domain = 0xFFFFFFFFu;  // DDS_DOMAIN_DEFAULT: the id in the Cyclone configuration (or 0)
  double liveliness_lease_s = 1.0;     // status writer lease: a dead worker is noticed after about this long
  std::int32_t history_depth = 64;     // KEEP_LAST depth of job and result batches per worker
  // The farm: a name that keeps coordinators and workers of different farms on
  // one domain apart (every topic in the partitions "cafarm.farm.<farm>" and
  // "cafarm.farm.<farm>.jobs.<worker id>"). Empty: the shared default farm
  // (the default partition and "cafarm.jobs.<worker id>"). `cafarm run` with
  // local workers uses a farm of its own, from the campaign token.
  std::string farm;
  Security security;  // empty: unsecured (loopback, a trusted lab network)
};

// Empty when `farm` can name a farm (1..40 of [A-Za-z0-9_-], or empty: the
// shared farm), else why not.
std::string farm_name_error(const std::string& farm);

// Maximum length of ids and campaign tokens on the wire (string<63>).
inline constexpr std::size_t kMaxIdLength = 63;
// This machine's host name, at most kMaxIdLength characters ("host" if it has none):
// WorkerStatus.host, and what the coordinator compares it with.
std::string this_host_name();

// Empty when a worker of `security` may use `worker_id` (1..63 characters;
// with DDS Security "<identity>.<suffix>", speaks_for), else why not.
std::string worker_id_error(const Security& security, const std::string& worker_id);

// Longest job spec a worker parses [bytes]: a shorthand logic's spec is a few
// hundred bytes, a [[logics]] table's carries its resolved parameters (about
// 6 kB for a deliberative logic; issue 13: no sample may make a process parse
// megabytes). Results carry no text to parse (farm.idl JobResult).
inline constexpr std::size_t kMaxSpecText = 65536;

class Participant;  // defined in bus.cpp

class WorkerEndpoint {
 public:
  WorkerEndpoint(const std::string& worker_id, const BusOptions& options);
  ~WorkerEndpoint();
  WorkerEndpoint(const WorkerEndpoint&) = delete;
  WorkerEndpoint& operator=(const WorkerEndpoint&) = delete;

  const std::string& worker_id() const { return worker_id_; }
  void publish_status(const WorkerStatus& status);
  // Disposes this worker's status instance (a clean exit) and waits for acks.
  void leave(const WorkerStatus& status);
  void publish_results(const ResultBatch& results);
  // Waits up to timeout_s for job batches (or wake()) and takes every batch present.
  std::vector<JobBatch> wait_jobs(double timeout_s);
  // Waits until published data is acknowledged by every matched reader (bounded).
  void flush(double timeout_s);
  void wake();

 private:
  std::string worker_id_;
  std::unique_ptr<Participant> p_;
  std::int32_t status_writer_ = 0, result_writer_ = 0, job_reader_ = 0, job_condition_ = 0;
  std::int32_t waitset_ = 0, guard_ = 0;
};

class CoordinatorEndpoint {
 public:
  explicit CoordinatorEndpoint(const BusOptions& options);
  ~CoordinatorEndpoint();
  CoordinatorEndpoint(const CoordinatorEndpoint&) = delete;
  CoordinatorEndpoint& operator=(const CoordinatorEndpoint&) = delete;

  // Waits up to timeout_s until status or results are present (or wake()).
  void wait(double timeout_s);
  std::vector<StatusEvent> take_status();
  std::vector<ResultBatch> take_results();
  // Sends a batch to batch.worker_id through that worker's partition
  // (creates its writer on first use).
  void send_jobs(const JobBatch& batch);
  // Creates the worker's job writer if needed; true once it is matched with
  // the worker's reader (with DDS Security, data written before the match
  // and the crypto token exchange would be lost).
  bool ready_for(const std::string& worker_id);
  // Deletes the writer of a worker that has gone.
  void forget_worker(const std::string& worker_id);
  void wake();

 private:
  // The status and result readers of one identity's partition (with DDS
  // Security: each identity's samples land in readers of their own, so no
  // identity can touch another's instances), or of the farm's shared partition.
  struct WorkerReaders {
    std::int32_t status = 0, results = 0;
  };
  // With DDS Security: creates the readers of every identity newly seen
  // publishing status or results into "<farm>.workers.<identity>".
  void follow_identities();
  void add_readers(const std::string& identity, std::int32_t subscriber);
  BusOptions options_;
  std::unique_ptr<Participant> p_;
  std::map<std::string, WorkerReaders> readers_;  // identity ("" unsecured) -> its readers
  std::int32_t publications_ = 0;  // DCPSPublication reader (DDS Security only)
  std::int32_t waitset_ = 0, guard_ = 0, job_topic_ = 0;
  std::map<std::string, std::int32_t> job_publishers_;  // worker id -> publisher (its writer is a child)
  std::map<std::string, std::int32_t> job_writers_;
  std::int32_t writer_for(const std::string& worker_id);
};

}  // namespace cafarm::bus
