// Collision risk of candidate ego trajectories against agent predictions,
// in batches: the strategy object a planner calls once per cycle. Holds its
// scratch and thread arena, sized once, so assess() allocates nothing.
//
// Complexity: O(N * M * T) for N trajectories, M predictions, T steps, minus
// the (trajectory, prediction) pairs whose bounding boxes never come within
// max_distance_m (skipped in O(1)). Preconditions: T <= kernels::kMaxRiskSteps,
// N <= SafetyConfig::max_trajectories, both sampled at the same dt from now.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "umbra/config.hpp"

namespace umbra {

// Agent predictions, structure of arrays: prediction j, step t at j * steps + t.
struct Predictions {
  int count = 0, steps = 0;
  std::vector<double> x, y, cos_h, sin_h, v;   // world position (m), heading, speed (m/s)
  std::vector<double> var_xx, var_xy, var_yy;  // position covariance (m2)
  // Per prediction:
  std::vector<double> mass_kg;
  std::vector<std::uint8_t> is_protected, isotropic;
  std::vector<int> agent;  // index into agents()
};

// Candidate ego trajectories, structure of arrays: trajectory i, step t at
// i * steps + t; step 0 is now, steps at the scenario dt.
struct TrajectoryBatch {
  int count = 0, steps = 0;
  std::vector<double> x, y, orientation_rad, velocity_mps;
  void resize(int n, int t);
};

struct TrajectoryRisk {
  double max_risk = 0;   // max over agents and steps of probability * harm
  int worst_agent = -1;  // index into agents() of that maximum (-1: none)
  int worst_step = -1;
  double max_probability = 0;  // max collision probability over agents and steps
  // max over predictions of the harm at that prediction's most probable step
  // (a prediction counts when that probability exceeds harm_probability_min)
  double max_harm = 0;
  bool passes = true;  // max_risk <= r_max and max_harm <= harm_max
  // false: rated only until it failed (assess_until_failure): the values
  // are one prediction's, lower bounds of the full rating's; passes false.
  bool complete = true;
};

struct Selection {
  int index = -1;         // into the batch
  bool fallback = false;  // none passed: the one with the lowest end speed
};

class RiskAssessor {
 public:
  // threads: 0 = all cores. Throws std::invalid_argument for max_trajectories < 1.
  RiskAssessor(const SafetyConfig& cfg, int threads);
  ~RiskAssessor();
  // out[i] for trajectory i of the batch (out.size() >= batch.count). Per
  // pair: probability that the agent lies in the ego box (enlarged by the
  // margins) at each step, harm of that collision, risk = probability x harm;
  // reduced over predictions in index order (deterministic for any thread
  // count). Throws std::length_error beyond the budget or for short arrays.
  void assess(const TrajectoryBatch& batch, const Predictions& pred, std::span<TrajectoryRisk> out) const;
  // The same for trajectories first .. first + count - 1 only (out[i] for
  // those i; the others untouched): each trajectory's risk is its own, so a
  // caller that walks the batch in cost order can stop at the first that
  // passes. Throws std::out_of_range for a range outside the batch.
  void assess(const TrajectoryBatch& batch, const Predictions& pred, std::span<TrajectoryRisk> out, int first,
              int count) const;
  // The same, except that a trajectory that fails may be rated only until
  // it fails (out[i].complete false): for a caller that needs only the
  // first that passes. Each one that passes is rated in full, bit for bit
  // as assess() rates it, and pass or fail is assess()'s, for any thread
  // count; which failing ones are rated in part, and their partial values,
  // may depend on it (each block of work starts afresh). Within a block,
  // each trajectory starts with the prediction that failed the one before
  // it (in cost order, neighbours mostly fail on the same agent).
  void assess_until_failure(const TrajectoryBatch& batch, const Predictions& pred, std::span<TrajectoryRisk> out,
                            int first, int count) const;
  const SafetyConfig& config() const { return cfg_; }

 private:
  struct PairInputs;  // the kernels' views and parameters (risk.cpp)
  void check_inputs(const TrajectoryBatch& batch, const Predictions& pred, std::span<TrajectoryRisk> out) const;
  void prepare(const TrajectoryBatch& batch, const Predictions& pred, int first, int count) const;
  void rate(const TrajectoryBatch& batch, const Predictions& pred, std::span<TrajectoryRisk> out, int first, int count,
            bool until_failure) const;
  PairInputs pair_inputs(const TrajectoryBatch& batch, const Predictions& pred) const;
  bool within_reach(int i, int j) const;
  TrajectoryRisk risk_of(const PairInputs& in, const Predictions& pred, int i, int* failing = nullptr) const;
  TrajectoryRisk risk_until_failure(const PairInputs& in, const Predictions& pred, int i, int& hint) const;
  struct Scratch;
  SafetyConfig cfg_;
  std::unique_ptr<Scratch> scratch_;
};

// The first trajectory of a cost-sorted batch with max_risk <= r_max and
// max_harm <= harm_max; if none, the one with the lowest end speed (the
// earliest of equals), flagged as fallback. index -1 for an empty batch.
Selection select_trajectory(const TrajectoryBatch& cost_sorted, std::span<const TrajectoryRisk> risks, double r_max,
                            double harm_max);
// The first i in [from, to) with risks[i] within r_max and harm_max (the
// pass rule of select_trajectory), or -1.
int first_passing(std::span<const TrajectoryRisk> risks, int from, int to, double r_max, double harm_max);

}  // namespace umbra
