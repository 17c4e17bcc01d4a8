#include "bus.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <type_traits>

#include <unistd.h>

#include <dds/dds.h>

#include "farm.h"

namespace cafarm::bus {

namespace {

// Checks a Cyclone return code (negative = error) and names the call.
dds_return_t check(dds_return_t rc, const std::string& what) {
  if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY)
    throw DdsError("DDS: " + what + " refused by DDS Security: this identity's permissions do not allow it "
                   "(the coordinator needs the coordinator identity, a worker its own; docs/deploy.md, section 5)");
  if (rc < 0) throw DdsError("DDS: " + what + " failed: " + dds_strretcode(rc));
  return rc;
}

// Takes every sample `reader` holds, 32 at a time on loan, and hands each
// (sample, info) to visit; a loan is returned before the next take, so visit
// copies what it keeps. `what` names the topic in messages.
template <class Sample, class Visit>
void take_each(dds_entity_t reader, const char* what, Visit&& visit) {
  constexpr int kMax = 32;
  for (;;) {
    void* samples[kMax] = {nullptr};
    dds_sample_info_t infos[kMax];
    const int got = dds_take(reader, samples, infos, kMax, kMax);
    if (got < 0) check(got, std::string("dds_take(") + what + ")");  // the message is built on failure only
    try {
      for (int i = 0; i < got; ++i) visit(*static_cast<const Sample*>(samples[i]), infos[i]);
    } catch (...) {
      (void)dds_return_loan(reader, samples, got);
      throw;
    }
    if (got > 0) {
      const dds_return_t rc = dds_return_loan(reader, samples, got);
      if (rc < 0) check(rc, std::string("dds_return_loan(") + what + ")");
    }
    if (got < kMax) break;
  }
}

dds_duration_t to_duration(double seconds) {
  if (!(seconds < 1e9)) return DDS_INFINITY;
  return static_cast<dds_duration_t>(std::llround(std::max(0.0, seconds) * 1e9));
}

// A bounded string<N - 1> of farm.idl (string<63> ids, string<127> build).
template <std::size_t N>
void copy_id(char (&dst)[N], const std::string& src, const char* field) {
  if (src.size() > N - 1)
    throw DdsError(std::string("DDS: ") + field + " '" + src + "' is longer than " + std::to_string(N - 1) + " characters");
  std::memset(dst, 0, sizeof dst);
  std::memcpy(dst, src.data(), src.size());
}

template <std::size_t N>
std::string from_id(const char (&src)[N]) {
  return std::string(src, strnlen(src, sizeof src));
}
char* c_str(const std::string& s) { return const_cast<char*>(s.c_str()); }
std::string from_c(const char* s) { return s == nullptr ? std::string() : std::string(s); }

// A sequence<string> viewing `texts` (which must outlive the write); `pointers` holds the buffer.
dds_sequence_string string_sequence(const std::vector<std::string>& texts, std::vector<char*>& pointers) {
  pointers.resize(texts.size());
  for (std::size_t i = 0; i < texts.size(); ++i) pointers[i] = c_str(texts[i]);
  dds_sequence_string q{};
  q._maximum = q._length = static_cast<uint32_t>(pointers.size());
  q._buffer = pointers.data();
  q._release = false;
  return q;
}

std::vector<std::string> from_c(const dds_sequence_string& q) {
  std::vector<std::string> out;
  out.reserve(q._length);
  for (uint32_t k = 0; k < q._length; ++k) out.push_back(from_c(q._buffer[k]));
  return out;
}

// JobResult and its wire form (farm.idl JobResult) have the same members:
// for_each_result_field (sim/job.hpp) pairs them in both directions.

// Every value as it is; Outcome <-> octet by its number. An octet outside
// Outcome's values is kept as it came (Outcome has uint8_t underneath):
// result_problems refuses it, as it disagrees with the flags.
constexpr auto copy_field = [](const char*, auto& to, const auto& from) {
  to = static_cast<std::remove_reference_t<decltype(to)>>(from);
};

cafarm_bus_JobResult to_wire(const JobResult& r) {
  cafarm_bus_JobResult w{};
  for_each_result_field(w, r, copy_field);
  return w;
}

JobResult from_wire(const cafarm_bus_JobResult& w) {
  JobResult r;
  for_each_result_field(r, w, copy_field);
  return r;
}

// A QoS object created and deleted on the spot.
class Qos {
 public:
  Qos() : q_(dds_create_qos()) {
    if (q_ == nullptr) throw DdsError("DDS: dds_create_qos failed");
  }
  ~Qos() { dds_delete_qos(q_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() { return q_; }
  Qos& reliable() {
    dds_qset_reliability(q_, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    return *this;
  }
  Qos& keep_last(int32_t depth) {
    dds_qset_history(q_, DDS_HISTORY_KEEP_LAST, depth);
    return *this;
  }
  Qos& keep_all() {
    dds_qset_history(q_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    return *this;
  }
  Qos& transient_local() {
    dds_qset_durability(q_, DDS_DURABILITY_TRANSIENT_LOCAL);
    return *this;
  }

 private:
  dds_qos_t* q_;
};

constexpr const char* kStatusTopic = "cafarm_WorkerStatus";
constexpr const char* kJobTopic = "cafarm_JobBatch";
constexpr const char* kResultTopic = "cafarm_ResultBatch";

// BusOptions::farm: the partitions of one farm (empty: the shared default farm).
std::string farm_prefix(const std::string& farm) {
  return farm.empty() ? std::string("cafarm") : "cafarm.farm." + farm;
}
std::string job_partition(const std::string& farm, const std::string& worker_id) {
  return farm_prefix(farm) + ".jobs." + worker_id;
}
// Where workers publish their status and results: with DDS Security the
// partition of their identity (its permissions allow no other), else the
// farm's shared partition ("" for the default farm: the default partition).
std::string workers_partition(const BusOptions& options, const std::string& identity) {
  if (options.security.enabled()) return farm_prefix(options.farm) + ".workers." + identity;
  return options.farm.empty() ? std::string() : farm_prefix(options.farm);
}
// A publisher or subscriber in `partition`; the participant itself for the default partition.
dds_entity_t entity_in(dds_entity_t participant, const std::string& partition, bool publisher) {
  if (partition.empty()) return participant;
  Qos q;
  dds_qset_partition1(q.get(), partition.c_str());
  if (publisher)
    return check(dds_create_publisher(participant, q.get(), nullptr), "dds_create_publisher(\"" + partition + "\")");
  return check(dds_create_subscriber(participant, q.get(), nullptr), "dds_create_subscriber(\"" + partition + "\")");
}

// The files of an identity directory (deploy/security/make-certs.sh).
constexpr const char* kIdentityFiles[] = {"name", "identity.pem", "identity.key", "identity-ca.pem",
                                          "permissions-ca.pem", "governance.p7s", "permissions.p7s"};

bool is_name_character(char ch) {
  return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
}

// Farm and identity names (they become parts of partition names, so no '.'):
// empty when `value` is 1 to 40 of [A-Za-z0-9_-], else why not, naming `what`.
std::string name_error(const char* what, const std::string& value) {
  if (!value.empty() && value.size() <= 40 && std::all_of(value.begin(), value.end(), is_name_character)) return "";
  return std::string(what) + " \"" + (value.size() > 40 ? value.substr(0, 40) + "..." : value) +
         "\": allowed 1 to 40 characters of A-Z a-z 0-9 _ -";
}

void fill(cafarm_bus_WorkerStatus& c, const WorkerStatus& s) {
  copy_id(c.worker_id, s.worker_id, "worker id");
  copy_id(c.host, s.host.substr(0, kMaxIdLength), "host");
  c.pid = s.pid;
  c.protocol = s.protocol;
  copy_id(c.build, s.build, "build");
  c.capacity = s.capacity;
  c.jobs_done = s.jobs_done;
  c.jobs_failed = s.jobs_failed;
  c.busy_s = s.busy_s;
  c.state = static_cast<uint8_t>(s.state);
  copy_id(c.campaign, s.campaign, "campaign token");
}

WorkerStatus convert(const cafarm_bus_WorkerStatus& c) {
  WorkerStatus s;
  s.worker_id = from_id(c.worker_id);
  s.host = from_id(c.host);
  s.pid = c.pid;
  s.protocol = c.protocol;
  s.build = from_id(c.build);
  s.capacity = c.capacity;
  s.jobs_done = c.jobs_done;
  s.jobs_failed = c.jobs_failed;
  s.busy_s = c.busy_s;
  s.state = static_cast<WorkerState>(c.state);
  s.campaign = from_id(c.campaign);
  return s;
}

}  // namespace

// Owns one domain participant; deleting it deletes every child entity.
class Participant {
 public:
  Participant(uint32_t domain, const Security& security) {
    if (security.enabled()) {
      Qos q;
      for (const auto& [name, value] : security_properties(security))
        dds_qset_prop(q.get(), name.c_str(), value.c_str());
      handle = check(dds_create_participant(domain, q.get(), nullptr),
                     "dds_create_participant with the DDS Security identity " + security.dir);
    } else {
      handle = check(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant");
    }
    status_topic = check(dds_create_topic(handle, &cafarm_bus_WorkerStatus_desc, kStatusTopic, nullptr, nullptr),
                         "dds_create_topic(WorkerStatus)");
    job_topic = check(dds_create_topic(handle, &cafarm_bus_JobBatch_desc, kJobTopic, nullptr, nullptr),
                      "dds_create_topic(JobBatch)");
    result_topic = check(dds_create_topic(handle, &cafarm_bus_ResultBatch_desc, kResultTopic, nullptr, nullptr),
                         "dds_create_topic(ResultBatch)");
  }
  ~Participant() {
    // Destructors cannot throw; a failing delete only leaks in a dying process.
    if (handle > 0) (void)dds_delete(handle);
  }
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  dds_entity_t handle = 0, status_topic = 0, job_topic = 0, result_topic = 0;
};

// The shared default farm has no name.
std::string farm_name_error(const std::string& farm) { return farm.empty() ? "" : name_error("farm name", farm); }

std::string identity_name_error(const std::string& name) { return name_error("identity name", name); }

bool speaks_for(const std::string& identity, const std::string& worker_id) {
  if (identity.empty()) return true;
  if (worker_id.size() <= identity.size() + 1 || worker_id.compare(0, identity.size(), identity) != 0 ||
      worker_id[identity.size()] != '.')
    return false;
  return std::all_of(worker_id.begin() + static_cast<std::ptrdiff_t>(identity.size()) + 1, worker_id.end(),
                     is_name_character);
}

std::string worker_id_error(const Security& security, const std::string& worker_id) {
  if (worker_id.empty() || worker_id.size() > kMaxIdLength) return "a worker id has 1 to 63 characters";
  if (security.enabled() && !speaks_for(security.identity, worker_id))
    return "worker id \"" + worker_id + "\" does not speak for the DDS Security identity \"" + security.identity +
           "\": a worker of it is " + security.identity + ".SUFFIX (SUFFIX: A-Z a-z 0-9 _ -)";
  return "";
}

std::vector<std::pair<std::string, std::string>> security_properties(const Security& security) {
  // Cyclone's plugins load by short name from libddsc's directory.
  std::vector<std::pair<std::string, std::string>> properties = {
      {"dds.sec.auth.library.path", "dds_security_auth"},     {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.access.library.path", "dds_security_ac"},     {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.crypto.library.path", "dds_security_crypto"}, {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"}};
  const std::pair<const char*, const char*> files[] = {
      {"dds.sec.auth.identity_ca", "identity-ca.pem"},      {"dds.sec.auth.identity_certificate", "identity.pem"},
      {"dds.sec.auth.private_key", "identity.key"},         {"dds.sec.access.permissions_ca", "permissions-ca.pem"},
      {"dds.sec.access.governance", "governance.p7s"},      {"dds.sec.access.permissions", "permissions.p7s"}};
  for (const auto& [name, file] : files) properties.emplace_back(name, "file:" + security.dir + "/" + file);
  return properties;
}

std::string coordinator_security_error(const Security& security) {
  if (!security.enabled() || security.identity == kCoordinatorIdentity) return "";
  return "a coordinator runs with the coordinator identity (DIR/" + std::string(kCoordinatorIdentity) +
         " of make-certs.sh), not \"" + security.identity + "\"";
}

Security load_security(const std::string& dir) {
  namespace fs = std::filesystem;
  const std::string hint = " (an identity directory of deploy/security/make-certs.sh, DIR/coordinator or DIR/WORKER)";
  std::error_code error;
  if (!fs::is_directory(dir, error)) throw DdsError("security directory " + dir + ": not a directory" + hint);
  for (const char* file : kIdentityFiles)
    if (!fs::is_regular_file(fs::path(dir) / file, error))
      throw DdsError("security directory " + dir + ": " + file + " is missing" + hint);
  Security security;
  security.dir = fs::absolute(dir).lexically_normal().string();
  std::ifstream in(fs::path(dir) / "name");
  std::getline(in, security.identity);
  if (const std::string e = identity_name_error(security.identity); !e.empty())
    throw DdsError("security directory " + dir + ": name: " + e);
  return security;
}

// ---------------------------------------------------------------- worker side

WorkerEndpoint::WorkerEndpoint(const std::string& worker_id, const BusOptions& options)
    : worker_id_(worker_id) {
  if (const std::string e = worker_id_error(options.security, worker_id); !e.empty()) throw DdsError("DDS: " + e);
  if (const std::string e = farm_name_error(options.farm); !e.empty()) throw DdsError("DDS: " + e);
  p_ = std::make_unique<Participant>(options.domain, options.security);
  const std::string own_partition = workers_partition(options, options.security.identity);
  const dds_entity_t publisher = entity_in(p_->handle, own_partition, true);
  {
    Qos q;
    q.reliable().keep_last(1).transient_local();
    dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, to_duration(options.liveliness_lease_s));
    // Dispose explicitly on a clean exit: then "no writers" means crashed or cut off.
    dds_qset_writer_data_lifecycle(q.get(), false);
    status_writer_ = check(dds_create_writer(publisher, p_->status_topic, q.get(), nullptr),
                           "dds_create_writer(status in \"" + own_partition + "\")");
  }
  {
    Qos q;
    q.reliable().keep_last(options.history_depth).transient_local();
    result_writer_ = check(dds_create_writer(publisher, p_->result_topic, q.get(), nullptr),
                           "dds_create_writer(results in \"" + own_partition + "\")");
  }
  const std::string jobs_partition = job_partition(options.farm, worker_id);
  const dds_entity_t subscriber = entity_in(p_->handle, jobs_partition, false);
  {
    Qos q;
    q.reliable().keep_last(options.history_depth).transient_local();
    job_reader_ = check(dds_create_reader(subscriber, p_->job_topic, q.get(), nullptr),
                        "dds_create_reader(jobs in \"" + jobs_partition + "\")");
  }
  job_condition_ = check(dds_create_readcondition(job_reader_, DDS_ANY_STATE), "dds_create_readcondition(jobs)");
  waitset_ = check(dds_create_waitset(p_->handle), "dds_create_waitset");
  guard_ = check(dds_create_guardcondition(p_->handle), "dds_create_guardcondition");
  check(dds_waitset_attach(waitset_, job_condition_, job_condition_), "dds_waitset_attach(jobs)");
  check(dds_waitset_attach(waitset_, guard_, guard_), "dds_waitset_attach(guard)");
}

WorkerEndpoint::~WorkerEndpoint() = default;

void WorkerEndpoint::publish_status(const WorkerStatus& status) {
  cafarm_bus_WorkerStatus c{};
  fill(c, status);
  check(dds_write(status_writer_, &c), "dds_write(status)");
}

void WorkerEndpoint::leave(const WorkerStatus& status) {
  cafarm_bus_WorkerStatus c{};
  fill(c, status);
  check(dds_writedispose(status_writer_, &c), "dds_writedispose(status)");
  // Deleting a writer drops unacknowledged data: wait for acks first.
  const dds_return_t rc = dds_wait_for_acks(status_writer_, DDS_SECS(2));
  if (rc != DDS_RETCODE_OK && rc != DDS_RETCODE_TIMEOUT) check(rc, "dds_wait_for_acks(status)");
}

void WorkerEndpoint::flush(double timeout_s) {
  const dds_return_t rc = dds_wait_for_acks(result_writer_, to_duration(timeout_s));
  if (rc != DDS_RETCODE_OK && rc != DDS_RETCODE_TIMEOUT) check(rc, "dds_wait_for_acks(results)");
}

void WorkerEndpoint::publish_results(const ResultBatch& batch) {
  std::vector<cafarm_bus_Result> results(batch.results.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    const Result& r = batch.results[i];
    results[i].job_number = r.job_number;
    results[i].encounter_index = r.encounter_index;
    results[i].spec = r.spec;
    results[i].ok = r.ok;
    if (r.ok) results[i].job_result = to_wire(r.result);
    results[i].error = c_str(r.error);
    results[i].elapsed_s = r.elapsed_s;
  }
  cafarm_bus_ResultBatch c{};
  copy_id(c.worker_id, batch.worker_id, "worker id");
  copy_id(c.campaign, batch.campaign, "campaign token");
  c.lease_id = batch.lease_id;
  std::vector<char*> specs;
  c.specs_run = string_sequence(batch.specs_run, specs);
  c.results._maximum = c.results._length = static_cast<uint32_t>(results.size());
  c.results._buffer = results.data();
  c.results._release = false;
  check(dds_write(result_writer_, &c), "dds_write(results)");
}

std::vector<JobBatch> WorkerEndpoint::wait_jobs(double timeout_s) {
  const dds_return_t n = check(dds_waitset_wait(waitset_, nullptr, 0, to_duration(timeout_s)), "dds_waitset_wait");
  (void)n;
  check(dds_set_guardcondition(guard_, false), "dds_set_guardcondition");
  std::vector<JobBatch> out;
  take_each<cafarm_bus_JobBatch>(job_reader_, "jobs", [&](const cafarm_bus_JobBatch& c, const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    JobBatch b;
    b.worker_id = from_id(c.worker_id);
    b.campaign = from_id(c.campaign);
    b.lease_id = c.lease_id;
    b.job_time_limit_s = c.job_time_limit_s;
    b.specs = from_c(c.specs);
    b.jobs.reserve(c.jobs._length);
    for (uint32_t k = 0; k < c.jobs._length; ++k) {
      const cafarm_bus_Job& j = c.jobs._buffer[k];
      b.jobs.push_back(Job{j.job_number, j.encounter_index, j.spec});
    }
    if (b.worker_id == worker_id_) out.push_back(std::move(b));
  });
  return out;
}

void WorkerEndpoint::wake() { (void)dds_set_guardcondition(guard_, true); }

// ----------------------------------------------------------- coordinator side

CoordinatorEndpoint::CoordinatorEndpoint(const BusOptions& options) : options_(options) {
  if (const std::string e = farm_name_error(options.farm); !e.empty()) throw DdsError("DDS: " + e);
  // Said at once: a worker identity's permissions would refuse its first reader only when a worker appears.
  if (const std::string e = coordinator_security_error(options.security); !e.empty()) throw DdsError("DDS: " + e);
  p_ = std::make_unique<Participant>(options.domain, options.security);
  job_topic_ = p_->job_topic;
  waitset_ = check(dds_create_waitset(p_->handle), "dds_create_waitset");
  guard_ = check(dds_create_guardcondition(p_->handle), "dds_create_guardcondition");
  check(dds_waitset_attach(waitset_, guard_, guard_), "dds_waitset_attach(guard)");
  if (!options.security.enabled()) {
    add_readers("", entity_in(p_->handle, workers_partition(options, ""), false));
    return;
  }
  // Identities are learnt from discovery: a worker identity's writers appear
  // in DCPSPublication (those its permissions do not allow never match).
  publications_ = check(dds_create_reader(p_->handle, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                        "dds_create_reader(DCPSPublication)");
  const dds_entity_t condition =
      check(dds_create_readcondition(publications_, DDS_ANY_STATE), "dds_create_readcondition(DCPSPublication)");
  check(dds_waitset_attach(waitset_, condition, condition), "dds_waitset_attach(DCPSPublication)");
}

void CoordinatorEndpoint::add_readers(const std::string& identity, std::int32_t subscriber) {
  WorkerReaders r;
  {
    Qos q;
    q.reliable().keep_last(1).transient_local();
    r.status = check(dds_create_reader(subscriber, p_->status_topic, q.get(), nullptr), "dds_create_reader(status)");
  }
  {
    // KEEP_ALL on the reader: the coordinator takes results promptly, and
    // nothing a worker sent may be overwritten before it is stored.
    Qos q;
    q.reliable().keep_all().transient_local();
    r.results = check(dds_create_reader(subscriber, p_->result_topic, q.get(), nullptr), "dds_create_reader(results)");
  }
  for (const dds_entity_t reader : {r.status, r.results}) {
    const dds_entity_t condition = check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
    check(dds_waitset_attach(waitset_, condition, condition), "dds_waitset_attach");
  }
  readers_[identity] = r;
}

void CoordinatorEndpoint::follow_identities() {
  if (publications_ == 0) return;
  const std::string prefix = farm_prefix(options_.farm) + ".workers.";
  std::vector<std::string> partitions;
  take_each<dds_builtintopic_endpoint_t>(
      publications_, "DCPSPublication", [&](const dds_builtintopic_endpoint_t& endpoint, const dds_sample_info_t& info) {
        if (!info.valid_data || endpoint.topic_name == nullptr) return;
        if (std::strcmp(endpoint.topic_name, kStatusTopic) != 0 && std::strcmp(endpoint.topic_name, kResultTopic) != 0)
          return;
        uint32_t n = 0;
        char** names = nullptr;
        if (!dds_qget_partition(endpoint.qos, &n, &names)) return;
        for (uint32_t k = 0; k < n; ++k) {
          partitions.emplace_back(names[k]);
          dds_free(names[k]);
        }
        dds_free(names);
      });
  for (const std::string& partition : partitions) {
    if (partition.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string identity = partition.substr(prefix.size());
    if (identity_name_error(identity).empty() && readers_.count(identity) == 0)
      add_readers(identity, entity_in(p_->handle, partition, false));
  }
}

CoordinatorEndpoint::~CoordinatorEndpoint() {
  // Let queued job batches reach their workers before the writers go.
  for (auto& [id, writer] : job_writers_) (void)dds_wait_for_acks(writer, DDS_MSECS(200));
}

void CoordinatorEndpoint::wait(double timeout_s) {
  check(dds_waitset_wait(waitset_, nullptr, 0, to_duration(timeout_s)), "dds_waitset_wait");
  check(dds_set_guardcondition(guard_, false), "dds_set_guardcondition");
}

void CoordinatorEndpoint::wake() { (void)dds_set_guardcondition(guard_, true); }

std::vector<StatusEvent> CoordinatorEndpoint::take_status() {
  follow_identities();
  std::vector<StatusEvent> out;
  for (const auto& [identity, readers] : readers_) {
    take_each<cafarm_bus_WorkerStatus>(readers.status, "status", [&](const cafarm_bus_WorkerStatus& c,
                                                                     const dds_sample_info_t& info) {
      // An invalid sample (dispose, no writers) still carries the key.
      if (info.valid_data) out.push_back({StatusEvent::Kind::update, convert(c), identity});
      if (info.instance_state != DDS_IST_ALIVE) {
        StatusEvent e;
        e.kind = info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED ? StatusEvent::Kind::left : StatusEvent::Kind::lost;
        e.status.worker_id = from_id(c.worker_id);
        e.identity = identity;
        out.push_back(std::move(e));
      }
    });
  }
  return out;
}

std::vector<ResultBatch> CoordinatorEndpoint::take_results() {
  follow_identities();
  std::vector<ResultBatch> out;
  for (const auto& [identity, readers] : readers_) {
    take_each<cafarm_bus_ResultBatch>(readers.results, "results", [&](const cafarm_bus_ResultBatch& c,
                                                                      const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      ResultBatch b;
      b.worker_id = from_id(c.worker_id);
      b.campaign = from_id(c.campaign);
      b.lease_id = c.lease_id;
      b.identity = identity;
      b.specs_run = from_c(c.specs_run);
      b.results.reserve(c.results._length);
      for (uint32_t k = 0; k < c.results._length; ++k) {
        const cafarm_bus_Result& r = c.results._buffer[k];
        Result& x = b.results.emplace_back();
        x.job_number = r.job_number;
        x.encounter_index = r.encounter_index;
        x.spec = r.spec;
        x.ok = r.ok;
        if (r.ok) x.result = from_wire(r.job_result);
        x.error = from_c(r.error);
        x.elapsed_s = r.elapsed_s;
      }
      out.push_back(std::move(b));
    });
  }
  return out;
}

std::int32_t CoordinatorEndpoint::writer_for(const std::string& worker_id) {
  auto it = job_writers_.find(worker_id);
  if (it != job_writers_.end()) return it->second;
  const std::string partition = job_partition(options_.farm, worker_id);
  const dds_entity_t publisher = entity_in(p_->handle, partition, true);
  Qos q;
  q.reliable().keep_last(options_.history_depth).transient_local();
  const dds_entity_t writer = check(dds_create_writer(publisher, job_topic_, q.get(), nullptr),
                                    "dds_create_writer(jobs in \"" + partition + "\")");
  job_publishers_[worker_id] = publisher;
  job_writers_[worker_id] = writer;
  return writer;
}

bool CoordinatorEndpoint::ready_for(const std::string& worker_id) {
  dds_publication_matched_status_t status{};
  check(dds_get_publication_matched_status(writer_for(worker_id), &status), "dds_get_publication_matched_status");
  return status.current_count > 0;
}

void CoordinatorEndpoint::send_jobs(const JobBatch& batch) {
  const dds_entity_t writer = writer_for(batch.worker_id);
  std::vector<cafarm_bus_Job> jobs(batch.jobs.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    jobs[i].job_number = batch.jobs[i].job_number;
    jobs[i].encounter_index = batch.jobs[i].encounter_index;
    jobs[i].spec = batch.jobs[i].spec;
  }
  cafarm_bus_JobBatch c{};
  copy_id(c.worker_id, batch.worker_id, "worker id");
  copy_id(c.campaign, batch.campaign, "campaign token");
  c.lease_id = batch.lease_id;
  c.job_time_limit_s = batch.job_time_limit_s;
  std::vector<char*> specs;
  c.specs = string_sequence(batch.specs, specs);
  c.jobs._maximum = c.jobs._length = static_cast<uint32_t>(jobs.size());
  c.jobs._buffer = jobs.data();
  c.jobs._release = false;
  check(dds_write(writer, &c), "dds_write(jobs)");
}

void CoordinatorEndpoint::forget_worker(const std::string& worker_id) {
  auto it = job_publishers_.find(worker_id);
  if (it == job_publishers_.end()) return;
  check(dds_delete(it->second), "dds_delete(job publisher)");
  job_publishers_.erase(it);
  job_writers_.erase(worker_id);
}

std::string this_host_name() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') return "host";
  return std::string(host).substr(0, kMaxIdLength);
}

}  // namespace cafarm::bus
