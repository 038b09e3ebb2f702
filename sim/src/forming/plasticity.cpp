// Additive plasticity with exactly integrated creep, the plastic rest pose, rest angles and
// incompressible thickness (paper §3.2).
#include "tf/sim/forming/plasticity.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <string>

#include "tf/sim/forming/dihedral_angle.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/green_strain.hpp"

namespace tf::sim {
namespace {

void flat_corners(const Sheet& sheet, int f, Vec2 q[3]) {
  for (int c = 0; c < 3; ++c) q[c] = sheet.X_flat.row(sheet.F(f, c)).head<2>().transpose();
}

Vec3 flat_sq_len(const Vec2 q[3]) {
  return {(q[2] - q[1]).squaredNorm(), (q[0] - q[2]).squaredNorm(), (q[1] - q[0]).squaredNorm()};
}

Mat3 flat_T(const Sheet& sheet, int f, Vec2 q[3]) {
  flat_corners(sheet, f, q);
  try {
    return strain_matrix_T(q[0], q[1], q[2]);
  } catch (const Error& e) {
    throw Error("sheet face " + std::to_string(f) + ": flat triangle is degenerate (" + e.what() + ")");
  }
}

Vec3 current_sq_len(const Sheet& sheet, const Eigen::VectorXd& x, int f) {
  return squared_edge_lengths(x.segment<3>(3 * sheet.F(f, 0)), x.segment<3>(3 * sheet.F(f, 1)),
                              x.segment<3>(3 * sheet.F(f, 2)));
}

void check_positions(const Sheet& sheet, const Eigen::VectorXd& x, const char* what) {
  if (x.size() != 3 * sheet.num_vertices())
    throw Error(std::string(what) + ": " + std::to_string(x.size()) + " coordinates for a sheet of " +
                std::to_string(sheet.num_vertices()) + " vertices");
}

}  // namespace

double creep_factor(double creep_per_s, double dt) { return -std::expm1(-creep_per_s * dt); }

Eigen::Vector3d total_strain(const Sheet& sheet, const Eigen::VectorXd& x, int f) {
  Vec2 q[3];
  const Mat3 T = flat_T(sheet, f, q);
  return T * (current_sq_len(sheet, x, f) - flat_sq_len(q));
}

void rebuild_rest_pose(Sheet& sheet) {
  if (sheet.plastic_strain.rows() != sheet.num_faces()) sheet.plastic_strain.setZero(sheet.num_faces(), 3);
  sheet.rest_sq_len.resize(sheet.num_faces(), 3);
  for (int f = 0; f < sheet.num_faces(); ++f) {
    Vec2 q[3];
    const Mat3 T = flat_T(sheet, f, q);
    const Vec3 ep = sheet.plastic_strain.row(f).transpose();
    const Vec3 rest = flat_sq_len(q) + sq_length_change_for_strain(T, ep);
    Vec2 r0, r1, r2;
    if (!triangle_from_sq_lengths(rest, r0, r1, r2)) {
      std::ostringstream msg;
      msg << "sheet face " << f << ": the plastic rest shape is not a triangle (squared rest lengths " << rest[0]
          << ", " << rest[1] << ", " << rest[2] << " m^2 from plastic strain (" << ep[0] << ", " << ep[1] << ", "
          << ep[2] << ")); the plastic flow of one step collapsed the face: use a smaller time step or check "
          << "creep_per_s and yield_strain";
      throw Error(msg.str());
    }
    sheet.rest_sq_len.row(f) = rest.transpose();
  }
}

PlasticityReport update_plastic_strain(Sheet& sheet, const Eigen::VectorXd& x, const Params& params, double dt) {
  if (!(dt > 0.0)) throw Error("plasticity: time step must be > 0 s, got " + std::to_string(dt));
  check_positions(sheet, x, "plasticity");
  if (sheet.plastic_strain.rows() != sheet.num_faces()) sheet.plastic_strain.setZero(sheet.num_faces(), 3);
  const double factor = creep_factor(params.creep_per_s, dt);
  PlasticityReport report;
  for (int f = 0; f < sheet.num_faces(); ++f) {
    const Vec3 eps = total_strain(sheet, x, f);
    const Vec3 ep = sheet.plastic_strain.row(f).transpose();
    const Vec3 ee = eps - ep;
    const double norm = strain_frobenius_norm(eps);
    report.max_strain_norm = std::max(report.max_strain_norm, norm);
    report.max_elastic_strain_norm = std::max(report.max_elastic_strain_norm, strain_frobenius_norm(ee));
    if (norm > params.yield_strain && factor > 0.0) {
      sheet.plastic_strain.row(f) = (ep + factor * ee).transpose();
      ++report.yielded_faces;
    }
  }
  rebuild_rest_pose(sheet);
  return report;
}

void update_rest_angles(Sheet& sheet, const Eigen::VectorXd& x) {
  check_positions(sheet, x, "rest angles");
  const int nh = static_cast<int>(sheet.hinges.size());
  sheet.rest_angle.resize(nh);
  for (int e = 0; e < nh; ++e) {
    const Hinge& h = sheet.hinges[e];
    sheet.rest_angle[e] = dihedral_angle(x.segment<3>(3 * h.v0), x.segment<3>(3 * h.v1), x.segment<3>(3 * h.v2),
                                         x.segment<3>(3 * h.v3));
  }
}

void update_thickness(Sheet& sheet, const Eigen::VectorXd& x) {
  check_positions(sheet, x, "thickness");
  sheet.thickness.resize(sheet.num_faces());
  for (int f = 0; f < sheet.num_faces(); ++f) {
    const Vec3 x0 = x.segment<3>(3 * sheet.F(f, 0));
    const double area = 0.5 * (x.segment<3>(3 * sheet.F(f, 1)) - x0).cross(x.segment<3>(3 * sheet.F(f, 2)) - x0).norm();
    if (!(area > 0.0))
      throw Error("sheet face " + std::to_string(f) + " has collapsed to zero area; its thickness V / A is "
                  "undefined (the step that produced it should have been rejected)");
    sheet.thickness[f] = sheet.volume[f] / area;
  }
}

PlasticityReport update_after_step(Sheet& sheet, const Eigen::VectorXd& x, const Params& params, double dt) {
  PlasticityReport report = update_plastic_strain(sheet, x, params, dt);
  update_rest_angles(sheet, x);
  update_thickness(sheet, x);
  return report;
}

}  // namespace tf::sim
