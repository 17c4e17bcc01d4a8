#pragma once
// The fuzz targets' reader of typed fields from the fuzzer's bytes (the
// numbers of a sample off the bus: any bits).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace cafarm::fuzz {

// Takes the next field's bytes from the input (zeros once it is used up).
class Fields {
 public:
  Fields(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  template <typename T>
  T next() {
    unsigned char bytes[sizeof(T)] = {};
    for (unsigned char& b : bytes) b = at_ < size_ ? data_[at_++] : 0;
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    return value;
  }
  bool flag() { return (next<std::uint8_t>() & 1u) != 0; }  // the deserializer admits only 0 and 1
  // A text of up to `max` bytes: a length byte, then that many bytes.
  std::string text(std::size_t max) {
    std::string out;
    const std::size_t n = next<std::uint8_t>() % (max + 1);
    for (std::size_t k = 0; k < n && at_ < size_; ++k) out.push_back(static_cast<char>(data_[at_++]));
    return out;
  }
  // The rest of the input, unread.
  std::string rest() {
    std::string out(reinterpret_cast<const char*>(data_) + at_, size_ - at_);
    at_ = size_;
    return out;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

}  // namespace cafarm::fuzz
