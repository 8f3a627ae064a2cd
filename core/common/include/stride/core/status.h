#pragma once
/// @file
/// Status codes shared by the core: errors without exceptions (STYLE.md).
/// Real-time safe: everything here is constexpr or trivially copyable.

#include <cstdint>

namespace stride::core {

/// Result of an operation that can fail. Zero is success.
enum class Status : std::uint8_t {
  kOk = 0,
  kInvalidArgument,  ///< an input is out of its documented domain
  kOutOfRange,       ///< a value is outside the grid / limits (result clamped)
  kNonFinite,        ///< NaN or Inf seen in an input or produced in an output
  kBadMagic,         ///< a blob does not start with the expected magic
  kBadVersion,       ///< a blob's format version is not supported
  kBadSize,          ///< a buffer is too short or its declared sizes disagree
  kBadChecksum,      ///< CRC mismatch
  kBadAxes,          ///< table axes differ from what the consumer expects
  kInfeasible,       ///< constraints cannot all be met; nearest feasible returned
  kNotReady,         ///< called before configure/activate
  kTimeout,          ///< a deadline passed
  kFault,            ///< a latched fault
};

/// Human-readable name of a status, for logs off the RT thread (static storage).
[[nodiscard]] const char* to_string(Status s) noexcept;

/// True when s is kOk.
[[nodiscard]] constexpr bool ok(Status s) noexcept { return s == Status::kOk; }

}  // namespace stride::core
