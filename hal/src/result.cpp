#include "tf/hal/result.hpp"

namespace tf::hal {

std::string_view to_string(HalError::Code code) {
  switch (code) {
    case HalError::Code::kTimeout: return "timeout";
    case HalError::Code::kDisconnected: return "disconnected";
    case HalError::Code::kBadResponse: return "bad_response";
    case HalError::Code::kNotFound: return "not_found";
    case HalError::Code::kInvalidConfig: return "invalid_config";
    case HalError::Code::kIo: return "io";
    case HalError::Code::kInvalidArgument: return "invalid_argument";
  }
  return "unknown";
}

}  // namespace tf::hal
