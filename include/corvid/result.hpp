// A value or an error message, for code that must not throw (the loop) and
// for file formats whose failures are reported to a person.
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace corvid {

struct Error {
  std::string message;
};

template <typename T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}              // NOLINT: implicit by design
  Result(Error error) : error_(std::move(error.message)) {}  // NOLINT

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T& operator*() { return *value_; }
  const T& operator*() const { return *value_; }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  const std::string& error() const { return error_; }

 private:
  std::optional<T> value_;
  std::string error_;
};

// For operations that only succeed or fail.
struct Done {};
using Status = Result<Done>;
inline Status success() {
  return Done{};
}

}  // namespace corvid
