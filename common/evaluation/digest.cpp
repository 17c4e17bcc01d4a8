#include "evaluation/digest.hpp"

#include <openssl/evp.h>

#include <charconv>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace cafarm {

namespace {

// Appends values as nlohmann::json's dump() prints them.
class CanonicalWriter {
 public:
  explicit CanonicalWriter(std::string& out) : out_(out) {}
  CanonicalWriter& key(const char* name) {
    out_ += first_ ? "{\"" : ",\"";
    first_ = false;
    out_ += name;
    out_ += "\":";
    return *this;
  }
  void value(bool v) { out_ += v ? "true" : "false"; }
  void value(int v) {
    char text[16];
    out_.append(text, std::to_chars(text, text + sizeof text, v).ptr);
  }
  // nlohmann's own shortest round-trip form (its serializer's dump_float).
  void value(double v) {
    if (!std::isfinite(v)) {
      out_ += "null";
      return;
    }
    char text[64];
    out_.append(text, nlohmann::detail::to_chars(text, text + sizeof text, v));
  }
  void value(const char* v) {  // a plain ASCII word: nothing to escape
    out_ += '"';
    out_ += v;
    out_ += '"';
  }
  void end() { out_ += first_ ? "{}" : "}"; }

 private:
  std::string& out_;
  bool first_ = true;
};

}  // namespace

std::string canonical_result(const JobResult& r) {
  // The text of nlohmann::json(r).dump() (to_json, sim/job.cpp): keys sorted
  // as its std::map sorts them, doubles in the shortest form that reads back
  // to the same value, so one text per value. Written directly, without the
  // intermediate JSON object: the coordinator makes one per stored result
  // (issue 14, item 3). Test: CanonicalResult.IsTheJsonDumpOfTheResult.
  std::string out;
  out.reserve(720);
  CanonicalWriter w(out);
  w.key("alert").value(r.alert);
  w.key("clear_of_conflict").value(r.clear_of_conflict);
  w.key("conflicts").value(r.conflicts);
  w.key("feedback_availability").value(r.feedback_availability);
  w.key("feedback_error").value(r.feedback_error);
  w.key("first_alert_range_h_m").value(r.first_alert_range_h_m);
  w.key("first_alert_range_v_m").value(r.first_alert_range_v_m);
  w.key("first_alert_s").value(r.first_alert_s);
  w.key("first_alert_tcpa_s").value(r.first_alert_tcpa_s);
  w.key("host_horizontally_accelerating").value(r.host_horizontally_accelerating);
  w.key("host_turning").value(r.host_turning);
  w.key("host_vertically_accelerating").value(r.host_vertically_accelerating);
  w.key("intruder_horizontally_accelerating").value(r.intruder_horizontally_accelerating);
  w.key("intruder_turning").value(r.intruder_turning);
  w.key("intruder_vertically_accelerating").value(r.intruder_vertically_accelerating);
  w.key("min_horizontal_m").value(r.min_horizontal_m);
  w.key("min_horizontal_unequipped_m").value(r.min_horizontal_unequipped_m);
  w.key("min_vertical_m").value(r.min_vertical_m);
  w.key("min_vertical_unequipped_m").value(r.min_vertical_unequipped_m);
  w.key("nmac").value(r.nmac);
  w.key("nmac_unequipped").value(r.nmac_unequipped);
  w.key("outcome").value(outcome_name(r.outcome));
  w.end();
  return out;
}

struct ResultsDigest::Impl {
  EVP_MD_CTX* ctx = nullptr;
  ~Impl() { EVP_MD_CTX_free(ctx); }
};

ResultsDigest::ResultsDigest(const DigestLabels& labels) : impl_(std::make_unique<Impl>()) {
  impl_->ctx = EVP_MD_CTX_new();
  if (impl_->ctx == nullptr || EVP_DigestInit_ex(impl_->ctx, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("cannot initialise SHA-256");
  // Each label line is one JSON array, so no name (it may hold tabs or
  // newlines) can shift what another field says.
  auto line = [&](const nlohmann::json& fields) {
    const std::string text = fields.dump() + "\n";
    EVP_DigestUpdate(impl_->ctx, text.data(), text.size());
  };
  line(nlohmann::json::array({"cafarm results digest", kDigestVersion}));
  line(nlohmann::json::array({"campaign", labels.seed, labels.encounter_count, labels.step_s}));
  for (std::size_t c = 0; c < labels.conditions.size(); ++c) {
    const DigestLabels::Condition& k = labels.conditions[c];
    line(nlohmann::json::array({"condition", c, k.name, k.field_of_regard, k.noise, k.noise_level,
                                k.roll_stabilised_for, k.intruder_disturbance, k.parameters}));
  }
  for (std::size_t l = 0; l < labels.logics.size(); ++l) {
    const DigestLabels::Logic& k = labels.logics[l];
    line(nlohmann::json::array({"logic", l, k.name, k.kind, k.parameters}));
  }
}

ResultsDigest::~ResultsDigest() = default;

DigestLabels::Logic DigestLabels::logic(std::string name, nlohmann::json kind, nlohmann::json parameters) {
  if (kind == "plugin" && parameters.is_object()) parameters.erase("path");
  return {std::move(name), std::move(kind), std::move(parameters)};
}

void ResultsDigest::add(std::uint64_t job, const std::string& canonical_result_text) {
  const std::string line = std::to_string(job) + "\t" + canonical_result_text + "\n";
  EVP_DigestUpdate(impl_->ctx, line.data(), line.size());
}

std::string ResultsDigest::hex() {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_DigestFinal_ex(impl_->ctx, md, &length);
  return hex_text(md, length);
}

std::string hex_text(const unsigned char* bytes, unsigned int length) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < length; ++i) {
    out += digits[bytes[i] >> 4];
    out += digits[bytes[i] & 15];
  }
  return out;
}

}  // namespace cafarm
