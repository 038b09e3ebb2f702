// thermoform params: print the default parameter file, the JSON Schema, or check a file.
#include <iostream>

#include "tf/host/command.hpp"
#include "tf/sim/params.hpp"

namespace {

tf::host::CommandRegistrar reg{
    "params", "Print default PARAMS.json (--defaults), its JSON Schema (--schema), or --check a file",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto schema = std::make_shared<bool>(false);
      auto check = std::make_shared<std::string>();
      auto defaults = std::make_shared<bool>(false);
      cmd.add_flag("--schema", *schema, "print the JSON Schema of the parameter file");
      cmd.add_option("--check", *check, "validate PARAMS.json and print it with every default filled in");
      cmd.add_flag("--defaults", *defaults, "print the default parameters (the paper's calibrated values); the default action");
      return [=]() {
        if (*schema) {
          std::cout << tf::sim::params_json_schema();
        } else if (!check->empty()) {
          std::cout << tf::sim::params_to_json_text(tf::sim::load_params(*check));
        } else {
          std::cout << tf::sim::params_to_json_text(tf::sim::Params{});
        }
        return 0;
      };
    }};

}  // namespace
