#pragma once
// The one error type of the digital pipeline: a message a user can act on, naming the file,
// the item and what to do ("model.obj: 12 faces reference missing vertex 4051").
#include <stdexcept>
#include <string>

namespace tf::sim {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace tf::sim
