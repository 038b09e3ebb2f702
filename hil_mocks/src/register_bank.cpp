// A mock device's Modbus tables, spanning exactly its profile rows.
#include <modbus/modbus.h>

#include <algorithm>
#include <cmath>
#include <new>

#include "tf/hil/error.hpp"
#include "tf/hil/mock_devices.hpp"

namespace tf::hil {
namespace {

int index(hal::RegisterTable t) { return static_cast<int>(t); }
bool is_bit_table(hal::RegisterTable t) {
  return t == hal::RegisterTable::kCoil || t == hal::RegisterTable::kDiscreteInput;
}

}  // namespace

RegisterBank::RegisterBank(std::vector<hal::RegisterSpec> rows) : rows_(std::move(rows)) {
  int lo[4] = {65536, 65536, 65536, 65536}, hi[4] = {-1, -1, -1, -1};
  for (const auto& r : rows_) {
    const int t = index(r.table);
    lo[t] = std::min<int>(lo[t], r.address);
    hi[t] = std::max<int>(hi[t], r.address);
  }
  for (int t = 0; t < 4; ++t) {
    start_[t] = hi[t] < 0 ? 0 : static_cast<std::uint16_t>(lo[t]);
    size_[t] = hi[t] < 0 ? 0 : hi[t] - lo[t] + 1;
  }
  mapping_ = modbus_mapping_new_start_address(start_[0], static_cast<unsigned>(size_[0]), start_[1],
                                              static_cast<unsigned>(size_[1]), start_[3],
                                              static_cast<unsigned>(size_[3]), start_[2],
                                              static_cast<unsigned>(size_[2]));
  if (mapping_ == nullptr) throw std::bad_alloc();
}

RegisterBank::~RegisterBank() { modbus_mapping_free(mapping_); }

std::optional<int> RegisterBank::check(hal::RegisterTable table, std::uint16_t address, int count,
                                       bool write) const {
  if (count <= 0) return MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
  for (int a = address; a < address + count; ++a) {
    const auto row = std::find_if(rows_.begin(), rows_.end(), [&](const hal::RegisterSpec& r) {
      return r.table == table && r.address == a;
    });
    if (row == rows_.end()) return MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS;
    const bool readable = row->access != hal::RegisterAccess::kWrite;
    const bool writable = row->access != hal::RegisterAccess::kRead;
    if (write ? !writable : !readable) return MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS;
  }
  return std::nullopt;
}

std::uint16_t RegisterBank::raw(const hal::RegisterSpec& spec) const {
  const int t = index(spec.table);
  const int i = spec.address - start_[t];
  if (i < 0 || i >= size_[t]) throw HilError("mock register " + std::string(spec.name) + " is not in the bank");
  switch (spec.table) {
    case hal::RegisterTable::kCoil: return mapping_->tab_bits[i];
    case hal::RegisterTable::kDiscreteInput: return mapping_->tab_input_bits[i];
    case hal::RegisterTable::kInputRegister: return mapping_->tab_input_registers[i];
    case hal::RegisterTable::kHoldingRegister: return mapping_->tab_registers[i];
  }
  return 0;
}

void RegisterBank::set_raw(const hal::RegisterSpec& spec, std::uint16_t v) {
  const int t = index(spec.table);
  const int i = spec.address - start_[t];
  if (i < 0 || i >= size_[t]) throw HilError("mock register " + std::string(spec.name) + " is not in the bank");
  switch (spec.table) {
    case hal::RegisterTable::kCoil: mapping_->tab_bits[i] = v ? 1 : 0; break;
    case hal::RegisterTable::kDiscreteInput: mapping_->tab_input_bits[i] = v ? 1 : 0; break;
    case hal::RegisterTable::kInputRegister: mapping_->tab_input_registers[i] = v; break;
    case hal::RegisterTable::kHoldingRegister: mapping_->tab_registers[i] = v; break;
  }
}

double RegisterBank::value(const hal::RegisterSpec& spec) const { return hal::decode(spec, raw(spec)); }

void RegisterBank::set_value(const hal::RegisterSpec& spec, double v) {
  double counts = std::round(v / spec.scale);
  if (!std::isfinite(counts)) counts = 0.0;
  if (spec.is_signed) {
    counts = std::clamp(counts, -32768.0, 32767.0);
    set_raw(spec, static_cast<std::uint16_t>(static_cast<std::int16_t>(counts)));
  } else {
    set_raw(spec, static_cast<std::uint16_t>(std::clamp(counts, 0.0, 65535.0)));
  }
}

bool RegisterBank::bit(hal::RegisterTable table, std::uint16_t address) const {
  hal::RegisterSpec s;
  s.table = table;
  s.address = address;
  return raw(s) != 0;
}

void RegisterBank::set_bit(hal::RegisterTable table, std::uint16_t address, bool on) {
  if (!is_bit_table(table)) throw HilError("set_bit on a register table");
  hal::RegisterSpec s;
  s.table = table;
  s.address = address;
  set_raw(s, on ? 1 : 0);
}

MockDevice::MockDevice(std::string name, int unit_id, std::vector<hal::RegisterSpec> rows)
    : name_(std::move(name)), unit_id_(unit_id), bank_(std::move(rows)) {
  if (unit_id < 1 || unit_id > 247) {
    throw HilError("mock device " + name_ + ": unit id must be from 1 to 247, got " + std::to_string(unit_id));
  }
}

std::optional<int> MockDevice::check(int, hal::RegisterTable table, std::uint16_t address, int count,
                                     bool write) const {
  return bank_.check(table, address, count, write);
}

}  // namespace tf::hil
