// trim_line.hpp: marching triangles over the formed sheet's height, chained into loops.
#include "tf/sim/print/trim_line.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <map>
#include <utility>

#include "tf/sim/error.hpp"

namespace tf::sim {

namespace {

struct Crossing {
  Eigen::Vector2d flat;
  Eigen::Vector3d formed;
  int next = -1;  // the crossing the loop goes to from here (raised sheet on the left)
  int prev = -1;
};

double signed_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d &u = p[i], &v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * a;
}

bool inside(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d &a = poly[i], &b = poly[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

}  // namespace

TrimLine trim_line(const SheetCorrespondence& sheet, double plate_z_m, double height_m) {
  if (sheet.F.rows() == 0 || sheet.flat_mm.rows() != sheet.formed_m.rows())
    throw Error("trim line: the sheet has no triangles or its flat and formed vertices do not correspond");
  if (!(height_m > 0) || !std::isfinite(height_m)) throw Error("trim line: the height above the plate must be > 0");
  TrimLine out;
  out.level_z_m = plate_z_m + height_m;
  // Above the level: > 0. A vertex exactly on it counts as above, so no crossing is degenerate.
  const Eigen::Index nv = sheet.formed_m.rows();
  std::vector<char> above(nv);
  for (Eigen::Index i = 0; i < nv; ++i) above[i] = sheet.formed_m(i, 2) >= out.level_z_m;

  std::vector<Crossing> pts;
  std::map<std::pair<int, int>, int> on_edge;  // (lo, hi) vertex ids -> crossing
  auto crossing = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = on_edge.find(key);
    if (it != on_edge.end()) return it->second;
    const double za = sheet.formed_m(a, 2) - out.level_z_m, zb = sheet.formed_m(b, 2) - out.level_z_m;
    const double t = za / (za - zb);
    Crossing c;
    c.flat = (1 - t) * sheet.flat_mm.row(a).transpose() + t * sheet.flat_mm.row(b).transpose();
    c.formed = (1 - t) * sheet.formed_m.row(a).transpose() + t * sheet.formed_m.row(b).transpose();
    pts.push_back(c);
    on_edge.emplace(key, static_cast<int>(pts.size()) - 1);
    return static_cast<int>(pts.size()) - 1;
  };
  for (Eigen::Index f = 0; f < sheet.F.rows(); ++f) {
    int v[3] = {sheet.F(f, 0), sheet.F(f, 1), sheet.F(f, 2)};
    const Eigen::Vector2d a = sheet.flat_mm.row(v[0]), b = sheet.flat_mm.row(v[1]), c = sheet.flat_mm.row(v[2]);
    if ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x() < 0) std::swap(v[1], v[2]);  // CCW on the flat sheet
    const int n_above = above[v[0]] + above[v[1]] + above[v[2]];
    if (n_above == 0 || n_above == 3) continue;
    // The lone vertex k (the one on its own side); the segment crosses edges (k, k+1), (k+2, k).
    int k = 0;
    for (int i = 0; i < 3; ++i)
      if ((above[v[i]] != 0) == (n_above == 1)) k = i;
    const int p = v[k], q = v[(k + 1) % 3], r = v[(k + 2) % 3];
    const int e1 = crossing(p, q), e2 = crossing(r, p);
    // Walking from the (p, q) crossing to the (r, p) crossing, p lies on the left (CCW). Keep
    // the raised sheet on the left: that direction when p is the one above, reversed otherwise.
    int from = e1, to = e2;
    if (!above[p]) std::swap(from, to);
    pts[from].next = to;
    pts[to].prev = from;
  }

  // Chain the crossings into loops.
  std::vector<char> used(pts.size(), 0);
  std::vector<TrimLoop> ccw, cw;
  for (size_t s = 0; s < pts.size(); ++s) {
    if (used[s]) continue;
    // Walk back to the start of an open piece, if it is one.
    int start = static_cast<int>(s);
    for (size_t steps = 0; steps < pts.size() && pts[start].prev >= 0 && pts[start].prev != static_cast<int>(s); ++steps)
      start = pts[start].prev;
    TrimLoop loop;
    int i = start;
    bool closed = false;
    while (i >= 0 && !used[i]) {
      used[i] = 1;
      loop.flat_mm.push_back(pts[i].flat);
      loop.formed_m.push_back(pts[i].formed);
      i = pts[i].next;
      if (i == start) closed = true;
    }
    if (!closed || loop.flat_mm.size() < 3) {
      ++out.dropped_pieces;
      continue;
    }
    (signed_area(loop.flat_mm) > 0 ? ccw : cw).push_back(std::move(loop));
  }
  for (TrimLoop& l : cw) {
    bool in_part = false;
    for (const TrimLoop& o : ccw) in_part = in_part || inside(o.flat_mm, l.flat_mm.front());
    if (!in_part) {
      ++out.dropped_pieces;
      continue;
    }
    l.hole = true;
    ccw.push_back(std::move(l));
  }
  out.loops = std::move(ccw);
  for (const TrimLoop& l : out.loops)
    for (size_t i = 0; i < l.flat_mm.size(); ++i) {
      const size_t j = (i + 1) % l.flat_mm.size();
      out.flat_length_mm += (l.flat_mm[j] - l.flat_mm[i]).norm();
      out.formed_length_mm += (l.formed_m[j] - l.formed_m[i]).norm() * 1e3;
    }
  return out;
}

void write_trim_svg(const TrimLine& line, double w, double l, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw Error(path + ": cannot open for writing (does the folder exist, is it writable?)");
  f.precision(4);
  f << std::fixed;
  f << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Trim line of the formed part on the flat sheet seen from above after transfer (not mirrored), "
       "millimetres, origin at the sheet's top-left corner (away from the operator, left), y down. "
       "Level: " << line.level_z_m * 1e3 << " mm in the model's z. -->\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "mm\" height=\"" << l << "mm\" viewBox=\"0 0 "
    << w << " " << l << "\">\n"
    << "  <g id=\"sheet\"><rect x=\"0\" y=\"0\" width=\"" << w << "\" height=\"" << l
    << "\" fill=\"none\" stroke=\"#999999\" stroke-width=\"0.2\"/></g>\n"
    << "  <g id=\"trim\" fill=\"none\" stroke=\"#000000\" stroke-width=\"0.2\">\n";
  for (const TrimLoop& loop : line.loops) {
    f << "    <path d=\"";
    for (size_t i = 0; i < loop.flat_mm.size(); ++i)
      f << (i == 0 ? "M" : " L") << loop.flat_mm[i].x() + 0.5 * w << " " << 0.5 * l - loop.flat_mm[i].y();
    f << " Z\"/>\n";
  }
  f << "  </g>\n</svg>\n";
  if (!f) throw Error(path + ": writing the SVG failed (disk full?)");
}

}  // namespace tf::sim
