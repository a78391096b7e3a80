#pragma once
// Private: little-endian builders and a bounds-checked cursor for MCAP records.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace alma::recorder::mcap::detail {

class Builder {
 public:
  explicit Builder(std::vector<uint8_t>& out) : out_(out) {}
  void U8(uint8_t v) { out_.push_back(v); }
  void U16(uint16_t v) { Raw(&v, 2); }
  void U32(uint32_t v) { Raw(&v, 4); }
  void U64(uint64_t v) { Raw(&v, 8); }
  void Str(const std::string& s) {
    U32(static_cast<uint32_t>(s.size()));
    Raw(s.data(), s.size());
  }
  void Raw(const void* p, size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    out_.insert(out_.end(), b, b + n);
  }
  size_t Size() const { return out_.size(); }
  /// Starts a record: opcode and a length placeholder; EndRecord(pos) patches the length.
  size_t BeginRecord(uint8_t opcode) {
    U8(opcode);
    const size_t pos = out_.size();
    U64(0);
    return pos;
  }
  void EndRecord(size_t pos) { PatchU64(pos, out_.size() - pos - 8); }
  size_t BeginU32Length() {
    const size_t pos = out_.size();
    U32(0);
    return pos;
  }
  void EndU32Length(size_t pos) {
    const uint32_t n = static_cast<uint32_t>(out_.size() - pos - 4);
    std::memcpy(out_.data() + pos, &n, 4);
  }
  void PatchU64(size_t pos, uint64_t v) { std::memcpy(out_.data() + pos, &v, 8); }

 private:
  std::vector<uint8_t>& out_;
};

/// Reads fields from [p, end); every read checks the bounds and sets ok = false instead of overrunning.
class Cursor {
 public:
  Cursor(const uint8_t* p, size_t n) : p_(p), end_(p + n) {}
  bool ok = true;
  size_t Left() const { return static_cast<size_t>(end_ - p_); }
  const uint8_t* Pos() const { return p_; }
  template <class T>
  T Num() {
    T v{};
    if (!ok || Left() < sizeof(T)) {
      ok = false;
      return v;
    }
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  uint8_t U8() { return Num<uint8_t>(); }
  uint16_t U16() { return Num<uint16_t>(); }
  uint32_t U32() { return Num<uint32_t>(); }
  uint64_t U64() { return Num<uint64_t>(); }
  std::string Str() {
    const uint32_t n = U32();
    if (!ok || Left() < n) {
      ok = false;
      return {};
    }
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  /// A sub-range of `n` bytes (for length-prefixed arrays and maps).
  Cursor Sub(uint64_t n) {
    if (!ok || Left() < n) {
      ok = false;
      return Cursor(p_, 0);
    }
    Cursor c(p_, static_cast<size_t>(n));
    p_ += n;
    return c;
  }
  void Skip(uint64_t n) { Sub(n); }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

}  // namespace alma::recorder::mcap::detail
