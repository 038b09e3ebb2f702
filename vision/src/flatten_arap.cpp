// flatten.hpp: topology by edge counting and union-find; ARAP through CGAL with caching solver
// traits. CGAL stays inside this file.
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh_parameterization/ARAP_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/parameterize.h>
#include <CGAL/Eigen_solver_traits.h>

#include <Eigen/SparseLU>
#include <chrono>
#include <map>
#include <numeric>

#include "tf/sim/error.hpp"
#include "tf/vision/flatten.hpp"

namespace tf::vision {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using VertexIndex = SurfaceMesh::Vertex_index;
namespace SMP = CGAL::Surface_mesh_parameterization;

using SparseLU = Eigen::SparseLU<CGAL::Eigen_sparse_matrix<double>::EigenType, Eigen::COLAMDOrdering<int>>;

// CGAL's ARAP calls linear_solver(A, B, X, D) twice per iteration with the same constant A;
// the stock traits factorise A on each call. These factorise when A is a matrix they have not
// seen (the first call) and afterwards only solve.
class FactorOnceSolverTraits : public CGAL::Eigen_solver_traits<SparseLU> {
 public:
  using Base = CGAL::Eigen_solver_traits<SparseLU>;
  using Matrix = Base::Matrix;
  using Vector = Base::Vector;
  using NT = Base::NT;

  FactorOnceSolverTraits(int* factorisations, int* solves, bool factor_once)
      : factorisations_(factorisations), solves_(solves), factor_once_(factor_once) {}

  bool linear_solver(const Matrix& A, const Vector& B, Vector& X, NT& D) {
    D = 1;
    const auto& a = A.eigen_object();
    if (!factor_once_ || factored_ != &a || rows_ != a.rows() || nonzeros_ != a.nonZeros()) {
      solver().compute(a);
      if (solver().info() != Eigen::Success) return false;
      factored_ = &a;
      rows_ = a.rows();
      nonzeros_ = a.nonZeros();
      ++*factorisations_;
    }
    X = solver().solve(B);
    ++*solves_;
    return solver().info() == Eigen::Success;
  }

 private:
  const void* factored_ = nullptr;
  Eigen::Index rows_ = -1, nonzeros_ = -1;
  int* factorisations_;
  int* solves_;
  bool factor_once_;
};

int find(std::vector<int>& p, int i) {
  while (p[i] != i) i = p[i] = p[p[i]];
  return i;
}

}  // namespace

SurfaceTopology surface_topology(const sim::Faces& F, int nv) {
  SurfaceTopology t;
  t.faces = static_cast<int>(F.rows());
  std::map<std::pair<int, int>, int> edge_faces;
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<char> used(nv, 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      used[a] = 1;
      ++edge_faces[{std::min(a, b), std::max(a, b)}];
      parent[find(parent, a)] = find(parent, b);
    }
  t.edges = static_cast<int>(edge_faces.size());
  std::vector<int> boundary_parent(nv);
  std::iota(boundary_parent.begin(), boundary_parent.end(), 0);
  std::vector<char> on_boundary(nv, 0);
  for (const auto& [e, n] : edge_faces) {
    if (n > 2) ++t.non_manifold_edges;
    if (n == 1) {
      on_boundary[e.first] = on_boundary[e.second] = 1;
      boundary_parent[find(boundary_parent, e.first)] = find(boundary_parent, e.second);
    }
  }
  for (int v = 0; v < nv; ++v) {
    if (!used[v]) continue;
    ++t.vertices;
    if (find(parent, v) == v) ++t.components;
    if (on_boundary[v] && find(boundary_parent, v) == v) ++t.boundary_loops;
  }
  return t;
}

void require_disk(const SurfaceTopology& t, const std::string& source) {
  if (t.is_disk()) return;
  std::string what;
  if (t.faces == 0)
    what = "has no faces";
  else if (t.non_manifold_edges > 0)
    what = "has " + std::to_string(t.non_manifold_edges) + " edges shared by more than two faces: repair it (e.g. MeshLab's "
           "\"Repair non Manifold Edges\")";
  else if (t.components > 1)
    what = "is " + std::to_string(t.components) + " separate pieces: keep only the formed sheet (its largest piece)";
  else if (t.boundary_loops == 0)
    what = "is closed (no border): cut it open so that the sheet is one disk, e.g. delete the faces of the sheet's back "
           "or of the scanning table";
  else if (t.boundary_loops > 1)
    what = "has " + std::to_string(t.boundary_loops) + " borders (holes): fill the holes in the scanning tool, or cut "
           "from each hole to the outer border";
  else
    what = "has handles (Euler characteristic " + std::to_string(t.euler_characteristic()) +
           ", a disk has 1): cut them open or remove them";
  throw sim::Error(source + ": the scan is not a disk and cannot be flattened: it " + what);
}

FlattenResult flatten_arap(const sim::Vertices& V, const sim::Faces& F, const std::string& source, const FlattenOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  require_disk(surface_topology(F, static_cast<int>(V.rows())), source);
  SurfaceMesh sm;
  std::vector<VertexIndex> vi(V.rows());
  std::vector<char> used(V.rows(), 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) used[F(f, k)] = 1;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (used[i]) vi[i] = sm.add_vertex(Kernel::Point_3(V(i, 0), V(i, 1), V(i, 2)));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    if (sm.add_face(vi[F(f, 0)], vi[F(f, 1)], vi[F(f, 2)]) == SurfaceMesh::null_face())
      throw sim::Error(source + ": face " + std::to_string(f) + " breaks the surface's orientation or manifoldness: "
                       "make the scan's faces consistently oriented");
  const auto border = CGAL::Polygon_mesh_processing::longest_border(sm).first;
  auto uv = sm.add_property_map<VertexIndex, Kernel::Point_2>("v:uv").first;

  FlattenResult r;
  using Parameterizer = SMP::ARAP_parameterizer_3<SurfaceMesh, SMP::Two_vertices_parameterizer_3<SurfaceMesh>, FactorOnceSolverTraits>;
  Parameterizer arap(SMP::Two_vertices_parameterizer_3<SurfaceMesh>(), FactorOnceSolverTraits(&r.factorisations, &r.solves, o.factor_once),
                     1000.0, static_cast<unsigned>(std::max(1, o.max_iterations)), o.tolerance);
  const SMP::Error_code err = SMP::parameterize(sm, arap, border, uv);
  if (err != SMP::OK)
    throw sim::Error(source + ": the ARAP flattening failed (" + SMP::get_error_message(err) +
                     "); check the scan for degenerate (zero-area) faces");
  r.flat.setZero(V.rows(), 2);
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (used[i]) r.flat.row(i) << uv[vi[i]].x(), uv[vi[i]].y();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace tf::vision
