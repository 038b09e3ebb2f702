#include "tf/sim/forming/admissible_step.hpp"

#include <Eigen/Geometry>
#include <limits>
#include <string>

#include "tf/sim/error.hpp"

namespace tf::sim {
namespace {

Eigen::Vector3d area_vector(const Faces& F, int f, const Eigen::VectorXd& x) {
  const Eigen::Vector3d a = x.segment<3>(3 * F(f, 0)), b = x.segment<3>(3 * F(f, 1)), c = x.segment<3>(3 * F(f, 2));
  return (b - a).cross(c - a);
}

}  // namespace

AdmissibleStep::AdmissibleStep(const Sheet& sheet, double min_area_ratio)
    : sheet_(sheet), min_area_ratio_(min_area_ratio) {
  if (!(min_area_ratio > 0 && min_area_ratio < 1))
    throw Error("admissible step: min_area_ratio must be in (0, 1), got " + std::to_string(min_area_ratio));
}

void AdmissibleStep::reset(const Eigen::VectorXd& x_start) {
  if (x_start.size() != 3 * sheet_.num_vertices())
    throw Error("admissible step: " + std::to_string(x_start.size()) + " coordinates for " +
                std::to_string(sheet_.num_vertices()) + " vertices");
  start_area_vector_.resize(sheet_.num_faces());
  for (int f = 0; f < sheet_.num_faces(); ++f) start_area_vector_[f] = area_vector(sheet_.F, f, x_start);
}

bool AdmissibleStep::face_admissible(int f, const Eigen::VectorXd& x) const {
  const Eigen::Vector3d& n0 = start_area_vector_[f];
  const Eigen::Vector3d n = area_vector(sheet_.F, f, x);
  // Orientation kept (the normal turned by less than 90 degrees) and the area above the bound.
  const double a0 = n0.norm();
  return n.dot(n0) > 0 && n.norm() >= min_area_ratio_ * a0;
}

double AdmissibleStep::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd*, Triplets*, bool) const {
  if (start_area_vector_.size() != static_cast<size_t>(sheet_.num_faces()))
    throw Error("admissible step: evaluated before reset()");
  for (int f = 0; f < sheet_.num_faces(); ++f) {
    bool has_free = false;
    for (int k = 0; k < 3; ++k) has_free |= sheet_.state[sheet_.F(f, k)] == VertexState::kFree;
    if (has_free && !face_admissible(f, x)) return std::numeric_limits<double>::infinity();
  }
  return 0;
}

}  // namespace tf::sim
