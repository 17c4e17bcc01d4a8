#include "evaluation/digest.hpp"

#include <openssl/evp.h>

#include <stdexcept>

namespace cafarm {

std::string canonical_result(const JobResult& result) {
  // nlohmann::json keeps keys sorted and prints doubles in the shortest form
  // that reads back to the same value: one text per value.
  return nlohmann::json(result).dump();
}

struct ResultsDigest::Impl {
  EVP_MD_CTX* ctx = nullptr;
  ~Impl() { EVP_MD_CTX_free(ctx); }
};

ResultsDigest::ResultsDigest() : impl_(std::make_unique<Impl>()) {
  impl_->ctx = EVP_MD_CTX_new();
  if (impl_->ctx == nullptr || EVP_DigestInit_ex(impl_->ctx, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("cannot initialise SHA-256");
}

ResultsDigest::~ResultsDigest() = default;

void ResultsDigest::add_parameter_line(const std::string& line) {
  const std::string text = line + "\n";
  EVP_DigestUpdate(impl_->ctx, text.data(), text.size());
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
