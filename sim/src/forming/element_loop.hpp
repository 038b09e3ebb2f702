#pragma once
// Private to sim/src: the parallel loop every per-element energy shares. Each element's
// kernel fills a fixed-size gradient and Hessian; the Hessian goes straight into its own
// slot range of the caller's triplet vector (element e owns entries [offset + e N^2, ...)), so
// threads never share a buffer and the triplet order is deterministic; energies and gradients
// are kept per element and summed in element order afterwards (the same result on any number
// of threads). One buffer per evaluation, nothing allocated per element.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <array>
#include <type_traits>
#include <vector>

#include "tf/sim/forming/energy.hpp"

namespace tf::sim::detail {

// kernel(e, Vec* grad_or_null, Mat* hess_or_null) -> energy of element e;
// vertices(e) -> std::array<int, N / 3> of the element's vertex indices.
// fixed (size: vertices, or null): skip every element whose vertices are all fixed
// (EnergyTerm::set_fixed_vertices): the triplets then cover only the elements with a free
// vertex, in element order, and the energy omits the skipped elements' constant part.
// inactive(e) (optional): true when element e's energy, gradient and Hessian are exactly zero
// at this x (the compression barrier's faces below its onset); such elements are skipped too,
// so their zero Hessian blocks are not written: which elements have triplets then depends on x
// (the term says so: EnergyTerm::hessian_elements_depend_on_x).
struct NoInactiveElements {
  bool operator()(int) const { return false; }
};
template <int N, class Vertices, class Kernel, class Inactive = NoInactiveElements>
double assemble_elements(int count, const Vertices& vertices, const Kernel& kernel, Eigen::VectorXd* grad,
                         Triplets* hess, const std::vector<bool>* fixed = nullptr, const Inactive& inactive = {}) {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  constexpr int kV = N / 3;
  constexpr bool kMayBeInactive = !std::is_same_v<Inactive, NoInactiveElements>;
  // The elements to evaluate: all, or those with a free vertex (and active).
  std::vector<int> subset;
  const bool use_subset = fixed || kMayBeInactive;
  if (use_subset) {
    subset.reserve(static_cast<size_t>(count));
    for (int e = 0; e < count; ++e) {
      bool any_free = !fixed;
      if (fixed) {
        const std::array<int, kV> v = vertices(e);
        for (int a = 0; a < kV && !any_free; ++a) any_free = !(*fixed)[v[a]];
      }
      if (any_free && !inactive(e)) subset.push_back(e);
    }
  }
  const int n = use_subset ? static_cast<int>(subset.size()) : count;
  auto element = [&](int i) { return use_subset ? subset[i] : i; };
  std::vector<double> energy(static_cast<size_t>(n));
  std::vector<Vec, Eigen::aligned_allocator<Vec>> g(grad ? static_cast<size_t>(n) : 0);
  const size_t offset = hess ? hess->size() : 0;
  if (hess) hess->resize(offset + static_cast<size_t>(n) * N * N);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 128), [&](const tbb::blocked_range<int>& r) {
    Vec ge;
    Mat He;
    for (int i = r.begin(); i != r.end(); ++i) {
      const int e = element(i);
      energy[i] = kernel(e, grad ? &ge : nullptr, hess ? &He : nullptr);
      if (grad) g[i] = ge;
      if (hess) {
        const std::array<int, kV> v = vertices(e);
        auto* out = hess->data() + offset + static_cast<size_t>(i) * N * N;
        for (int a = 0; a < kV; ++a)
          for (int b = 0; b < kV; ++b)
            for (int c = 0; c < 3; ++c)
              for (int d = 0; d < 3; ++d)
                *out++ = Eigen::Triplet<double>(3 * v[a] + c, 3 * v[b] + d, He(3 * a + c, 3 * b + d));
      }
    }
  });
  double total = 0;
  for (int i = 0; i < n; ++i) total += energy[i];
  if (grad) {
    for (int i = 0; i < n; ++i) {
      const std::array<int, kV> v = vertices(element(i));
      for (int a = 0; a < kV; ++a) grad->segment<3>(3 * v[a]) += g[i].template segment<3>(3 * a);
    }
  }
  return total;
}

}  // namespace tf::sim::detail
