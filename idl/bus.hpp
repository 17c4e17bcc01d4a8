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
#include <vector>

namespace cafarm::bus {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::int32_t kProtocolVersion = 3;  // = PROTOCOL_VERSION in farm.idl

enum class WorkerState : std::uint8_t { idle = 0, busy = 1, stopping = 2 };

struct WorkerStatus {
  std::string worker_id;
  std::string host;
  std::int32_t pid = 0;
  std::int32_t protocol = kProtocolVersion;
  std::uint32_t capacity = 0;   // jobs the worker can queue now
  std::uint64_t jobs_done = 0;
  std::uint64_t jobs_failed = 0;
  double busy_s = 0.0;          // time inside run_job since start [s]
  WorkerState state = WorkerState::idle;
  std::string campaign;         // token of the campaign it works for; empty when free
};

struct Job {
  std::uint64_t job_number = 0;
  std::string spec_json;
};

struct JobBatch {
  std::string worker_id;
  std::string campaign;
  std::uint64_t lease_id = 0;  // the lease of its jobs (farm.idl): results must carry it back
  std::vector<Job> jobs;
};

struct Result {
  std::uint64_t job_number = 0;
  bool ok = false;
  std::string spec_json;
  std::string result_json;  // canonical result text when ok
  std::string error;        // exception text when !ok
  double elapsed_s = 0.0;
};

struct ResultBatch {
  std::string worker_id;
  std::string campaign;
  std::uint64_t lease_id = 0;  // JobBatch::lease_id of the batch answered
  std::vector<Result> results;
};

// What the coordinator learns about a worker from the status topic.
struct StatusEvent {
  enum class Kind { update, left, lost };  // left: disposed (clean exit); lost: no writers (crash, link cut)
  Kind kind = Kind::update;
  WorkerStatus status;  // only worker_id is meaningful for left/lost
};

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
};

// Empty when `farm` can name a farm (1..40 of [A-Za-z0-9_-]), else why not.
std::string farm_name_error(const std::string& farm);

// Maximum length of ids and campaign tokens on the wire (string<63>).
inline constexpr std::size_t kMaxIdLength = 63;
// Longest job spec a worker parses, and longest result text the coordinator
// parses [bytes]: real ones are a few hundred bytes and about 1 kB (issue 13:
// no sample may make a process parse megabytes).
inline constexpr std::size_t kMaxSpecText = 4096;
inline constexpr std::size_t kMaxResultText = 65536;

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
  BusOptions options_;
  std::unique_ptr<Participant> p_;
  std::int32_t status_reader_ = 0, result_reader_ = 0, status_condition_ = 0, result_condition_ = 0;
  std::int32_t waitset_ = 0, guard_ = 0, job_topic_ = 0;
  std::map<std::string, std::int32_t> job_publishers_;  // worker id -> publisher (its writer is a child)
  std::map<std::string, std::int32_t> job_writers_;
  std::int32_t writer_for(const std::string& worker_id);
};

}  // namespace cafarm::bus
