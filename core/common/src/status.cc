#include "stride/core/status.h"

namespace stride::core {

const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kInvalidArgument:
      return "invalid argument";
    case Status::kOutOfRange:
      return "out of range";
    case Status::kNonFinite:
      return "non-finite value";
    case Status::kBadMagic:
      return "bad magic";
    case Status::kBadVersion:
      return "unsupported version";
    case Status::kBadSize:
      return "bad size";
    case Status::kBadChecksum:
      return "checksum mismatch";
    case Status::kBadAxes:
      return "axes do not match";
    case Status::kInfeasible:
      return "infeasible";
    case Status::kNotReady:
      return "not ready";
    case Status::kTimeout:
      return "timeout";
    case Status::kFault:
      return "fault";
  }
  return "unknown status";
}

}  // namespace stride::core
