#include "tf/host/calibration/calibrate.hpp"

#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string_view>
#include <thread>

#include "calibration_outputs.hpp"
#include "tf/host/terminal_progress.hpp"
#include "tf/sim/calibration/measured_error.hpp"
#include "tf/sim/calibration/settled_error_bound.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mesh/mesh_io.hpp"

namespace tf::host::calibration {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

CalibrationInputs load_inputs(const CalibrateOptions& o) {
  CalibrationInputs in;
  if (o.grid < 1) throw sim::Error("--grid must be at least 1 (points per parameter)");
  if (o.search_triangles < 50 || o.triangles < 50) throw sim::Error("--search-triangles and --triangles must be at least 50");
  in.base = o.params_path.empty() ? sim::Params{} : sim::load_params(o.params_path);
  if (o.ranges_path.empty()) {
    in.space = SearchSpace::paper(o.grid);
  } else {
    std::ifstream f(o.ranges_path);
    if (!f) throw sim::Error(o.ranges_path + ": cannot read the ranges (--ranges)");
    std::stringstream ss;
    ss << f.rdbuf();
    in.space = SearchSpace::from_json(ss.str(), o.ranges_path, o.grid);
  }
  in.measured = sim::load_measured(o.measured_path);
  in.mold = sim::load_model(o.mold_path);
  return in;
}

nlohmann::json fingerprint(const CalibrateOptions& o, const CalibrationInputs& in) {
  nlohmann::json ranges = nlohmann::json::object();
  for (const auto& r : in.space.ranges) ranges[r.name] = {r.lo, r.hi};
  return {{"mold", fs::path(o.mold_path).filename().string() + " " + file_digest(o.mold_path)},
          {"measured", fs::path(o.measured_path).filename().string() + " " + file_digest(o.measured_path)},
          {"fixed_parameters", nlohmann::json::parse(sim::params_to_json_text(in.base))},
          {"ranges", ranges},
          {"grid", o.grid},
          {"search_triangles", o.search_triangles},
          {"triangles", o.triangles},
          {"refine_evaluations", o.refine_evaluations},
          {"local_starts", o.local_starts},
          {"final_candidates", o.final_candidates},
          {"max_translation_mm", o.max_translation_mm}};
}

namespace {

std::vector<double> values_of(const SearchSpace& space, const sim::Params& p) {
  std::vector<double> v;
  for (const auto& r : space.ranges) v.push_back(p.*(sim::find_param(r.name)->member));
  return v;
}

std::string key_of(const CalibrationInputs& in, const EvaluationRequest& q) {
  Evaluation e;
  e.stage = q.stage;
  e.triangles = q.triangles;
  e.values = values_of(in.space, in.space.to_params(in.base, q.u));
  return e.key();
}

// stop_above: when set, the simulation is abandoned as soon as the lower bound of its final
// error (SettledErrorBound) exceeds *stop_above, read as it changes.
Evaluation run_one(const CalibrationInputs& in, const EvaluationRequest& q, int tbb_threads, double max_translation_mm,
                   const std::atomic<double>* stop_above) {
  Evaluation e;
  e.stage = q.stage;
  e.index = q.index;
  e.triangles = q.triangles;
  const sim::Params p = in.space.to_params(in.base, q.u);
  e.values = values_of(in.space, p);
  const auto t0 = Clock::now();
  try {
    sim::SimulationOptions so;
    so.target_triangles = q.triangles;
    // Eigen's SimplicialLDLT: single-threaded, so jobs x TBB threads is the whole load, and the
    // same result in every job and rank. (CHOLMOD now runs on one thread too, solver_threads;
    // it is not switched to here because every recorded state and test was made with this one.)
    so.use_cholmod = false;
    sim::SettledErrorBound bound(in.measured, max_translation_mm);
    double bound_mm = 0;
    int last_free = -1;
    bool in_vacuum = false, abandoned = false;
    if (stop_above) {
      so.step_observer = [&](const sim::FormingStep& s) {
        // The bound changes only when vertices settle: they glue, or the clamped ones once the
        // mold stops rising (the vacuum phase).
        const bool vacuum = std::string_view(s.phase) == "vacuum";
        const bool vacuum_starts = vacuum && !in_vacuum;
        if (s.free_vertices == last_free && !vacuum_starts) return false;
        last_free = s.free_vertices;
        in_vacuum = vacuum;
        const double b = bound.lower_bound_mm(s);
        if (b > bound_mm) bound_mm = b;
        abandoned = bound_mm > stop_above->load();
        return abandoned;
      };
    }
    sim::FormingResult r;
    tbb::task_arena arena(std::max(1, tbb_threads));
    arena.execute([&] { r = sim::simulate_forming(in.mold, p, so); });
    const sim::MeasuredError me = sim::measured_error(r, in.measured, {max_translation_mm});
    e.error_mm = me.mean_mm;
    e.unregistered_mm = me.unregistered_mean_mm;
    e.translation_mm = me.translation_mm;
    e.completed = r.completed;
    e.termination = r.termination;
    if (q.keep_points) e.point_error_mm = me.point_error_mm;
    if (abandoned && !r.completed) {
      // Abandoned: it cannot be among the points the stage keeps (see Runner::StopRule).
      std::ostringstream t;
      t.precision(4);
      t << "stopped early: its error is at least " << bound_mm << " mm, above " << stop_above->load()
        << " mm, which it had to beat (" << r.termination << ")";
      e.termination = t.str();
      // error_mm holds the lower bound: what the final stage needs of an abandoned point.
      e.error_mm = bound_mm;
      e.unregistered_mm = INFINITY;
      e.point_error_mm.clear();
    }
  } catch (const std::exception& err) {
    // A parameter set the simulation cannot run is a bad point of the search, not a failed search.
    e.error_mm = e.unregistered_mm = INFINITY;
    e.completed = false;
    e.termination = std::string("failed: ") + err.what();
  }
  e.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return e;
}

std::string minutes(double s) {
  char b[32];
  if (s < 90) std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 5400) std::snprintf(b, sizeof b, "%.1f min", s / 60);
  else std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

bool stopped_early(const Evaluation& e) { return !e.completed && e.termination.rfind("stopped early", 0) == 0; }

// Early stop: a simulation is abandoned once its error cannot fall below the `kth` best
// completed error of the batch known here (0: no such rule) or below `above`. Sound for the
// stage's use when the stage keeps only the k best (they are never abandoned: an abandoned
// point's error exceeds the k-th best known at that moment, which is at least the final k-th
// best), or only points below `above`. Each rank knows a subset of the results, so its
// threshold is at least the global one: abandoning stays sound, only a little less frequent.
struct StopRule {
  int kth = 0;
  double above = INFINITY;
  bool active() const { return kth > 0 || std::isfinite(above); }
};

// The runner shared by the stages: evaluates a batch of requests, skipping those the state
// holds, each rank its share on its own pool of jobs, rank 0 recording every result as it
// arrives; every rank returns the whole batch's results in request order.
class Runner {
 public:
  Runner(const CalibrateOptions& o, const CalibrationInputs& in, const Ranks& ranks, CalibrationState* state)
      : o_(o), in_(in), ranks_(ranks), state_(state) {
    const int cores = std::max(1u, std::thread::hardware_concurrency());
    const int share = std::max(1, cores / std::max(1, ranks.local_size()));
    jobs_ = o.jobs > 0 ? o.jobs : share;
    tbb_threads_ = std::max(1, share / jobs_);
  }
  int jobs() const { return jobs_; }
  int tbb_threads() const { return tbb_threads_; }
  int run_here = 0, reused = 0;

  // redo_stopped_early: simulate again (to the end) the requests the state holds only as
  // early-stopped records.
  std::vector<Evaluation> run(const std::vector<EvaluationRequest>& reqs, const std::string& label,
                              StopRule rule = StopRule(), bool redo_stopped_early = false) {
    std::vector<Evaluation> out(reqs.size());
    if (!o_.early_stop) rule = {};
    std::atomic<double> threshold{rule.above};
    std::vector<double> known;  // completed errors of this batch known here, under mu below
    auto learn = [&](const Evaluation& e) {
      if (!rule.active() || !e.completed || !std::isfinite(e.error_mm)) return;
      known.insert(std::upper_bound(known.begin(), known.end(), e.error_mm), e.error_mm);
      if (rule.kth > 0 && static_cast<int>(known.size()) >= rule.kth)
        threshold.store(std::min(rule.above, known[rule.kth - 1]));
    };
    // Rank 0 decides what is pending and tells the others.
    nlohmann::json pending = nlohmann::json::array();
    if (ranks_.root()) {
      for (size_t i = 0; i < reqs.size(); ++i) {
        auto e = state_->find(key_of(in_, reqs[i]));
        if (e && redo_stopped_early && stopped_early(*e)) e.reset();
        if (e) {
          out[i] = *e;
          learn(*e);
          ++reused;
        } else {
          pending.push_back(i);
        }
      }
    }
    pending = nlohmann::json::parse(ranks_.broadcast(pending.dump()));
    std::vector<size_t> mine;
    for (size_t k = 0; k < pending.size(); ++k)
      if (static_cast<int>(k % ranks_.size()) == ranks_.rank()) mine.push_back(pending[k].get<size_t>());

    std::mutex mu;
    std::condition_variable cv;
    std::deque<std::pair<size_t, Evaluation>> done;
    std::atomic<size_t> next{0};
    std::vector<std::thread> pool;
    const int nthreads = std::min<int>(jobs_, static_cast<int>(mine.size()));
    for (int t = 0; t < nthreads; ++t)
      pool.emplace_back([&] {
        for (size_t k; (k = next.fetch_add(1)) < mine.size();) {
          Evaluation e = run_one(in_, reqs[mine[k]], tbb_threads_, o_.max_translation_mm,
                                 rule.active() ? &threshold : nullptr);
          std::lock_guard<std::mutex> lock(mu);
          learn(e);
          done.emplace_back(mine[k], std::move(e));
          cv.notify_one();
        }
      });

    const size_t total = reqs.size();
    size_t finished_here = 0, received = 0;
    const size_t expected = pending.size();
    const auto t0 = Clock::now();
    std::unique_ptr<TerminalProgress> bar;
    if (ranks_.root()) bar = std::make_unique<TerminalProgress>();
    auto take = [&](size_t i, const Evaluation& e) {
      out[i] = e;
      ++received;
      state_->record(e);
      if (e.completed && (!std::isfinite(best_) || e.error_mm < best_)) best_ = e.error_mm;
      const double el = std::chrono::duration<double>(Clock::now() - t0).count();
      const double left = el / received * (expected - received);
      std::ostringstream d;
      d.precision(3);
      d << (total - expected + received) << "/" << total;
      if (total > expected) d << " (" << total - expected << " from the state)";
      d << ", best " << best_ << " mm, " << el / received * std::max(1, jobs_ * ranks_.size()) << " s/sim, about "
        << minutes(left) << " left";
      (*bar)(label, static_cast<double>(total - expected + received) / std::max<size_t>(1, total), d.str());
    };
    while (!(ranks_.root() ? received == expected : finished_here == mine.size())) {
      std::deque<std::pair<size_t, Evaluation>> batch;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait_for(lock, std::chrono::milliseconds(ranks_.size() > 1 ? 20 : 500), [&] { return !done.empty(); });
        batch.swap(done);
      }
      for (auto& [i, e] : batch) {
        ++finished_here;
        ++run_here;
        if (ranks_.root()) take(i, e);
        else ranks_.send_to_root(nlohmann::json{{"i", i}, {"e", e.to_json()}}.dump());
      }
      if (ranks_.root()) {
        std::string msg;
        while (ranks_.poll_from_any(msg)) {
          const auto j = nlohmann::json::parse(msg);
          const Evaluation e = Evaluation::from_json(j.at("e"));
          {
            std::lock_guard<std::mutex> lock(mu);
            learn(e);
          }
          take(j.at("i").get<size_t>(), e);
        }
      }
    }
    for (auto& t : pool) t.join();
    if (bar) bar->finish();
    // Everyone gets the whole batch (the local search continues identically on every rank).
    nlohmann::json all = nlohmann::json::array();
    if (ranks_.root())
      for (const auto& e : out) all.push_back(e.to_json());
    all = nlohmann::json::parse(ranks_.broadcast(all.dump()));
    for (size_t i = 0; i < reqs.size(); ++i) out[i] = Evaluation::from_json(all.at(i));
    return out;
  }

 private:
  const CalibrateOptions& o_;
  const CalibrationInputs& in_;
  const Ranks& ranks_;
  CalibrationState* state_;
  int jobs_ = 1, tbb_threads_ = 1;
  double best_ = INFINITY;
};

bool better(const Evaluation& a, const Evaluation& b) {
  // Only completed simulations compete; ties go to the earlier (lower index) point.
  if (a.completed != b.completed) return a.completed;
  return a.error_mm < b.error_mm;
}

// The index of the best evaluation of a non-empty batch (the first of equals).
size_t best_index(const std::vector<Evaluation>& v) {
  size_t b = 0;
  for (size_t i = 1; i < v.size(); ++i)
    if (better(v[i], v[b])) b = i;
  return b;
}

}  // namespace

CalibrateResult calibrate(const CalibrateOptions& o, const CalibrationInputs& in, const Ranks& ranks) {
  const auto t0 = Clock::now();
  std::unique_ptr<CalibrationState> state;
  if (ranks.root()) state = std::make_unique<CalibrationState>(o.state_dir, fingerprint(o, in));
  Runner runner(o, in, ranks, state.get());
  if (ranks.root()) {
    std::fprintf(stderr, "calibrate: %s; sheet %d triangles for the search, %d for the final evaluation; %d job(s) x %d "
                 "thread(s)%s; state %s (%d simulations recorded)\n",
                 in.space.describe().c_str(), o.search_triangles, o.triangles, runner.jobs(), runner.tbb_threads(),
                 ranks.size() > 1 ? (" on each of " + std::to_string(ranks.size()) + " MPI ranks").c_str() : "",
                 o.state_dir.c_str(), state->loaded());
  }
  const int d = in.space.dimensions();
  CalibrateResult res;

  // 1. Does the measurement belong to the mold? One simulation in the middle of the ranges,
  //    its per-point errors judged before the grid spends its time.
  {
    const EvaluationRequest q{"check", -1, std::vector<double>(d, 0.5), o.search_triangles, true};
    const Evaluation c = runner.run({q}, "calibrate: check")[0];
    if (!std::isfinite(c.error_mm))
      throw sim::Error(o.mold_path + ": the simulation in the middle of the ranges failed (" + c.termination + ")");
    sim::MeasuredError me;
    me.point_error_mm = c.point_error_mm;
    for (size_t i = 0; i < c.point_error_mm.size() && i < in.measured.points.size(); ++i)
      me.outside_sheet += !std::isfinite(c.point_error_mm[i]) && in.measured.points[i].confidence > 0;
    sim::check_measurement_fits(in.measured, me, fs::path(o.mold_path).filename().string());
  }

  // 2. The grid.
  std::vector<EvaluationRequest> grid;
  for (int i = 0; i < in.space.grid_points(); ++i)
    grid.push_back({"grid", i, in.space.grid_u(i), o.search_triangles, false});
  // Without a local search (--refine-evaluations 0) only the grid's best is a start.
  const int starts = o.refine_evaluations > 0 ? std::max(1, o.local_starts) : 1;
  // The grid keeps its best `starts` points for the local searches and its best
  // --final-candidates for the final stage: a point that cannot be among them may be abandoned.
  std::vector<Evaluation> g =
      runner.run(grid, "calibrate: grid", {std::max(starts, std::max(1, o.final_candidates)), INFINITY});
  const size_t bi = best_index(g);
  res.grid_best = g[bi];
  if (!std::isfinite(res.grid_best.error_mm)) throw sim::Error("calibrate: every simulation of the grid failed: " + g[0].termination);

  // 3. Local searches from the best --local-starts distinct grid points: bounded compass
  //    searches in the normalised coordinates (every axis ±h, the best move taken, h halved when
  //    none improves), each with its own budget, their trial points evaluated together in one
  //    batch; axes with a fixed range are skipped. Several starts, because the error over the
  //    ranges has more than one basin: on the tests' pyramid a corner basin (Y and c_yield at the
  //    top of their ranges, 0.170 mm) lies beside the truth's (0.163 mm), with 0.37 mm between
  //    them, and a single search from the best grid point stays in whichever basin that point is in
  //    (docs/calibration.md, "Validation").
  std::vector<size_t> order(g.size());
  for (size_t i = 0; i < g.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return better(g[x], g[y]); });
  struct Search {
    std::vector<double> u;
    Evaluation fu;
    double h = 0;
    int evals = 0;
    bool done = false;
  };
  std::vector<Search> searches;
  const double h0 = in.space.grid > 1 ? 0.5 / (in.space.grid - 1) : 0.25;
  for (size_t i : order) {
    if (static_cast<int>(searches.size()) >= starts) break;
    if (!g[i].completed && !searches.empty()) break;
    searches.push_back({grid[i].u, g[i], h0, 0, o.refine_evaluations <= 0});
  }
  // Points already evaluated by a search (the compass revisits them; two searches may meet).
  std::vector<std::pair<std::vector<double>, Evaluation>> seen;
  for (const Search& sr : searches) seen.emplace_back(sr.u, sr.fu);
  auto find_seen = [&](const std::vector<double>& v) -> const Evaluation* {
    for (const auto& [w, e] : seen)
      if (w == v) return &e;
    return nullptr;
  };
  int counter = 0;
  for (;;) {
    // Every active search's trial points, the new ones requested once.
    std::vector<std::vector<std::vector<double>>> trials(searches.size());
    std::vector<EvaluationRequest> batch;
    for (size_t k = 0; k < searches.size(); ++k) {
      Search& sr = searches[k];
      if (sr.done || sr.evals >= o.refine_evaluations || sr.h < h0 / 16) {
        sr.done = true;
        continue;
      }
      for (int a = 0; a < d; ++a) {
        if (in.space.ranges[a].lo == in.space.ranges[a].hi) continue;
        for (int s : {-1, 1}) {
          std::vector<double> v = sr.u;
          v[a] = std::clamp(v[a] + s * sr.h, 0.0, 1.0);
          if (v[a] != sr.u[a]) trials[k].push_back(v);
        }
      }
      const int room = o.refine_evaluations - sr.evals;
      if (static_cast<int>(trials[k].size()) > room) trials[k].resize(room);
      if (trials[k].empty()) {
        sr.done = true;
        continue;
      }
      sr.evals += static_cast<int>(trials[k].size());
      for (const auto& v : trials[k]) {
        const bool queued = std::any_of(batch.begin(), batch.end(), [&](const EvaluationRequest& q) { return q.u == v; });
        if (!find_seen(v) && !queued) batch.push_back({"refine", counter++, v, o.search_triangles, false});
      }
    }
    if (std::none_of(searches.begin(), searches.end(), [](const Search& sr) { return !sr.done; })) break;
    if (!batch.empty()) {
      // A trial point matters only if it improves on its search's current point, so one that
      // cannot beat the worst of the active searches' points may be abandoned (never an
      // improvement then, nor later, when those points are only better).
      double worst = -INFINITY;
      for (const Search& sr : searches)
        if (!sr.done) worst = std::max(worst, sr.fu.completed ? sr.fu.error_mm : INFINITY);
      const std::vector<Evaluation> t = runner.run(batch, "calibrate: local search", {0, worst});
      for (size_t i = 0; i < batch.size(); ++i) seen.emplace_back(batch[i].u, t[i]);
    }
    for (size_t k = 0; k < searches.size(); ++k) {
      Search& sr = searches[k];
      if (trials[k].empty()) continue;
      size_t tb = 0;
      for (size_t i = 1; i < trials[k].size(); ++i)
        if (better(*find_seen(trials[k][i]), *find_seen(trials[k][tb]))) tb = i;
      const Evaluation& best = *find_seen(trials[k][tb]);
      if (better(best, sr.fu)) {
        sr.u = trials[k][tb];
        sr.fu = best;
      } else {
        sr.h /= 2;
      }
    }
  }
  size_t sb = 0;
  for (size_t k = 1; k < searches.size(); ++k)
    if (better(searches[k].fu, searches[sb].fu)) sb = k;
  const std::vector<double> u = searches[sb].u;
  res.refined_best = searches[sb].fu;
  for (const Search& sr : searches) res.local_search_bests.push_back(sr.fu);

  // 4. The final refinement at full resolution: the grid's best, the local searches' bests (the
  //    best first) and the next best distinct grid points, up to --final-candidates but never
  //    fewer than the grid's best and every local search's best, because the coarse sheet ranks
  //    near-equal points differently from the full one (docs/PERFORMANCE.md); the best at full
  //    resolution is the result.
  std::vector<EvaluationRequest> fin{{"final", 0, grid[bi].u, o.triangles, true}};
  auto add_final = [&](const std::vector<double>& cu) {
    const bool dup = std::any_of(fin.begin(), fin.end(), [&](const EvaluationRequest& q) { return q.u == cu; });
    if (!dup) fin.push_back({"final", static_cast<int>(fin.size()), cu, o.triangles, true});
  };
  add_final(u);
  {
    std::vector<size_t> by_error(searches.size());
    for (size_t k = 0; k < searches.size(); ++k) by_error[k] = k;
    std::stable_sort(by_error.begin(), by_error.end(), [&](size_t x, size_t y) { return better(searches[x].fu, searches[y].fu); });
    for (size_t k : by_error)
      if (searches[k].fu.completed) add_final(searches[k].u);
  }
  for (size_t i : order) {
    if (static_cast<int>(fin.size()) >= std::max(o.final_candidates, 1)) break;
    if (g[i].completed) add_final(grid[i].u);
  }
  // Discrepancy probes: the points above are the coarse sheet's best, which favours points whose
  // coarse error came out low, i.e. a small D; four points a quarter, half and three quarters
  // down the grid's ranking and its last measure D where the coarse sheet has not chosen (step
  // 5). The last matters: a point the coarse sheet ranks worst may be so because its own D is
  // the largest (a 300-triangle search once ranked the full sheet's best last, D 0.18 mm against
  // 0.01-0.06 mm at the quarter and half probes, and the rule stopped with the best unchecked).
  const size_t candidates_first = fin.size();
  if (o.search_triangles != o.triangles && o.final_max > static_cast<int>(fin.size())) {
    // Ranked by the coarse error, or for a point the early stop abandoned by its lower bound;
    // such a probe is first simulated to the end at the search resolution, for its D.
    std::vector<size_t> ranked;
    for (size_t i = 0; i < g.size(); ++i)
      if ((g[i].completed || stopped_early(g[i])) && std::isfinite(g[i].error_mm)) ranked.push_back(i);
    std::stable_sort(ranked.begin(), ranked.end(), [&](size_t x, size_t y) { return g[x].error_mm < g[y].error_mm; });
    if (ranked.size() > 2 * fin.size()) {
      std::vector<EvaluationRequest> redo;
      std::vector<size_t> probes;
      for (size_t r : {ranked.size() / 4, ranked.size() / 2, 3 * ranked.size() / 4, ranked.size() - 1}) {
        if (std::find(probes.begin(), probes.end(), ranked[r]) != probes.end()) continue;
        probes.push_back(ranked[r]);
        if (!g[ranked[r]].completed) redo.push_back(grid[ranked[r]]);
      }
      if (!redo.empty()) {
        const std::vector<Evaluation> rg = runner.run(redo, "calibrate: probes the early stop left", {}, true);
        for (size_t k = 0; k < redo.size(); ++k) g[static_cast<size_t>(redo[k].index)] = rg[k];
      }
      for (size_t i : probes) add_final(grid[i].u);
    }
  }
  std::vector<Evaluation> f = runner.run(fin, "calibrate: final evaluation");
  res.grid_best_full = f[0];
  res.refined_best_full = u != grid[bi].u ? f[1] : f[0];
  res.discrepancy_probes = static_cast<int>(fin.size() - candidates_first);

  // 5. More candidates at full resolution until no search point can be more than
  //    --same-tolerance-mm better at full resolution than the best found. The coarse sheet's
  //    error differs from the full one's by a discretisation term D = coarse - full that varies
  //    from point to point (on a 600-triangle sheet as much as the errors vary over the grid:
  //    docs/PERFORMANCE.md); it is measured on every point re-simulated so far (the probes
  //    included), and a search point
  //    j is re-simulated while coarse_j - (max D + 2 sd D) < best full - tolerance. A point
  //    abandoned by the early stop enters with the lower bound of its coarse error.
  struct Pool {
    std::vector<double> u;
    double coarse = INFINITY;
    bool exact = false;  // a completed coarse error (not an early stop's lower bound)
    std::string stage;
    int index = -1;
  };
  std::vector<Pool> pool;
  auto add_pool = [&](const std::vector<double>& pu, const Evaluation& e) {
    if (!(e.completed || stopped_early(e)) || !std::isfinite(e.error_mm)) return;
    for (const Pool& q : pool)
      if (q.u == pu) return;
    pool.push_back({pu, e.error_mm, e.completed, e.stage, e.index});
  };
  for (size_t i = 0; i < g.size(); ++i) add_pool(grid[i].u, g[i]);
  for (const auto& [w, e] : seen) add_pool(w, e);
  std::stable_sort(pool.begin(), pool.end(), [](const Pool& a, const Pool& b) { return a.coarse < b.coarse; });
  auto coarse_of = [&](const std::vector<double>& cu) -> const Pool* {
    for (const Pool& q : pool)
      if (q.u == cu) return &q;
    return nullptr;
  };
  // Rank 0's batch width for every rank: the batches must be the same everywhere, and ranks on
  // machines of different sizes have different --jobs defaults.
  const int width = std::stoi(ranks.broadcast(std::to_string(std::max(1, runner.jobs() * ranks.size()))));
  for (;;) {
    std::vector<double> d;
    double best_full = INFINITY;
    for (size_t k = 0; k < fin.size(); ++k) {
      if (f[k].completed) best_full = std::min(best_full, f[k].error_mm);
      const Pool* c = coarse_of(fin[k].u);
      if (c && c->exact && f[k].completed) d.push_back(c->coarse - f[k].error_mm);
    }
    double dmax = -INFINITY, mean = 0, var = 0;
    for (double x : d) {
      dmax = std::max(dmax, x);
      mean += x / d.size();
    }
    for (double x : d) var += (x - mean) * (x - mean) / d.size();
    const double margin = d.empty() ? INFINITY : dmax + 2 * std::sqrt(var);
    res.discrepancy_samples = static_cast<int>(d.size());
    res.discrepancy_margin_mm = margin;
    std::vector<EvaluationRequest> more, recheck;
    std::vector<size_t> recheck_at;
    int left = 0;
    for (size_t k = 0; k < pool.size(); ++k) {
      const Pool& q = pool[k];
      if (std::any_of(fin.begin(), fin.end(), [&](const EvaluationRequest& r) { return r.u == q.u; })) continue;
      if (!(q.coarse - margin < best_full - o.same_tolerance_mm)) break;  // sorted: none after it either
      // A point the early stop abandoned has only a lower bound of its coarse error: first its
      // coarse simulation to the end (cheap), then it is judged like the others.
      const bool full = static_cast<int>(fin.size()) >= o.final_max;
      if (!q.exact && !full) {
        if (static_cast<int>(recheck.size()) < width) {
          recheck.push_back({q.stage, q.index, q.u, o.search_triangles, false});
          recheck_at.push_back(k);
        }
        continue;
      }
      ++left;
      if (static_cast<int>(more.size()) < width && static_cast<int>(fin.size() + more.size()) < o.final_max)
        more.push_back({"final", static_cast<int>(fin.size() + more.size()), q.u, o.triangles, true});
    }
    if (!recheck.empty()) {
      const std::vector<Evaluation> rc = runner.run(recheck, "calibrate: search points the early stop left", {}, true);
      for (size_t k = 0; k < rc.size(); ++k) {
        pool[recheck_at[k]].exact = true;
        pool[recheck_at[k]].coarse = rc[k].completed ? rc[k].error_mm : INFINITY;
      }
      std::stable_sort(pool.begin(), pool.end(), [](const Pool& a, const Pool& b) { return a.coarse < b.coarse; });
      continue;
    }
    res.final_left_unchecked = left - static_cast<int>(more.size());
    if (more.empty()) break;
    const std::vector<Evaluation> fm = runner.run(more, "calibrate: final evaluation (more candidates)");
    fin.insert(fin.end(), more.begin(), more.end());
    f.insert(f.end(), fm.begin(), fm.end());
  }
  if (ranks.root() && res.final_left_unchecked > 0)
    std::fprintf(stderr,
                 "calibrate: warning: %d more search points might be more than %.3g mm better at full resolution "
                 "(the coarse sheet's error differs from the full one's by up to %.3g mm here) but --final-max %d "
                 "stops the final stage: raise it, or search on a finer sheet (--search-triangles)\n",
                 res.final_left_unchecked, o.same_tolerance_mm, res.discrepancy_margin_mm, o.final_max);
  const size_t fb = best_index(f);
  res.chosen = f[fb];
  res.final_candidates = f;
  res.params = in.space.to_params(in.base, fin[fb].u);
  res.simulations_run = runner.run_here;
  res.simulations_reused = runner.reused;
  res.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (ranks.root()) {
    res.evaluations = state->all();
    res.outputs = write_calibration_outputs(o, in, res);
  }
  return res;
}

}  // namespace tf::host::calibration
