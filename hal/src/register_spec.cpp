#include "tf/hal/register_spec.hpp"

#include <cmath>
#include <string>

namespace tf::hal {

std::string_view to_string(RegisterTable table) {
  switch (table) {
    case RegisterTable::kCoil: return "coil";
    case RegisterTable::kDiscreteInput: return "discrete_input";
    case RegisterTable::kInputRegister: return "input_register";
    case RegisterTable::kHoldingRegister: return "holding_register";
  }
  return "unknown";
}

std::optional<RegisterTable> register_table_from_string(std::string_view word) {
  if (word == "coil") return RegisterTable::kCoil;
  if (word == "discrete_input") return RegisterTable::kDiscreteInput;
  if (word == "input_register") return RegisterTable::kInputRegister;
  if (word == "holding_register") return RegisterTable::kHoldingRegister;
  return std::nullopt;
}

std::string_view to_string(RegisterAccess access) {
  switch (access) {
    case RegisterAccess::kRead: return "read";
    case RegisterAccess::kWrite: return "write";
    case RegisterAccess::kReadWrite: return "read_write";
  }
  return "unknown";
}

double decode(const RegisterSpec& spec, std::uint16_t raw) {
  const double counts = spec.is_signed ? static_cast<double>(static_cast<std::int16_t>(raw)) : static_cast<double>(raw);
  return counts * spec.scale;
}

Result<std::uint16_t> encode(const RegisterSpec& spec, double value) {
  if (!std::isfinite(value) || spec.scale == 0.0) {
    return make_error(HalError::Code::kInvalidArgument,
                      std::string(spec.name) + ": value " + std::to_string(value) + " cannot be encoded");
  }
  const double counts = std::round(value / spec.scale);
  const double lo = spec.is_signed ? -32768.0 : 0.0;
  const double hi = spec.is_signed ? 32767.0 : 65535.0;
  if (counts < lo || counts > hi) {
    return make_error(HalError::Code::kInvalidArgument,
                      std::string(spec.name) + ": value " + std::to_string(value) + " " + std::string(spec.unit) +
                          " is outside the register's range " + std::to_string(lo * spec.scale) + " … " +
                          std::to_string(hi * spec.scale));
  }
  if (spec.is_signed) return static_cast<std::uint16_t>(static_cast<std::int16_t>(counts));
  return static_cast<std::uint16_t>(counts);
}

}  // namespace tf::hal
