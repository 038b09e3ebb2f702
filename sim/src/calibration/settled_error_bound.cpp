#include "tf/sim/calibration/settled_error_bound.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>

#include "tf/sim/calibration/measured_error.hpp"
#include "tf/sim/error.hpp"

namespace tf::sim {

SettledErrorBound::SettledErrorBound(const MeasuredSheet& measured, double max_translation_mm)
    : measured_(measured), max_translation_mm_(max_translation_mm) {}

void SettledErrorBound::locate(const FormingStep& step) {
  if (!step.F || !step.flat_mm) throw Error("settled error bound: the step carries no sheet mesh");
  // The same locator and the same rule as measured_error (located, confidence > 0), so the
  // points and their weights are the ones the final error counts.
  const FlatSheetLocator loc(*step.flat_mm, *step.F);
  located_.assign(measured_.points.size(), {});
  total_weight_ = 0;
  for (size_t i = 0; i < measured_.points.size(); ++i) {
    const auto& p = measured_.points[i];
    const FlatSheetLocator::Hit h = loc.locate(p.flat_mm);
    if (h.face < 0 || p.confidence <= 0) continue;
    located_[i] = {h.face, h.bary};
    total_weight_ += p.confidence;
  }
}

double SettledErrorBound::lower_bound_mm(const FormingStep& step) {
  if (located_.empty()) locate(step);
  // A clamped vertex never moves in the simulation frame, but the result is given in the mold's
  // frame, which moves up until the raise ends; from the vacuum phase on it is final too.
  const bool mold_still = std::string_view(step.phase) == "vacuum";
  std::vector<Eigen::Vector3d> s, q;
  std::vector<double> w;
  for (size_t i = 0; i < located_.size(); ++i) {
    const Located& l = located_[i];
    if (l.face < 0) continue;
    bool settled = true;
    for (int k = 0; k < 3 && settled; ++k) {
      const VertexState v = step.state[(*step.F)(l.face, k)];
      settled = v == VertexState::kGlued || (v == VertexState::kClamped && mold_still);
    }
    if (!settled) continue;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) x += l.bary[k] * step.in_mold_frame_m((*step.F)(l.face, k));
    s.push_back(x * 1e3);
    q.push_back(measured_.points[i].position_mm);
    w.push_back(measured_.points[i].confidence);
  }
  settled_ = static_cast<int>(s.size());
  if (s.empty() || !(total_weight_ > 0)) return 0;
  const TranslationFit fit = fit_translation(s, q, w, max_translation_mm_);
  const Eigen::Vector3d& t = fit.translation_mm;
  double f = 0;
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3d r = s[i] + t - q[i];
    const double d = r.norm();
    f += w[i] * d;
    if (d > 0) g += (w[i] / d) * r;  // a subgradient (0 for a term at its kink)
  }
  return std::max(0.0, (f - g.dot(t) - max_translation_mm_ * g.norm()) / total_weight_);
}

}  // namespace tf::sim
