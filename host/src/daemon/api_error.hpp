#pragma once
// An error the API answers with: an HTTP status and a message that says what to change.
// Every handler's failure becomes {"error": {"code": STATUS, "message": "..."}}.
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace tf::host::daemon {

struct ApiError : std::runtime_error {
  ApiError(int status_code, const std::string& message, nlohmann::json details = nullptr)
      : std::runtime_error(message), status(status_code), extra(std::move(details)) {}
  int status;
  nlohmann::json extra;
};

}  // namespace tf::host::daemon
