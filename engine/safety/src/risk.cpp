#include "umbra/risk.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "tsan_sync.hpp"
#include "umbra/kernels/risk.hpp"

namespace umbra {
namespace {
// Below this many (trajectory, prediction) pairs assess() runs on the calling
// thread: spawning tasks costs more than it saves.
constexpr std::size_t kParallelPairs = 2'000;

// Box (lo x, lo y, hi x, hi y) of points first .. first+n-1, grown by `grow`.
void bounding_box(const double* x, const double* y, std::size_t first, int n, double grow, double* out) {
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  for (std::size_t k = first; k < first + static_cast<std::size_t>(n); ++k) {
    lo_x = std::min(lo_x, x[k]);
    lo_y = std::min(lo_y, y[k]);
    hi_x = std::max(hi_x, x[k]);
    hi_y = std::max(hi_y, y[k]);
  }
  out[0] = lo_x - grow;
  out[1] = lo_y - grow;
  out[2] = hi_x + grow;
  out[3] = hi_y + grow;
}
}  // namespace

void TrajectoryBatch::resize(int n, int t) {
  count = n;
  steps = t;
  const std::size_t sz = static_cast<std::size_t>(std::max(0, n)) * static_cast<std::size_t>(std::max(0, t));
  x.assign(sz, 0.0);
  y.assign(sz, 0.0);
  orientation_rad.assign(sz, 0.0);
  velocity_mps.assign(sz, 0.0);
}

struct RiskAssessor::Scratch {
  // Trajectory heading cos/sin (max_trajectories x kMaxRiskSteps): assess()
  // writes every entry it reads first, so they are never zeroed and their
  // pages stay untouched until used (8 MB at the default budget, most of a
  // safety module's construction when zeroed).
  std::unique_ptr<double[]> tcos, tsin;
  std::vector<double> tbox;  // bounding box per trajectory (grown by the reach)
  std::vector<double> pbox;  // bounding box per prediction (grows to the largest count seen, then stays)
  tbb::task_arena arena;
  explicit Scratch(int threads) : arena(threads > 0 ? threads : tbb::task_arena::automatic) {}
};

RiskAssessor::RiskAssessor(const SafetyConfig& cfg, int threads)
    : cfg_(cfg), scratch_(std::make_unique<Scratch>(threads)) {
  if (cfg.max_trajectories < 1) throw std::invalid_argument("max_trajectories must be at least 1");
  const std::size_t ts =
      static_cast<std::size_t>(cfg.max_trajectories) * static_cast<std::size_t>(kernels::kMaxRiskSteps);
  scratch_->tcos = std::make_unique_for_overwrite<double[]>(ts);
  scratch_->tsin = std::make_unique_for_overwrite<double[]>(ts);
  scratch_->tbox.assign(static_cast<std::size_t>(cfg.max_trajectories) * 4, 0.0);
  // Enough for the safety module's caps; more grows once.
  scratch_->pbox.assign(static_cast<std::size_t>(cfg.max_pedestrians + cfg.max_vehicles + cfg.max_tracked) *
                            static_cast<std::size_t>(std::max(1, cfg.max_predictions_per_agent)) * 4,
                        0.0);
}

RiskAssessor::~RiskAssessor() = default;

void RiskAssessor::assess(const TrajectoryBatch& batch, const Predictions& pred, std::span<TrajectoryRisk> out) const {
  assess(batch, pred, out, 0, batch.count);
}

// assess(), step 1: the budget and every array's length.
void RiskAssessor::check_inputs(const TrajectoryBatch& batch, const Predictions& pred,
                                std::span<TrajectoryRisk> out) const {
  if (batch.count > cfg_.max_trajectories)
    throw std::length_error("assess: " + std::to_string(batch.count) + " trajectories exceed max_trajectories " +
                            std::to_string(cfg_.max_trajectories));
  if (batch.steps > kernels::kMaxRiskSteps)
    throw std::length_error("assess: trajectories longer than " + std::to_string(kernels::kMaxRiskSteps) + " steps");
  if (out.size() < static_cast<std::size_t>(std::max(0, batch.count)))
    throw std::length_error("assess: output span shorter than the batch");
  const std::size_t n =
      static_cast<std::size_t>(std::max(0, batch.count)) * static_cast<std::size_t>(std::max(0, batch.steps));
  if (batch.x.size() < n || batch.y.size() < n || batch.orientation_rad.size() < n || batch.velocity_mps.size() < n)
    throw std::length_error("assess: batch arrays shorter than count * steps");
  if (pred.count > 0 && (pred.x.size() < static_cast<std::size_t>(pred.count) * pred.steps ||
                         pred.agent.size() < static_cast<std::size_t>(pred.count)))
    throw std::length_error("assess: prediction arrays shorter than count * steps");
}

// assess(), step 2: the headings' cos/sin and the boxes (grown by the reach:
// pairs whose boxes miss cannot collide) of trajectories first .. first +
// count - 1, and every prediction's box.
void RiskAssessor::prepare(const TrajectoryBatch& batch, const Predictions& pred, int first, int count) const {
  Scratch& m = *scratch_;
  const std::size_t steps = static_cast<std::size_t>(std::max(0, batch.steps));
  for (std::size_t k = static_cast<std::size_t>(first) * steps; k < static_cast<std::size_t>(first + count) * steps;
       ++k) {
    m.tcos[k] = std::cos(batch.orientation_rad[k]);
    m.tsin[k] = std::sin(batch.orientation_rad[k]);
  }
  if (static_cast<std::size_t>(pred.count) * 4 > m.pbox.size()) m.pbox.resize(static_cast<std::size_t>(pred.count) * 4);
  for (int j = 0; j < pred.count; ++j)
    bounding_box(pred.x.data(), pred.y.data(), static_cast<std::size_t>(j) * pred.steps, pred.steps, 0.0,
                 m.pbox.data() + 4 * static_cast<std::size_t>(j));
  for (int i = first; i < first + count; ++i)
    bounding_box(batch.x.data(), batch.y.data(), static_cast<std::size_t>(i) * batch.steps, batch.steps,
                 cfg_.max_distance_m, m.tbox.data() + 4 * static_cast<std::size_t>(i));
}

struct RiskAssessor::PairInputs {
  kernels::TrajectoryView trajectories;
  kernels::PredictionView predictions;
  kernels::RiskParams params;
};

// assess(), step 3: the kernels' views of the batch and the predictions,
// and the parameters of a pair's rating.
RiskAssessor::PairInputs RiskAssessor::pair_inputs(const TrajectoryBatch& batch, const Predictions& pred) const {
  const Scratch& m = *scratch_;
  PairInputs in{
      {batch.count, batch.steps, batch.x.data(), batch.y.data(), m.tcos.get(), m.tsin.get(), batch.velocity_mps.data()},
      {pred.count, pred.steps, pred.x.data(), pred.y.data(), pred.cos_h.data(), pred.sin_h.data(), pred.v.data(),
       pred.var_xx.data(), pred.var_xy.data(), pred.var_yy.data(), pred.mass_kg.data(), pred.is_protected.data(),
       pred.isotropic.data()},
      {}};
  in.params.half_length_m = 0.5 * (cfg_.ego_length_m + cfg_.margin_length_m);
  in.params.half_width_m = 0.5 * (cfg_.ego_width_m + cfg_.margin_width_m);
  in.params.ego_mass_kg = cfg_.ego_mass_kg;
  in.params.max_distance_m = cfg_.max_distance_m;
  in.params.harm_probability_min = cfg_.harm_probability_min;
  in.params.harm_both_parties = cfg_.harm_parties == "both";
  return in;
}

// Whether trajectory i and prediction j come within reach (their grown
// bounding boxes meet): pairs that do not cannot collide.
bool RiskAssessor::within_reach(int i, int j) const {
  const double* tb = scratch_->tbox.data() + 4 * static_cast<std::size_t>(i);
  const double* pb = scratch_->pbox.data() + 4 * static_cast<std::size_t>(j);
  return !(pb[0] > tb[2] || pb[2] < tb[0] || pb[1] > tb[3] || pb[3] < tb[1]);
}

// assess(), step 4: trajectory i against every prediction within reach,
// reduced in prediction order. *failing (if given): a prediction that alone
// fails the pass rule (the one of the largest risk, else of the largest
// harm), -1 when none does.
TrajectoryRisk RiskAssessor::risk_of(const PairInputs& in, const Predictions& pred, int i, int* failing) const {
  TrajectoryRisk r;
  int harm_j = -1, risk_j = -1;
  for (int j = 0; j < pred.count; ++j) {
    if (!within_reach(i, j)) continue;
    const kernels::PairRisk p = kernels::pair_risk(in.trajectories, i, in.predictions, j, in.params);
    if (p.max_risk > r.max_risk) {
      r.max_risk = p.max_risk;
      r.worst_agent = pred.agent[static_cast<std::size_t>(j)];
      r.worst_step = p.risk_step;
      risk_j = j;
    }
    // The harm check per prediction, at its own most probable step.
    r.max_probability = std::max(r.max_probability, p.max_probability);
    if (p.harm_at_max_probability > r.max_harm) r.max_harm = p.harm_at_max_probability, harm_j = j;
  }
  r.passes = r.max_risk <= cfg_.r_max && r.max_harm <= cfg_.harm_max;
  if (failing) *failing = r.max_risk > cfg_.r_max ? risk_j : (r.max_harm > cfg_.harm_max ? harm_j : -1);
  return r;
}

// assess_until_failure(), per trajectory: prediction `hint` first; when that
// pair alone fails the pass rule, the rating stops there (complete false,
// its values that pair's). Otherwise the full rating, and a failing
// prediction of it becomes the hint for the next trajectory.
TrajectoryRisk RiskAssessor::risk_until_failure(const PairInputs& in, const Predictions& pred, int i, int& hint) const {
  if (hint >= 0 && hint < pred.count && within_reach(i, hint)) {
    const kernels::PairRisk p = kernels::pair_risk(in.trajectories, i, in.predictions, hint, in.params);
    if (p.max_risk > cfg_.r_max || p.harm_at_max_probability > cfg_.harm_max) {
      TrajectoryRisk r;
      r.max_risk = p.max_risk;
      r.worst_agent = p.max_risk > 0 ? pred.agent[static_cast<std::size_t>(hint)] : -1;
      r.worst_step = p.risk_step;
      r.max_probability = p.max_probability;
      r.max_harm = p.harm_at_max_probability;
      r.passes = false;
      r.complete = false;
      return r;
    }
  }
  int failing = -1;
  const TrajectoryRisk r = risk_of(in, pred, i, &failing);
  if (failing >= 0) hint = failing;
  return r;
}

void RiskAssessor::assess(const TrajectoryBatch& batch, const Predictions& pred, std::span<TrajectoryRisk> out,
                          int first, int count) const {
  rate(batch, pred, out, first, count, false);
}

void RiskAssessor::assess_until_failure(const TrajectoryBatch& batch, const Predictions& pred,
                                        std::span<TrajectoryRisk> out, int first, int count) const {
  rate(batch, pred, out, first, count, true);
}

// Both assess() over a range and assess_until_failure(): the checks, then
// the range's ratings, on the calling thread below kParallelPairs pairs,
// else in blocks on the arena (each block its own hint when `until_failure`).
void RiskAssessor::rate(const TrajectoryBatch& batch, const Predictions& pred, std::span<TrajectoryRisk> out, int first,
                        int count, bool until_failure) const {
  check_inputs(batch, pred, out);
  if (first < 0 || count < 0 || first + count > batch.count)
    throw std::out_of_range("assess: trajectories " + std::to_string(first) + " .. " + std::to_string(first + count) +
                            " outside a batch of " + std::to_string(batch.count));
  prepare(batch, pred, first, count);
  const PairInputs in = pair_inputs(batch, pred);
  auto block = [&](int from, int to) {
    int hint = -1;
    for (int i = from; i < to; ++i)
      out[static_cast<std::size_t>(i)] = until_failure ? risk_until_failure(in, pred, i, hint) : risk_of(in, pred, i);
  };
  const std::size_t pairs = static_cast<std::size_t>(count) * static_cast<std::size_t>(pred.count);
  if (pairs < kParallelPairs) return block(first, first + count);
  TsanLoop loop;  // states TBB's fork/join for ThreadSanitizer (no-op otherwise)
  loop.fork();
  scratch_->arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(first, first + count), [&](const tbb::blocked_range<int>& r) {
      TsanLoop::Task task(loop);
      block(r.begin(), r.end());
    });
  });
  loop.join();
}

int first_passing(std::span<const TrajectoryRisk> risks, int from, int to, double r_max, double harm_max) {
  for (int i = from; i < to; ++i)
    if (risks[static_cast<std::size_t>(i)].max_risk <= r_max && risks[static_cast<std::size_t>(i)].max_harm <= harm_max)
      return i;
  return -1;
}

Selection select_trajectory(const TrajectoryBatch& batch, std::span<const TrajectoryRisk> risks, double r_max,
                            double harm_max) {
  Selection s;
  const int n = std::min(batch.count, static_cast<int>(risks.size()));
  s.index = first_passing(risks, 0, n, r_max, harm_max);
  if (s.index >= 0) return s;
  if (n == 0 || batch.steps == 0) return s;
  s.fallback = true;
  double best = 1e300;
  for (int i = 0; i < n; ++i) {
    const double v = batch.velocity_mps[static_cast<std::size_t>(i) * batch.steps + batch.steps - 1];
    if (v < best) {
      best = v;
      s.index = i;
    }
  }
  return s;
}

}  // namespace umbra
