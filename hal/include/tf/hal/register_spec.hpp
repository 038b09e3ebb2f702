#pragma once
// One row of a field-device profile table: where a value lives, how to scale it, and where
// the address comes from. The drivers in devices/ and the mock devices in hil_mocks/ read the
// SAME rows, so driver and mock can never disagree about a register.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "tf/hal/result.hpp"

namespace tf::hal {

enum class RegisterTable { kCoil, kDiscreteInput, kInputRegister, kHoldingRegister };
enum class RegisterAccess { kRead, kWrite, kReadWrite };

// "coil", "discrete_input", "input_register", "holding_register" (the config file's words).
std::string_view to_string(RegisterTable table);
std::optional<RegisterTable> register_table_from_string(std::string_view word);
std::string_view to_string(RegisterAccess access);

struct RegisterSpec {
  std::string_view name;  // role in the profile: "pv", "status", "sp_write", ...
  RegisterTable table = RegisterTable::kHoldingRegister;
  std::uint16_t address = 0;  // 0-based PDU address
  // engineering value = raw * scale (raw read as two's complement when is_signed); for
  // bit fields and command words scale is 1.
  double scale = 1.0;
  bool is_signed = false;
  std::string_view unit;  // "degC", "percent", "A", "Hz", "kPa", "" for words
  RegisterAccess access = RegisterAccess::kRead;
  std::string_view source;  // the manual (and section) the address comes from
  bool verify = false;      // true: the source was indirect; check it on the real device
  bool present = true;      // false: this family does not have the item
};

// raw <-> engineering value with the spec's scale and signedness.
double decode(const RegisterSpec& spec, std::uint16_t raw);
// Rounds to the nearest count; kInvalidArgument (naming the spec) when out of the 16-bit range.
Result<std::uint16_t> encode(const RegisterSpec& spec, double value);

// Renderings of profile tables (docs/hardware.md embeds the markdown; a test checks that the
// document still matches the code).
// | item | table | address | scale | unit | access | verify | source |
std::string register_rows_markdown(const std::vector<const RegisterSpec*>& rows);
// [{"name":..,"table":..,"address":..,"address_hex":"0x2000","scale":..,"signed":..,"unit":..,
//   "access":..,"verify":..,"source":..}, ...] (rows with present == false left out)
nlohmann::json register_rows_json(const std::vector<const RegisterSpec*>& rows);

}  // namespace tf::hal
