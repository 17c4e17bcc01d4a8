#pragma once
// A rogue participant for the farm's end-to-end tests (issue 13), built from
// the farm's IDL with Cyclone's C API rather than the project's adapter: it
// subscribes to the job batches of every partition ("*"), as any participant
// on an unsecured domain can, and sees every job, its spec and its lease id;
// with a DDS Security identity, of the partitions its permissions allow.
// Forged results go out through bus::WorkerEndpoint (any id, any lease).
// Cyclone 0.10.2's access control holds one identity per process (the first
// secured participant's rights serve every later one): a test that needs a
// second identity runs it in another process (cafarm_rogue, rogue_main.cpp).
#include <dds/dds.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "bus.hpp"
#include "farm.h"

namespace cafarm::e2e {

class JobBatchSpy {
 public:
  explicit JobBatchSpy(std::uint32_t domain, const std::string& partition = "*", const bus::Security& security = {}) {
    dds_qos_t* qos = dds_create_qos();
    if (security.enabled())
      for (const auto& [name, value] : bus::security_properties(security)) dds_qset_prop(qos, name.c_str(), value.c_str());
    participant_ = dds_create_participant(domain, qos, nullptr);
    dds_delete_qos(qos);
    check(participant_, "dds_create_participant");
    const dds_entity_t topic =
        check(dds_create_topic(participant_, &cafarm_bus_JobBatch_desc, "cafarm_JobBatch", nullptr, nullptr), "dds_create_topic");
    qos = dds_create_qos();
    dds_qset_partition1(qos, partition.c_str());
    const dds_entity_t subscriber = dds_create_subscriber(participant_, qos, nullptr);
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    const dds_entity_t reader = dds_create_reader(check(subscriber, "dds_create_subscriber"), topic, qos, nullptr);
    dds_delete_qos(qos);
    reader_ = check(reader, "dds_create_reader");
    waitset_ = check(dds_create_waitset(participant_), "dds_create_waitset");
    const dds_entity_t condition = check(dds_create_readcondition(reader_, DDS_ANY_STATE), "dds_create_readcondition");
    check(dds_waitset_attach(waitset_, condition, condition), "dds_waitset_attach");
  }
  ~JobBatchSpy() { (void)dds_delete(participant_); }
  JobBatchSpy(const JobBatchSpy&) = delete;
  JobBatchSpy& operator=(const JobBatchSpy&) = delete;

  // Waits up to timeout_s for job batches of any worker and takes them all.
  std::vector<bus::JobBatch> take(double timeout_s) {
    check(dds_waitset_wait(waitset_, nullptr, 0, static_cast<dds_duration_t>(timeout_s * 1e9)), "dds_waitset_wait");
    std::vector<bus::JobBatch> out;
    for (;;) {
      void* sample = nullptr;
      dds_sample_info_t info;
      if (check(dds_take(reader_, &sample, &info, 1, 1), "dds_take") == 0) break;
      const auto* c = static_cast<const cafarm_bus_JobBatch*>(sample);
      if (info.valid_data) {
        bus::JobBatch b;
        b.worker_id = c->worker_id;
        b.campaign = c->campaign;
        b.lease_id = c->lease_id;
        b.job_time_limit_s = c->job_time_limit_s;
        for (std::uint32_t k = 0; k < c->specs._length; ++k) b.specs.emplace_back(c->specs._buffer[k]);
        for (std::uint32_t k = 0; k < c->jobs._length; ++k)
          b.jobs.push_back({c->jobs._buffer[k].job_number, c->jobs._buffer[k].encounter_index, c->jobs._buffer[k].spec});
        out.push_back(std::move(b));
      }
      check(dds_return_loan(reader_, &sample, 1), "dds_return_loan");
    }
    return out;
  }

 private:
  static dds_return_t check(dds_return_t rc, const char* what) {
    if (rc < 0) throw std::runtime_error(std::string("rogue participant: ") + what + ": " + dds_strretcode(rc));
    return rc;
  }
  dds_entity_t participant_ = 0, reader_ = 0, waitset_ = 0;
};

}  // namespace cafarm::e2e
