// Markdown and JSON renderings of profile rows: the docs and `thermoform-hal --print-profiles`
// are generated from the same tables the drivers and mocks use.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "tf/hal/register_spec.hpp"

namespace tf::hal {
namespace {
std::string hex4(std::uint16_t a) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%04X", a);
  return b;
}
std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
}  // namespace

std::string register_rows_markdown(const std::vector<const RegisterSpec*>& rows) {
  std::string s = "| item | table | address | scale | unit | access | verify | source |\n";
  s += "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto* r : rows) {
    if (!r->present) continue;
    s += "| " + std::string(r->name) + " | " + std::string(to_string(r->table)) + " | " + hex4(r->address) + " | " +
         number(r->scale) + (r->is_signed ? " (signed)" : "") + " | " + std::string(r->unit) + " | " +
         std::string(to_string(r->access)) + " | " + (r->verify ? "**verify**" : "") + " | " + std::string(r->source) +
         " |\n";
  }
  return s;
}

nlohmann::json register_rows_json(const std::vector<const RegisterSpec*>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto* r : rows) {
    if (!r->present) continue;
    a.push_back({{"name", r->name},
                 {"table", to_string(r->table)},
                 {"address", r->address},
                 {"address_hex", hex4(r->address)},
                 {"scale", r->scale},
                 {"signed", r->is_signed},
                 {"unit", r->unit},
                 {"access", to_string(r->access)},
                 {"verify", r->verify},
                 {"source", r->source}});
  }
  return a;
}

}  // namespace tf::hal
