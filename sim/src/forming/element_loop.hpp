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
#include <vector>

#include "tf/sim/forming/energy.hpp"

namespace tf::sim::detail {

// kernel(e, Vec* grad_or_null, Mat* hess_or_null) -> energy of element e;
// vertices(e) -> std::array<int, N / 3> of the element's vertex indices.
template <int N, class Vertices, class Kernel>
double assemble_elements(int count, const Vertices& vertices, const Kernel& kernel, Eigen::VectorXd* grad,
                         Triplets* hess) {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  constexpr int kV = N / 3;
  std::vector<double> energy(static_cast<size_t>(count));
  std::vector<Vec, Eigen::aligned_allocator<Vec>> g(grad ? static_cast<size_t>(count) : 0);
  const size_t offset = hess ? hess->size() : 0;
  if (hess) hess->resize(offset + static_cast<size_t>(count) * N * N);
  tbb::parallel_for(tbb::blocked_range<int>(0, count, 128), [&](const tbb::blocked_range<int>& r) {
    Vec ge;
    Mat He;
    for (int e = r.begin(); e != r.end(); ++e) {
      energy[e] = kernel(e, grad ? &ge : nullptr, hess ? &He : nullptr);
      if (grad) g[e] = ge;
      if (hess) {
        const std::array<int, kV> v = vertices(e);
        auto* out = hess->data() + offset + static_cast<size_t>(e) * N * N;
        for (int a = 0; a < kV; ++a)
          for (int b = 0; b < kV; ++b)
            for (int i = 0; i < 3; ++i)
              for (int j = 0; j < 3; ++j)
                *out++ = Eigen::Triplet<double>(3 * v[a] + i, 3 * v[b] + j, He(3 * a + i, 3 * b + j));
      }
    }
  });
  double total = 0;
  for (int e = 0; e < count; ++e) total += energy[e];
  if (grad) {
    for (int e = 0; e < count; ++e) {
      const std::array<int, kV> v = vertices(e);
      for (int a = 0; a < kV; ++a) grad->segment<3>(3 * v[a]) += g[e].template segment<3>(3 * a);
    }
  }
  return total;
}

}  // namespace tf::sim::detail
