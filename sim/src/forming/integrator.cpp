#include "tf/sim/forming/integrator.hpp"

#include "tf/sim/forming/combined_energy.hpp"

#include "tf/sim/forming/cpu_clock.hpp"
#include "tf/sim/forming/solver_threads.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cmath>
#include <limits>

namespace tf::sim {
namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Fill-reducing ordering for Eigen's SimplicialLDLT, computed by CHOLMOD with METIS (nested
// dissection). On the sheet's 2D mesh it leaves fewer nonzeros in L than Eigen's built-in AMD
// (10K triangles: 2.5 M against 2.9 M) and the numeric factorisation, repeated for every fresh
// Hessian, runs about 1.5x faster (docs/PERFORMANCE.md). Falls back to AMD when CHOLMOD cannot
// order (e.g. built without METIS). Like Eigen's orderings it receives the full symmetric
// pattern and returns the inverse permutation (CHOLMOD's Perm).
struct CholmodMetisOrdering {
  using PermutationType = Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>;
  template <class MatrixType>
  void operator()(const MatrixType& A, PermutationType& perm) {
    SpMat lower = A.template triangularView<Eigen::Lower>();
    cholmod_common c;
    cholmod_start(&c);
    c.print = 0;
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_METIS;
    c.postorder = 1;
    c.supernodal = CHOLMOD_SIMPLICIAL;
    cholmod_sparse view = Eigen::viewAsCholmod(lower);
    view.stype = -1;  // lower triangle of a symmetric matrix
    cholmod_factor* F = cholmod_analyze(&view, &c);
    if (F && c.status == CHOLMOD_OK) {
      perm.resize(static_cast<Eigen::Index>(A.rows()));
      const int* p = static_cast<const int*>(F->Perm);
      for (Eigen::Index i = 0; i < A.rows(); ++i) perm.indices()[i] = p[i];
    } else {
      Eigen::AMDOrdering<int>()(A, perm);
    }
    if (F) cholmod_free_factor(&F, &c);
    cholmod_finish(&c);
  }
};

}  // namespace

// Sparse Cholesky of the reduced Hessian (lower triangle). The symbolic analyses of the last two
// patterns are kept (Slot), and a matrix with either pattern reuses its analysis: contact fixes
// vertices in a re-solve, and a refused step is redone on the larger free set from before, so
// the solves alternate between two patterns (issue 9). Both keep their numeric factors: freeing
// the other one's (cholmod_change_factor to a pattern) saved 24 MiB of peak RSS at 10K and none
// at 40K, and cost 196 K page faults and about 1 s of CPU there (docs/PERFORMANCE.md).
struct BackwardEulerSolver::Factorizer {
  struct Slot {
    Eigen::SimplicialLDLT<SpMat, Eigen::Lower, CholmodMetisOrdering> ldlt;
    Eigen::CholmodSupernodalLLT<SpMat, Eigen::Lower> cholmod;
    std::vector<int> outer, inner;  // pattern of the analysed matrix
    int generation = 0;             // which analysis (0: none): gather lists made within a pattern name it
    // The analysed matrix's numbering (full coordinate -> its row, -1: not in it) and size:
    // a later, smaller free set can be assembled in it (BackwardEulerSolver::assemble_reduced).
    std::vector<int> numbering;
    int rows = 0;
    long last_used = 0;

    bool same_pattern(const SpMat& A) const {
      if (generation == 0 || static_cast<size_t>(A.outerSize() + 1) != outer.size() ||
          static_cast<size_t>(A.nonZeros()) != inner.size())
        return false;
      return std::equal(outer.begin(), outer.end(), A.outerIndexPtr()) &&
             std::equal(inner.begin(), inner.end(), A.innerIndexPtr());
    }
  };
  LinearSolverKind kind;
  int threads = 1;  // NewtonSettings::solver_threads
  Slot slots[2];
  int current = 0;  // the slot of the last factorisation (solve() uses it)
  int generations = 0;
  long uses = 0;

  bool has_generation(int g) const { return g == slots[0].generation || g == slots[1].generation; }
  // The slots with an analysis, the most recently used first.
  std::vector<const Slot*> analyses() const {
    std::vector<const Slot*> r;
    for (int k : {current, 1 - current})
      if (slots[k].generation != 0) r.push_back(&slots[k]);
    return r;
  }
  // Returns false when the matrix is not positive definite (numerically).
  // A_numbering: A's rows' coordinates (full coordinate -> row), kept with a new analysis.
  bool factorize(const SpMat& A, const std::vector<int>& A_numbering, SolverTimings& t) {
    const SolverThreadLimit limit(threads);
    int k = slots[current].same_pattern(A) ? current : slots[1 - current].same_pattern(A) ? 1 - current : -1;
    if (k < 0) {
      CpuLap symbolic_cpu;
      k = slots[0].last_used <= slots[1].last_used ? 0 : 1;  // the least recently used
      Slot& s = slots[k];
      if (kind == LinearSolverKind::kEigenLDLT) s.ldlt.analyzePattern(A);
      else {
        // A not-positive-definite matrix is expected (the diagonal-shift fallback handles it)
        // and CHOLMOD reports it as an error on stderr at any print level above 0; every
        // failure still reaches the solver through info() and is handled or reported there.
        s.cholmod.cholmod().print = 0;
        // Fill-reducing ordering: METIS's nested dissection, AMD as well, the one with less
        // fill kept (CHOLMOD's choice). CHOLMOD's default tries METIS only after AMD filled in
        // badly, which on the sheet's 2D mesh it never does: on the 10K pyramid AMD left
        // 2.89 M nonzeros in L and 0.98 GFlop per factorisation, METIS 2.52 M and 0.68 GFlop
        // (docs/PERFORMANCE.md, issue 9 third session); AMD stays when CHOLMOD has no METIS.
        s.cholmod.cholmod().nmethods = 2;
        s.cholmod.cholmod().method[0].ordering = CHOLMOD_METIS;
        s.cholmod.cholmod().method[1].ordering = CHOLMOD_AMD;
        s.cholmod.analyzePattern(A);
      }
      s.outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1);
      s.inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
      s.generation = ++generations;
      s.numbering = A_numbering;
      s.rows = static_cast<int>(A.rows());
      ++t.symbolic_analyses;
      symbolic_cpu.lap(&t.cpu_symbolic_s);
    }
    current = k;
    Slot& s = slots[k];
    s.last_used = ++uses;
    ++t.factorizations;
    if (kind == LinearSolverKind::kEigenLDLT) {
      s.ldlt.factorize(A);
      if (s.ldlt.info() != Eigen::Success) return false;
      // LDL^T succeeds on indefinite matrices too: require a positive diagonal.
      return (s.ldlt.vectorD().array() > 0).all();
    }
    s.cholmod.factorize(A);
    return s.cholmod.info() == Eigen::Success;
  }
  Eigen::VectorXd solve(const Eigen::VectorXd& b) {
    const SolverThreadLimit limit(threads);
    Slot& s = slots[current];
    return kind == LinearSolverKind::kEigenLDLT ? Eigen::VectorXd(s.ldlt.solve(b))
                                                : Eigen::VectorXd(s.cholmod.solve(b));
  }
};

// The reduced Hessian's lower triangle, assembled from the terms' triplets. The terms append
// their triplets in a fixed order that depends only on which terms there are, the sheet's
// connectivity and which elements have a free vertex (for a term whose elements depend on x, the
// compression barrier, on x too); so while the structural key (each term's name and triplet
// count, the free numbering, every 64th triplet's indices as a check, and every index of the
// terms whose elements depend on x) is unchanged, each nonzero of the compressed matrix is the sum of a known list of
// triplets. Assembly is then a parallel gather over the nonzeros (no sort, no hash over all
// indices, no shared writes; each nonzero sums its triplets in their order, the same result on
// any number of threads). The triplet buffer is kept across steps: a fresh Hessian writes
// millions of triplets, and a buffer made per step cost ~0.8 M page faults on the 10K pyramid.
//
// H's rows are either the free coordinates in their reduced order, or, while the free set has
// only shrunk since the factoriser's last symbolic analysis (NewtonSettings::
// keep_analysis_down_to), that analysis's rows: H then has exactly the analysed pattern, a
// coordinate fixed since then keeps its row and column with zeros off the diagonal and its
// mass / dt^2 on it (decoupled: right-hand side 0, solution 0), and the factorisation reuses the
// analysis. Contact fixes a few vertices per solve, so without this nearly every solve of the
// raise and the vacuum phase made a new pattern and a new analysis (issue 9).
struct BackwardEulerSolver::Assembly {
  SpMat H;
  Triplets trip;                       // the terms' triplets, capacity kept across steps
  std::vector<std::pair<std::string_view, size_t>> key_terms;  // structural key: term, triplets
  std::vector<int> red;                // free numbering the lists were made for
  int within_generation = 0;           // the analysis (Factorizer::generation) H's pattern is; 0: its own
  std::vector<std::pair<int, int>> sample;  // every 64th triplet's (row, col)
  std::vector<std::pair<int, int>> varying;  // every (row, col) of the terms whose elements depend on x
  std::vector<int> num;                // full coordinate -> row of H (-1: none)
  std::vector<int> free_rows;          // per reduced (free) coordinate: its row of H
  std::vector<double> diag_mass;       // per row of H: the mass whose / dt^2 its diagonal gets
  std::vector<int> start;              // per nonzero: its triplets are list[start[j] .. start[j + 1])
  std::vector<int> list;
  std::vector<int> diag_slot;          // per row of H
  std::vector<int> col_start;          // pattern rebuild: per column, its bucket of triplets
  std::vector<int> chunk_fill;         // pattern rebuild: per chunk of triplets and column, its next slot
  std::vector<std::pair<int, int>> bucket;  // pattern rebuild: (row, triplet index) by column
  std::vector<double> diag0;           // H's unshifted diagonal during the shift search
  bool valid = false;

  static constexpr size_t kSampleStride = 64;
  bool same_structure(const std::vector<std::pair<std::string_view, size_t>>& terms, const std::vector<int>& r,
                      const std::vector<std::pair<size_t, size_t>>& varying_ranges, const Factorizer& F) const {
    if (!valid || terms != key_terms || r != red) return false;
    if (within_generation != 0 && !F.has_generation(within_generation)) return false;
    for (size_t k = 0, i = 0; k < trip.size(); k += kSampleStride, ++i)
      if (sample[i].first != trip[k].row() || sample[i].second != trip[k].col()) return false;
    size_t i = 0;  // the counts are equal (key_terms), so the ranges have the stored lengths
    for (const auto& [begin, end] : varying_ranges)
      for (size_t k = begin; k < end; ++k, ++i)
        if (varying[i].first != trip[k].row() || varying[i].second != trip[k].col()) return false;
    return true;
  }
  // H's pattern and the gather lists for rows numbered by row_of (full coordinate -> row of H,
  // -1: dropped), `rows` rows. Without `within` the pattern is the triplets' entries plus every
  // diagonal; with it (an analysed pattern, compressed columns) H gets exactly that pattern, and
  // the result is false, H unusable, when a triplet's entry lies outside it.
  bool make_gather_lists(const std::vector<int>& row_of, int rows, const std::vector<int>* within_outer,
                         const std::vector<int>* within_inner);
};

namespace {
int find_slot(const SpMat& H, int row, int col) {
  const int* begin = H.innerIndexPtr() + H.outerIndexPtr()[col];
  const int* end = H.innerIndexPtr() + H.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  return (it != end && *it == row) ? static_cast<int>(it - H.innerIndexPtr()) : -1;
}
}  // namespace

bool BackwardEulerSolver::Assembly::make_gather_lists(const std::vector<int>& row_of, int m,
                                                      const std::vector<int>* within_outer,
                                                      const std::vector<int>* within_inner) {
  // The pattern and the gather lists straight from the triplets, without a triplet matrix:
  // the lower-triangle triplets of free coordinates are bucketed by column in triplet order
  // (a counting sort), then each column, in parallel, sorts its bucket by (row, triplet) and
  // merges equal rows into one nonzero, whose list is its triplets in triplet order (the
  // order the gather sums them in, as before). Every column also gets its diagonal entry.
  const size_t T = trip.size();
  // bucket of column c: entries [col_start[c], col_start[c + 1]). The counting sort runs on
  // chunks of the triplets in parallel: each chunk counts its entries per column, a chunk's
  // entries of a column go after those of the chunks before it, so each bucket holds its
  // triplets in triplet order as a serial pass would put them (the same lists, the same sums).
  const int chunks = static_cast<int>(std::clamp<size_t>(T / 131072, 1, 16));
  const size_t per_chunk = (T + chunks - 1) / chunks;
  const size_t stride = static_cast<size_t>(m);
  chunk_fill.assign(static_cast<size_t>(chunks) * stride, 0);
  auto count_chunk = [&](int ch) {
    int* count = chunk_fill.data() + ch * stride;
    for (size_t k = ch * per_chunk, end = std::min(T, (ch + 1) * per_chunk); k < end; ++k) {
      const int a = row_of[trip[k].row()], b = row_of[trip[k].col()];
      if (a >= 0 && b >= 0 && a >= b) ++count[b];
    }
  };
  tbb::parallel_for(0, chunks, count_chunk);
  col_start.resize(stride + 1);
  int at = 0;
  for (int c = 0; c < m; ++c) {
    col_start[c] = at;
    for (int ch = 0; ch < chunks; ++ch) {  // the counts become each chunk's next slot
      int& slot = chunk_fill[ch * stride + c];
      const int count = slot;
      slot = at;
      at += count;
    }
  }
  col_start[m] = at;
  bucket.resize(static_cast<size_t>(at));  // (row, triplet index)
  auto fill_chunk = [&](int ch) {
    int* fill = chunk_fill.data() + ch * stride;
    for (size_t k = ch * per_chunk, end = std::min(T, (ch + 1) * per_chunk); k < end; ++k) {
      const int a = row_of[trip[k].row()], b = row_of[trip[k].col()];
      if (a >= 0 && b >= 0 && a >= b) bucket[fill[b]++] = {a, static_cast<int>(k)};
    }
  };
  tbb::parallel_for(0, chunks, fill_chunk);
  list.resize(bucket.size());
  if (within_outer) {
    // The analysed pattern: each column's bucket, sorted, is merged into its rows; a row of the
    // bucket that the column does not have is an entry outside the pattern.
    const std::vector<int>& outer = *within_outer;
    const std::vector<int>& inner = *within_inner;
    const int nnz = outer[m];
    H.resize(m, m);
    H.resizeNonZeros(nnz);
    std::copy(outer.begin(), outer.end(), H.outerIndexPtr());
    std::copy(inner.begin(), inner.end(), H.innerIndexPtr());
    start.assign(static_cast<size_t>(nnz) + 1, 0);
    std::atomic<bool> outside{false};
    tbb::parallel_for(tbb::blocked_range<int>(0, m, 64), [&](const tbb::blocked_range<int>& r) {
      for (int c = r.begin(); c != r.end(); ++c) {
        auto* e = bucket.data() + col_start[c];
        auto* b1 = bucket.data() + col_start[c + 1];
        std::sort(e, b1);
        int at = col_start[c];
        for (int j = outer[c]; j < outer[c + 1]; ++j) {
          start[j] = at;
          if (e != b1 && e->first < inner[j]) break;  // a row this column does not have
          for (; e != b1 && e->first == inner[j]; ++e) list[at++] = e->second;
        }
        if (e != b1) outside.store(true, std::memory_order_relaxed);
      }
    });
    if (outside.load()) return false;
    start[nnz] = static_cast<int>(bucket.size());
  } else {
    // Per column: sort, then count its nonzeros (distinct rows, the diagonal included).
    std::vector<int> col_nnz(static_cast<size_t>(m) + 1, 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, m, 64), [&](const tbb::blocked_range<int>& r) {
      for (int c = r.begin(); c != r.end(); ++c) {
        auto* b0 = bucket.data() + col_start[c];
        auto* b1 = bucket.data() + col_start[c + 1];
        std::sort(b0, b1);
        int count = (b0 == b1 || b0->first != c) ? 1 : 0;  // the diagonal when no triplet has it
        for (auto* e = b0; e != b1; ++e)
          if (e == b0 || e->first != (e - 1)->first) ++count;
        col_nnz[c + 1] = count;
      }
    });
    for (int c = 0; c < m; ++c) col_nnz[c + 1] += col_nnz[c];
    const int nnz = col_nnz[m];
    H.resize(m, m);
    H.resizeNonZeros(nnz);
    std::copy(col_nnz.begin(), col_nnz.end(), H.outerIndexPtr());
    start.assign(static_cast<size_t>(nnz) + 1, 0);
    // Nonzero j's triplets are list[start[j] .. start[j + 1]); a column's lists are
    // contiguous and start where its bucket does.
    tbb::parallel_for(tbb::blocked_range<int>(0, m, 64), [&](const tbb::blocked_range<int>& r) {
      for (int c = r.begin(); c != r.end(); ++c) {
        const auto* b0 = bucket.data() + col_start[c];
        const auto* b1 = bucket.data() + col_start[c + 1];
        int j = col_nnz[c];
        int at = col_start[c];
        int* inner = H.innerIndexPtr();
        if (b0 == b1 || b0->first != c) {  // a diagonal without triplets: an empty list
          inner[j] = c;
          start[j++] = at;
        }
        for (const auto* e = b0; e != b1; ++e) {
          if (e == b0 || e->first != (e - 1)->first) {  // a new nonzero
            inner[j] = e->first;
            start[j++] = at;
          }
          list[at++] = e->second;
        }
      }
    });
    start[nnz] = static_cast<int>(bucket.size());
  }
  std::fill(H.valuePtr(), H.valuePtr() + H.nonZeros(), 0.0);
  diag_slot.resize(m);
  for (int i = 0; i < m; ++i) diag_slot[i] = find_slot(H, i, i);
  return true;
}

void BackwardEulerSolver::assemble_reduced(const std::vector<std::pair<std::string_view, size_t>>& term_counts,
                                           const std::vector<std::pair<size_t, size_t>>& varying_ranges,
                                           const std::vector<int>& red, int m, double inv_dt2) {
  Assembly& A = *assembly_;
  const Triplets& trip = A.trip;
  SpMat& H = A.H;
  const Factorizer& F = *factorizer_;
  CpuLap cpu;
  if (!A.same_structure(term_counts, red, varying_ranges, F)) {
    const size_t n = red.size();
    // In an analysed numbering when the free set is a subset of its rows and not much smaller
    // (the factorisation's cost is the analysed pattern's).
    bool within = false;
    std::vector<int> row_of;
    for (const Factorizer::Slot* S : F.analyses()) {
      if (S->numbering.size() != n || m < settings_.keep_analysis_down_to * S->rows) continue;
      row_of.assign(n, -1);
      bool subset = true;
      for (size_t i = 0; i < n && subset; ++i)
        if (red[i] >= 0) {
          row_of[i] = S->numbering[i];
          subset = row_of[i] >= 0;
        }
      if (subset) within = A.make_gather_lists(row_of, S->rows, &S->outer, &S->inner);
      if (within) {
        A.num = S->numbering;
        A.within_generation = S->generation;
        ++timings_.analyses_kept;
        break;
      }
    }
    if (!within) {
      A.make_gather_lists(red, m, nullptr, nullptr);
      A.num = red;
      A.within_generation = 0;
    }
    const int rows = static_cast<int>(H.rows());
    A.free_rows.resize(m);
    A.diag_mass.assign(rows, 0.0);
    double largest_mass = 0;
    for (size_t i = 0; i < n; ++i)
      if (A.num[i] >= 0) {
        A.diag_mass[A.num[i]] = mass_[i];
        largest_mass = std::max(largest_mass, mass_[i]);
        if (red[i] >= 0) A.free_rows[red[i]] = A.num[i];
      }
    // A decoupled row's diagonal only has to be positive; a massless coordinate (none in the
    // sheet) gets the largest mass.
    for (size_t i = 0; i < n; ++i)
      if (A.num[i] >= 0 && red[i] < 0 && !(A.diag_mass[A.num[i]] > 0)) A.diag_mass[A.num[i]] = largest_mass;
    A.sample.clear();
    for (size_t k = 0; k < trip.size(); k += Assembly::kSampleStride) A.sample.emplace_back(trip[k].row(), trip[k].col());
    A.varying.clear();
    for (const auto& [begin, end] : varying_ranges)
      for (size_t k = begin; k < end; ++k) A.varying.emplace_back(trip[k].row(), trip[k].col());
    A.key_terms = term_counts;
    A.red = red;
    A.valid = true;
    cpu.lap(&timings_.cpu_pattern_s);
  }
  double* val = H.valuePtr();
  const int nnz = static_cast<int>(H.nonZeros());
  tbb::parallel_for(tbb::blocked_range<int>(0, nnz, 2048), [&](const tbb::blocked_range<int>& r) {
    for (int j = r.begin(); j != r.end(); ++j) {
      double sum = 0;
      for (int k = A.start[j]; k < A.start[j + 1]; ++k) sum += trip[A.list[k]].value();
      val[j] = sum;
    }
  });
  const int rows = static_cast<int>(H.rows());
  for (int i = 0; i < rows; ++i) val[A.diag_slot[i]] += A.diag_mass[i] * inv_dt2;
}

BackwardEulerSolver::BackwardEulerSolver(Eigen::VectorXd mass_per_dof, NewtonSettings settings)
    : mass_(std::move(mass_per_dof)),
      settings_(settings),
      factorizer_(std::make_unique<Factorizer>()),
      assembly_(std::make_unique<Assembly>()) {
  factorizer_->kind = settings_.solver;
  factorizer_->threads = settings_.solver_threads;
}
BackwardEulerSolver::~BackwardEulerSolver() = default;

double BackwardEulerSolver::incremental_potential(const Eigen::VectorXd& x, const Eigen::VectorXd& x_hat,
                                                  double dt, const std::vector<const EnergyTerm*>& terms,
                                                  const std::vector<bool>& fixed) const {
  return potential_and_terms_gradient(x, x_hat, dt, terms, fixed, nullptr);
}

double BackwardEulerSolver::potential_and_terms_gradient(const Eigen::VectorXd& x, const Eigen::VectorXd& x_hat,
                                                         double dt, const std::vector<const EnergyTerm*>& terms,
                                                         const std::vector<bool>& fixed, Eigen::VectorXd* g) const {
  double kinetic = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!fixed[i / 3]) kinetic += mass_[i] * (x[i] - x_hat[i]) * (x[i] - x_hat[i]);
  double p = 0.5 * kinetic / (dt * dt);
  if (g) g->setZero();
  // A term's energy does not depend on whether its gradient is wanted (the same kernel, the
  // same sums), so P is the same either way.
  for (const EnergyTerm* t : terms) p += t->evaluate(x, g, nullptr, false);
  return p;
}

bool BackwardEulerSolver::within_factor_rows(const std::vector<int>& red) const {
  if (factor_rows_.size() != red.size()) return false;
  for (size_t i = 0; i < red.size(); ++i)
    if (red[i] >= 0 && factor_rows_[i] < 0) return false;
  return true;
}

Eigen::VectorXd BackwardEulerSolver::solve_in_factor_rows(const Eigen::VectorXd& b, const std::vector<int>& red,
                                                          int m) {
  Eigen::VectorXd b_rows = Eigen::VectorXd::Zero(factor_row_count_);
  for (size_t i = 0; i < red.size(); ++i)
    if (red[i] >= 0) b_rows[factor_rows_[i]] = b[red[i]];
  const Eigen::VectorXd d_rows = factorizer_->solve(b_rows);
  Eigen::VectorXd d(m);
  for (size_t i = 0; i < red.size(); ++i)
    if (red[i] >= 0) d[red[i]] = d_rows[factor_rows_[i]];
  return d;
}

StepResult BackwardEulerSolver::step(const Eigen::VectorXd& x_k, const Eigen::VectorXd& v_k,
                                     const Eigen::VectorXd& x_prescribed, const std::vector<bool>& fixed,
                                     double dt, const std::vector<const EnergyTerm*>& given_terms,
                                     Eigen::VectorXd* x_end) {
  StepResult r;
  CpuLap cpu;
  std::vector<std::unique_ptr<EnergyTerm>> combined;
  const std::vector<const EnergyTerm*> terms = settings_.combine_elastic_and_viscous
                                                   ? combine_elastic_and_viscous_terms(given_terms, &combined)
                                                   : given_terms;
  // Elements whose vertices are all prescribed are constants of this step: the terms skip them
  // (set for this step only; the guard clears it on every return).
  struct FixedGuard {
    const std::vector<const EnergyTerm*>& terms;
    ~FixedGuard() {
      for (const EnergyTerm* t : terms) t->set_fixed_vertices(nullptr);
    }
  } guard{terms};
  if (settings_.skip_fixed_elements)
    for (const EnergyTerm* t : terms) t->set_fixed_vertices(&fixed);
  const Eigen::Index n = x_k.size();
  // Reduced numbering of the free coordinates.
  std::vector<int> red(n, -1);
  int m = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!fixed[i / 3]) red[i] = m++;
  const Eigen::VectorXd x_hat = x_k + dt * v_k;
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = fixed[i / 3] ? x_prescribed[i] : x_hat[i];

  r.potential_start = incremental_potential(x, x_hat, dt, terms, fixed);
  cpu.lap(&timings_.cpu_setup_s);
  double P = r.potential_start;
  if (!std::isfinite(P)) {
    // Name the terms that are not finite there (a collapsed face, a NaN position): the message
    // then says which energy the state broke, not only that it broke.
    std::string broken;
    for (const EnergyTerm* t : terms)
      if (!std::isfinite(t->evaluate(x, nullptr, nullptr, false))) broken += (broken.empty() ? "" : ", ") + std::string(t->name());
    r.failure = "the incremental potential is not finite at the initial guess" +
                (broken.empty() ? std::string(" (its inertia term)") : " (" + broken + ")");
    return r;
  }
  if (m == 0) {  // nothing free: the prescribed positions are the step
    r.converged = true;
    r.potential_end = P;
    *x_end = x;
    return r;
  }
  const double inv_dt2 = 1.0 / (dt * dt);
  Eigen::VectorXd g(n), g_try(n);
  bool g_at_x = false;  // g holds the terms' gradient at x (from the last line search)
  Triplets& trip = assembly_->trip;
  SpMat& H = assembly_->H;
  std::vector<std::pair<std::string_view, size_t>> term_counts(terms.size());
  std::vector<std::pair<size_t, size_t>> varying_ranges;  // triplet ranges of terms whose elements depend on x
  bool force_fresh = false;
  double last_stale_move = std::numeric_limits<double>::infinity();
  for (int it = 0; it < settings_.max_iterations; ++it) {
    r.newton_iterations = it + 1;
    // A factorisation of an earlier iteration (or step, the same free set) is reused while
    // it keeps descending fast: such an iteration needs only the gradient, no Hessian and no
    // factorisation. It falls back to a fresh Hessian when the stale direction does not
    // descend, needs a line search, or contracts by less than half.
    // A factorisation made for another step size is still a good preconditioner-like direction
    // (the mass and viscous parts scale with 1/dt^2 and 1/dt): the same tests reject it when it
    // is not, at the cost of one solve and one potential, against a fresh Hessian's assembly and
    // factorisation (2.5K pyramid: about 1 ms against 17 ms). So it is tried at any dt: the
    // raise's approach halves dt each step with the sheet at rest, and a reuse window of a
    // factor 2 of dt (missed by round-off at exact halvings) cost a fresh Hessian every other
    // step there (2.5K: 46 -> 41 fresh Hessians, the sheet the same to 1e-3 mm).
    // Also for a free set within the factorised one (contact fixed vertices since): the
    // factorised matrix, with the now fixed rows' right-hand side zero, gives a descent direction
    // for the free ones (its inverse is positive definite), close to Newton's while the mass term
    // dominates (the vacuum's steps of ~10 us, where every step and contact re-solve had fixed
    // vertices and so took a fresh Hessian). The factorised free set itself is within its rows,
    // so that one test covers both.
    bool stale = settings_.reuse_factorization && !force_fresh && factor_valid_ &&
                 (settings_.reuse_across_fixing ? within_factor_rows(red) : factor_red_ == red);
    force_fresh = false;
    auto t0 = Clock::now();
    Eigen::VectorXd gr(m);
    Eigen::VectorXd d;
    if (stale) {
      // The terms' gradient at x: already there when the line search took its full step with
      // it (g_at_x), else one gradient pass.
      if (!g_at_x) {
        g.setZero();
        for (const EnergyTerm* t : terms) t->evaluate(x, &g, nullptr, false);
      }
      for (Eigen::Index i = 0; i < n; ++i)
        if (red[i] >= 0) gr[red[i]] = g[i] + mass_[i] * (x[i] - x_hat[i]) * inv_dt2;
      timings_.assembly_s += seconds_since(t0);
      cpu.lap(&timings_.cpu_gradient_s);
      t0 = Clock::now();
      d = solve_in_factor_rows(-gr, red, m);
      timings_.factorization_s += seconds_since(t0);
      cpu.lap(&timings_.cpu_solve_s);
      if (!(d.allFinite() && gr.dot(d) < 0)) stale = false;
      t0 = Clock::now();
    }
    if (!stale) {
    ++r.hessian_evaluations;
    ++timings_.fresh_hessians;
    g.setZero();
    trip.clear();
    varying_ranges.clear();
    for (size_t k = 0; k < terms.size(); ++k) {
      const size_t before = trip.size();
      terms[k]->evaluate(x, &g, &trip, true);
      term_counts[k] = {terms[k]->name(), trip.size() - before};
      if (terms[k]->hessian_elements_depend_on_x()) varying_ranges.emplace_back(before, trip.size());
    }
    for (Eigen::Index i = 0; i < n; ++i)
      if (red[i] >= 0) gr[red[i]] = g[i] + mass_[i] * (x[i] - x_hat[i]) * inv_dt2;
    cpu.lap(&timings_.cpu_hessian_s);
    assemble_reduced(term_counts, varying_ranges, red, m, inv_dt2);
    timings_.assembly_s += seconds_since(t0);
    // The rows of the matrix about to be factorised (solve_in_factor_rows): the free
    // coordinates, or an analysis's rows with those fixed since then decoupled.
    factor_rows_ = assembly_->num;
    factor_row_count_ = static_cast<int>(H.rows());

    // Newton direction; shift the diagonal when the factorisation fails or the direction
    // does not descend (the element projection should make this rare).
    // The shift search starts a tenth below the relative shift the last fresh Hessian needed
    // (0 when it needed none): the indefinite part (the vacuum term) changes slowly from one
    // iteration and step to the next, so the search no longer climbs from 0 every time
    // (issue 9: 40 of 95 factorisations of the 10K pyramid were that climb).
    t0 = Clock::now();
    // The scale is the free coordinates' (H's decoupled rows, if any, left out), as before.
    const std::vector<int>& diag_slot = assembly_->diag_slot;
    double* hval = H.valuePtr();
    double diag_scale = 0;
    for (int k = 0; k < m; ++k) diag_scale = std::max(diag_scale, std::abs(hval[diag_slot[assembly_->free_rows[k]]]));
    constexpr double kFirstShift = 1e-8;  // relative to the largest diagonal entry
    double rel_shift = last_relative_shift_ > kFirstShift ? 0.1 * last_relative_shift_ : 0.0;
    bool ok = false;
    factor_valid_ = false;
    // A shifted attempt changes H's diagonal in place (from its unshifted values, kept in
    // diag0, which are put back afterwards): no copy of the matrix per attempt.
    // (Decoupled rows are shifted too: their solution stays 0.)
    std::vector<double>& diag0 = assembly_->diag0;
    const int rows = static_cast<int>(H.rows());
    diag0.resize(rows);
    for (int i = 0; i < rows; ++i) diag0[i] = hval[diag_slot[i]];
    for (int attempt = 0; attempt < 12; ++attempt) {
      const double shift = rel_shift * diag_scale;
      if (shift > 0) {
        for (int i = 0; i < rows; ++i) hval[diag_slot[i]] = diag0[i] + shift;
        ++timings_.shifted_factorizations;
      }
      cpu.lap(&timings_.cpu_gather_s);
      const bool factored = factorizer_->factorize(H, assembly_->num, timings_);
      cpu.lap(&timings_.cpu_factor_s);
      if (factored) {
        d = solve_in_factor_rows(-gr, red, m);
        cpu.lap(&timings_.cpu_solve_s);
        if (d.allFinite() && gr.dot(d) < 0) {
          ok = true;
          break;
        }
      }
      rel_shift = rel_shift == 0 ? kFirstShift : rel_shift * 10;
    }
    last_relative_shift_ = ok ? rel_shift : 0.0;
    for (int i = 0; i < rows; ++i) hval[diag_slot[i]] = diag0[i];
    timings_.factorization_s += seconds_since(t0);
    cpu.lap(&timings_.cpu_gather_s);
    if (!ok) {
      r.failure = "no descent direction even with a diagonal shift";
      return r;
    }
    factor_valid_ = true;
    factor_red_ = red;
    last_stale_move = std::numeric_limits<double>::infinity();
    }
    const double max_move = d.cwiseAbs().maxCoeff();
    // Backtracking line search on P (Armijo).
    t0 = Clock::now();
    const double slope = gr.dot(d);
    double alpha = 1;
    Eigen::VectorXd x_try = x;
    double P_try = P;
    bool found = false;
    // When a full step would be followed by an iteration on this factorisation (not converged
    // by it, not forced to a fresh Hessian by a slow contraction), the full step's potential
    // is evaluated with the terms' gradient, which that iteration then needs at the same x:
    // one pass over the elements instead of two, the same numbers.
    const bool next_may_reuse = settings_.reuse_factorization && factor_valid_ &&
                                !(stale && max_move > 0.5 * last_stale_move) &&
                                !(max_move < settings_.tolerance_m);
    for (int k = 0; k <= settings_.max_line_search_halvings; ++k) {
      for (Eigen::Index i = 0; i < n; ++i)
        if (red[i] >= 0) x_try[i] = x[i] + alpha * d[red[i]];
      P_try = potential_and_terms_gradient(x_try, x_hat, dt, terms, fixed, k == 0 && next_may_reuse ? &g_try : nullptr);
      if (std::isfinite(P_try) && P_try <= P + 1e-4 * alpha * slope) {
        found = true;
        break;
      }
      alpha *= 0.5;
    }
    timings_.line_search_s += seconds_since(t0);
    g_at_x = found && alpha == 1 && next_may_reuse;  // g_try: the terms' gradient at x_try
    cpu.lap(&timings_.cpu_line_search_s);
    if (stale && (!found || alpha < 1 || max_move > 0.5 * last_stale_move)) force_fresh = true;
    if (stale) last_stale_move = max_move;
    if (stale && !found) continue;  // retry this iteration with a fresh Hessian
    if (!found) {
      // At round-off level a step that cannot decrease P has converged.
      if (max_move < 10 * settings_.tolerance_m) {
        r.converged = true;
        r.potential_end = P;
        *x_end = x;
        return r;
      }
      r.failure = "the line search found no decrease of the incremental potential";
      return r;
    }
    x = x_try;
    P = P_try;
    if (g_at_x) g.swap(g_try);
    if (alpha * max_move < settings_.tolerance_m) {
      r.converged = true;
      r.potential_end = P;
      *x_end = x;
      return r;
    }
  }
  r.failure = "Newton did not converge in " + std::to_string(settings_.max_iterations) + " iterations";
  return r;
}

void StepSizeController::accepted() { dt = std::min(dt_max, dt * growth); }

bool StepSizeController::rejected() {
  if (dt * 0.5 < dt_min) return false;
  dt *= 0.5;
  return true;
}

}  // namespace tf::sim
