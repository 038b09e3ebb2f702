#pragma once
// Result<T>: a value or a HalError. The control path never throws: every hardware call
// returns one of these and the caller decides (the firmware turns errors into faults).
#include <cassert>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace tf::hal {

struct HalError {
  enum class Code { kTimeout, kDisconnected, kBadResponse, kNotFound, kInvalidConfig, kIo, kInvalidArgument };
  Code code = Code::kIo;
  std::string message;  // what was being done, on which device, and why it failed
};

// Stable lower-case name of a code ("timeout", "not_found", ...), for logs and JSON.
std::string_view to_string(HalError::Code code);

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}                 // NOLINT(implicit)
  Result(HalError error) : v_(std::move(error)) {}          // NOLINT(implicit)
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  const T& value() const& { assert(ok()); return std::get<0>(v_); }
  T& value() & { assert(ok()); return std::get<0>(v_); }
  T&& value() && { assert(ok()); return std::get<0>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  const HalError& error() const { assert(!ok()); return std::get<1>(v_); }
  T value_or(T fallback) const { return ok() ? std::get<0>(v_) : std::move(fallback); }

 private:
  std::variant<T, HalError> v_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(HalError error) : error_(std::move(error)), ok_(false) {}  // NOLINT(implicit)
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const HalError& error() const { assert(!ok_); return error_; }

 private:
  HalError error_;
  bool ok_ = true;
};

inline Result<void> ok() { return {}; }

inline HalError make_error(HalError::Code code, std::string message) {
  return HalError{code, std::move(message)};
}

}  // namespace tf::hal
