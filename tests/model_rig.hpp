// An occlusion model on a hand-made scenario (CommonRoad XML as a string),
// stepped with the scenario's obstacles as occluders: the rig the grid, the
// reach and the sensor tests share. Tests that need more derive from it.
#pragma once

#include <memory>
#include <string>

#include "umbra/commonroad.hpp"
#include "umbra/replay.hpp"

namespace umbra::test {

template <class Model>
struct ModelRig {
  Scenario sc;
  std::unique_ptr<RoadNetwork> net;
  std::unique_ptr<Model> eng;
  Outlines occ, targets;
  ModelRig(const std::string& xml, const EngineConfig& cfg) : sc(read_commonroad_string(xml, "test.xml")) {
    net = std::make_unique<RoadNetwork>(sc);
    eng = std::make_unique<Model>(*net, cfg, sc.dt_s);
    eng->set_obstacle_capacity(sc.obstacles.size());
    reserve_for(sc, occ);
    reserve_for(sc, targets);
  }
  // One step at `ego`; without obstacles nothing occludes.
  StepResult step(int t, const EgoState& ego, bool with_obstacles = true) {
    if (with_obstacles) {
      scenario_occluders(sc, t, eng->origin(), false, occ, targets);
    } else {
      occ.clear();
      targets.clear();
    }
    return eng->step(t, ego, occ, targets);
  }
  // The ego standing at `ego`, heading 0.
  StepResult step(int t, Vec2 ego, bool with_obstacles = true) {
    return step(t, EgoState{ego, 0.0, 0.0}, with_obstacles);
  }
};

}  // namespace umbra::test
