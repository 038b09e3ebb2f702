#pragma once
// The simulated machine's error for bad configuration and bad requests (a parameter out of
// range, an unknown fault name, socat missing): a message naming the item and what to do.
#include <stdexcept>
#include <string>

namespace tf::hil {

class HilError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace tf::hil
