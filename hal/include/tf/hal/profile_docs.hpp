#pragma once
// Every built-in device profile rendered as JSON (`thermoform-hal --print-profiles`) and as
// the markdown tables in docs/hardware.md (`--print-profiles-markdown`; a test keeps the
// document equal to the code).
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace tf::hal {

nlohmann::json profiles_json();
std::string profiles_markdown();

}  // namespace tf::hal
