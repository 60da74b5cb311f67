// A message between ranks as bytes (exchange_bytes): Writer appends trivially copyable values,
// Reader takes them back in the same order. Header only.
#pragma once

#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "core/types.hpp"

namespace satdem::parallel {

class Writer {
 public:
  explicit Writer(std::vector<std::byte>& b) : b_(b) {}
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::byte*>(&v);
    b_.insert(b_.end(), p, p + sizeof(T));
  }
  void put_vec(const Vec3& v) {
    for (int c = 0; c < 3; ++c) put(v[c]);
  }

 private:
  std::vector<std::byte>& b_;
};

class Reader {
 public:
  explicit Reader(const std::vector<std::byte>& b) : b_(b) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (at_ + sizeof(T) > b_.size()) throw std::logic_error("a message between ranks ended early");
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  Vec3 get_vec() {
    Vec3 v;
    for (int c = 0; c < 3; ++c) v[c] = get<double>();
    return v;
  }
  bool done() const { return at_ == b_.size(); }

 private:
  const std::vector<std::byte>& b_;
  std::size_t at_ = 0;
};

}  // namespace satdem::parallel
