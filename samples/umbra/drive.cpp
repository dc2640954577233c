#include "drive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "run_io.hpp"
#include "safety_view.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/geometry.hpp"
#include "umbra/road_network.hpp"

namespace umbra::cli {
namespace {

// Without a goal time and obstacles that move, the scenario gives no length.
constexpr int kDefaultSteps = 200;
// An added agent moves along its lanelets for at most this long.
constexpr int kAddedAgentMaxSteps = 2000;
// Goal without a position: reached this close to the end of the reference path.
constexpr double kPathEndGoalM = 5.0;

struct Dims {
  double length_m, width_m;
};
Dims dims_of(ObstacleType t) {
  switch (t) {
    case ObstacleType::Pedestrian: return {0.36, 0.65};
    case ObstacleType::Bicycle: return {2.0, 0.9};
    case ObstacleType::Motorcycle: return {2.2, 0.9};
    case ObstacleType::Truck: return {9.0, 2.5};
    case ObstacleType::Bus: return {12.0, 2.5};
    default: return {4.8, 2.0};
  }
}

bool in_goal(const PlanningProblem& pp, const RoadNetwork& net, const Vec2& p) {
  for (const State& g : pp.goal_states) {
    for (const ShapePrimitive& s : g.position_shapes) {
      if (s.kind == ShapePrimitive::Kind::Circle ? (p - s.center).norm() <= s.radius_m
                                                 : point_in_polygon(primitive_outline(s), p))
        return true;
    }
    for (Id id : g.position_lanelets)
      if (const auto i = net.index_of(id); i && net.lane(*i).contains(p)) return true;
    if (g.position && (p - *g.position).norm() < 2.0) return true;
  }
  return false;
}

}  // namespace

const char* to_string(DriveMode m) {
  switch (m) {
    case DriveMode::Ours: return "ours";
    case DriveMode::NoTrack: return "notrack";
    case DriveMode::Baseline: return "baseline";
    case DriveMode::Omniscient: return "omniscient";
  }
  return "ours";
}

DriveMode parse_mode(const std::string& s) {
  if (s == "ours") return DriveMode::Ours;
  if (s == "notrack") return DriveMode::NoTrack;
  if (s == "baseline") return DriveMode::Baseline;
  if (s == "omniscient") return DriveMode::Omniscient;
  throw UsageError("--mode takes ours, notrack, baseline or omniscient, got '" + s + "'");
}

AddedAgent parse_added_agent(const std::string& s) {
  std::vector<std::string> f;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
  if (f.size() != 5 && f.size() != 6)
    throw UsageError("--add-agent takes TYPE,x,y,velocity,step[,orientation], got '" + s + "'");
  AddedAgent a;
  const std::string& t = f[0];
  if (t == "car") a.type = ObstacleType::Car;
  else if (t == "truck") a.type = ObstacleType::Truck;
  else if (t == "bicycle") a.type = ObstacleType::Bicycle;
  else if (t == "pedestrian") a.type = ObstacleType::Pedestrian;
  else if (t == "motorcycle") a.type = ObstacleType::Motorcycle;
  else if (t == "bus") a.type = ObstacleType::Bus;
  else throw UsageError("--add-agent: unknown type '" + t + "' (car, truck, bus, bicycle, motorcycle, pedestrian)");
  auto num = [&](std::size_t i) {
    try {
      std::size_t pos = 0;
      const double v = std::stod(f[i], &pos);
      if (pos != f[i].size() || !std::isfinite(v)) throw std::invalid_argument("");
      return v;
    } catch (const std::exception&) {
      throw UsageError("--add-agent: field " + std::to_string(i + 1) + " must be a number, got '" + f[i] + "'");
    }
  };
  a.position = Vec2(num(1), num(2));
  a.velocity_mps = num(3);
  const double step = num(4);
  if (step < 0 || step != std::floor(step)) throw UsageError("--add-agent: step must be a whole number >= 0");
  a.step = static_cast<int>(step);
  if (f.size() == 6) a.orientation_rad = num(5);
  return a;
}

Scenario with_added_agents(Scenario sc, const RoadNetwork& net, const std::vector<AddedAgent>& agents) {
  Id next_id = 1;
  for (const Obstacle& o : sc.obstacles) next_id = std::max(next_id, o.id + 1);
  for (const Lanelet& l : sc.lanelets) next_id = std::max(next_id, l.id + 1);
  for (const AddedAgent& a : agents) {
    // The lanelet it stands on: holds the point, agrees with a given
    // orientation, centre line nearest.
    int lane = -1;
    double best = 1e300, s0 = 0, d0 = 0;
    for (int l : net.lanes_at(a.position)) {
      const Lane& ln = net.lane(l);
      const auto f = ln.frame.project(a.position);
      if (!f) continue;
      if (a.orientation_rad && std::cos(ln.frame.heading(f->s) - *a.orientation_rad) <= 0) continue;
      if (a.type != ObstacleType::Pedestrian && ln.walkable) continue;
      if (std::fabs(f->d) < best) {
        best = std::fabs(f->d);
        lane = l;
        s0 = f->s;
        d0 = f->d;
      }
    }
    if (lane < 0)
      throw UsageError("--add-agent: (" + std::to_string(a.position.x()) + ", " + std::to_string(a.position.y()) +
                       ") is on no lanelet" + (a.orientation_rad ? " in that direction" : ""));
    Obstacle o;
    o.id = next_id++;
    o.role = ObstacleRole::Dynamic;
    o.type = a.type;
    const Dims d = dims_of(a.type);
    ShapePrimitive rect;
    rect.kind = ShapePrimitive::Kind::Rectangle;
    rect.length_m = d.length_m;
    rect.width_m = d.width_m;
    o.shape = {rect};
    const int last = std::max(sc.last_step(), a.step + 1);
    const int end = std::min(last, a.step + kAddedAgentMaxSteps);
    int cur = lane;
    double s = s0;
    for (int k = a.step; k <= end; ++k) {
      // Straightest successor past the end of the lanelet.
      while (s > net.lane(cur).length() && !net.lane(cur).successors.empty()) {
        const Lane& l = net.lane(cur);
        int nx = l.successors.front();
        double turn = 1e9;
        for (int c : l.successors) {
          const double dh = std::fabs(wrap_angle(net.lane(c).frame.heading(0) - l.frame.heading(l.length())));
          if (dh < turn) {
            turn = dh;
            nx = c;
          }
        }
        s -= l.length();
        cur = nx;
      }
      const Lane& l = net.lane(cur);
      const double sc_s = std::min(s, l.length());
      State st;
      st.time_step = Interval{static_cast<double>(k), static_cast<double>(k)};
      st.position = l.frame.point(sc_s, std::clamp(d0, -l.frame.width(sc_s), l.frame.width(sc_s))) +
                    std::max(0.0, s - l.length()) * l.frame.tangent(l.length());
      const double h = a.orientation_rad && k == a.step ? *a.orientation_rad : l.frame.heading(sc_s);
      st.orientation_rad = Interval{h, h};
      st.velocity_mps = Interval{a.velocity_mps, a.velocity_mps};
      if (k == a.step) o.initial_state = st;
      else o.trajectory.push_back(st);
      s += a.velocity_mps * sc.dt_s;
    }
    sc.obstacles.push_back(std::move(o));
  }
  return sc;
}

DriveResult drive(const DriveOptions& o, const std::function<void(const DriveView&)>& on_step) {
  Scenario base = read_commonroad_file(o.scenario);
  if (base.planning_problems.empty()) throw InputError(o.scenario, 0, "no planning problem: nothing to drive");
  const RoadNetwork net(base);
  const Scenario sc = with_added_agents(std::move(base), net, o.agents);
  const std::size_t first_added = sc.obstacles.size() - o.agents.size();
  const PlanningProblem& pp = sc.planning_problems.front();
  const Route route = plan_route(net, pp, o.scenario);
  EngineConfig cfg = o.cfg;
  if (o.mode == DriveMode::NoTrack) cfg.tracking = false;
  GridEngine eng(net, cfg, sc.dt_s, o.scenario);
  eng.set_obstacle_capacity(sc.obstacles.size());
  std::unique_ptr<SafetyModule> safety;
  if (o.mode != DriveMode::Omniscient) {
    try {
      safety = std::make_unique<SafetyModule>(eng, cfg.safety, sc.dt_s, sc.obstacles.size());
    } catch (const std::invalid_argument& e) {
      throw InputError(o.scenario, 0, e.what());
    }
    safety->set_reference(route.reference, route.lanes);
  }
  PlannerConfig pc = o.planner;
  pc.horizon_s = cfg.safety.horizon_s;
  FrenetPlanner planner(net, route.reference, route.lanes, pc, sc.dt_s);
  // Initial state in the path's frame.
  if (!pp.initial_state.position) throw InputError(o.scenario, pp.line, "planning problem without initial position");
  const Vec2 p0 = *pp.initial_state.position;
  const double h0 = pp.initial_state.orientation_rad ? pp.initial_state.orientation_rad->mid() : route.reference.heading(0);
  const double v0 = pp.initial_state.velocity_mps ? pp.initial_state.velocity_mps->mid() : 0.0;
  const auto f0 = route.reference.project(p0);
  if (!f0) throw InputError(o.scenario, pp.line, "the initial position is off the reference path");
  FrenetState fs;
  fs.s = f0->s;
  fs.d = f0->d;
  const double rel = wrap_angle(h0 - route.reference.heading(f0->s));
  fs.s_d = v0 * std::cos(rel);
  fs.d_d = v0 * std::sin(rel);
  const int t0 = pp.initial_state.time_step ? static_cast<int>(pp.initial_state.time_step->lo) : 0;
  int steps = sc.last_step() > t0 ? sc.last_step() - t0 : kDefaultSteps;
  for (const State& g : pp.goal_states)
    if (g.time_step) steps = std::max(steps, static_cast<int>(g.time_step->hi) - t0);
  if (o.steps >= 0) steps = std::min(steps, o.steps);

  Occluders occ, targets;
  reserve_for(sc, occ);
  reserve_for(sc, targets);
  std::vector<Observation> obs;
  std::vector<ObstacleForecast> forecasts;
  std::vector<TrajectoryRisk> risks;
  TrajectoryBatch chosen;
  chosen.resize(1, planner.steps());
  DriveResult res;
  res.agent_visible_step.assign(o.agents.size(), -1);
  res.agent_visible_s_m.assign(o.agents.size(), 0.0);
  res.min_velocity_mps = 1e300;
  double heading = h0;
  std::vector<FrenetState> plan_frenet;  // the trajectory being followed
  int plan_age = 0;
  for (int k = 0; k < steps; ++k) {
    const int t = t0 + k;
    const auto c0 = std::chrono::steady_clock::now();
    DriveStep ds;
    ds.step = t;
    ds.time_s = t * sc.dt_s;
    ds.s_m = fs.s;
    const Vec2 pos = route.reference.point(fs.s, fs.d);
    ds.x = pos.x();
    ds.y = pos.y();
    ds.orientation_rad = heading;
    ds.velocity_mps = std::max(0.0, std::hypot(fs.s_d, fs.d_d));
    ds.acceleration_mps2 = fs.s_dd;
    const EgoState ego{pos, heading, ds.velocity_mps};
    // Perception.
    scenario_occluders(sc, t, eng, cfg.bicycles_occlude, occ, targets);
    eng.step(t, ego, occ, targets);
    scenario_observations(sc, t, eng, obs);
    if (safety) safety->update(t, ego, obs);
    // What the planner knows: visible obstacles at constant velocity; omniscient: all, with their true future.
    forecasts.clear();
    for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
      const Obstacle& ob = sc.obstacles[i];
      const auto pose = ob.pose_at(t);
      if (!pose) continue;
      const bool known = o.mode == DriveMode::Omniscient || obs[i].visible;
      if (!known) continue;
      ObstacleForecast f;
      f.length_m = obs[i].length_m;
      f.width_m = obs[i].width_m;
      const Vec2 offset = obs[i].position - pose->position;  // centre of a polygon's box
      for (int j = 0; j < planner.steps(); ++j) {
        if (o.mode == DriveMode::Omniscient) {
          const auto pj = ob.pose_at(t + j);
          const auto& use = pj ? *pj : *pose;
          f.centre.push_back(use.position + offset);
          f.heading_rad.push_back(use.orientation_rad);
        } else {
          const double dist = (ob.role == ObstacleRole::Dynamic ? pose->velocity_mps : 0.0) * j * sc.dt_s;
          f.centre.push_back(obs[i].position + dist * Vec2(std::cos(pose->orientation_rad), std::sin(pose->orientation_rad)));
          f.heading_rad.push_back(pose->orientation_rad);
        }
      }
      forecasts.push_back(std::move(f));
    }
    for (std::size_t a = 0; a < o.agents.size(); ++a)
      if (res.agent_visible_step[a] < 0 && obs[first_added + a].visible) {
        res.agent_visible_step[a] = t;
        res.agent_visible_s_m[a] = fs.s;
      }
    // Collision with a real obstacle now.
    for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
      if (!sc.obstacles[i].pose_at(t) || obs[i].length_m <= 0) continue;
      if (boxes_overlap(pos, heading, pc.ego_length_m, pc.ego_width_m, obs[i].position, obs[i].orientation_rad,
                        obs[i].length_m, obs[i].width_m))
        ds.collision = true;
    }
    // Planning.
    bool replan = plan_frenet.empty() || plan_age >= o.replan_every;
    int pick = -1;
    const TrajectoryBatch* from = nullptr;
    if (replan) {
      planner.plan(fs, forecasts);
      const TrajectoryBatch& fb = planner.feasible();
      ds.candidates = fb.count + planner.rejected().count;
      ds.feasible = fb.count;
      if (fb.count > 0) {
        if (safety) {
          risks.resize(static_cast<std::size_t>(fb.count));
          safety->assess(fb, risks);
        }
        if (safety && o.mode != DriveMode::Baseline) {
          const Selection sel = safety->select(fb, risks);
          pick = sel.index;
          ds.fallback = sel.fallback;
        } else {
          pick = 0;
        }
        if (safety) ds.max_risk = risks[static_cast<std::size_t>(pick)].max_risk;
        from = &fb;
        plan_frenet.assign(static_cast<std::size_t>(planner.steps()), {});
        for (int j = 0; j < planner.steps(); ++j) plan_frenet[static_cast<std::size_t>(j)] = planner.frenet(pick, j);
      } else if (planner.has_fallback()) {
        ds.fallback = true;
        from = &planner.fallback_batch();
        pick = 0;
        plan_frenet.assign(static_cast<std::size_t>(planner.steps()), {});
        for (int j = 0; j < planner.steps(); ++j) plan_frenet[static_cast<std::size_t>(j)] = planner.fallback_frenet(j);
        if (safety) {
          risks.resize(1);
          safety->assess(*from, risks);
          ds.max_risk = risks[0].max_risk;
        }
      } else {
        // Nothing drivable at all: brake along the path at the limit.
        ds.fallback = true;
        plan_frenet.assign(static_cast<std::size_t>(planner.steps()), fs);
        for (int j = 1; j < planner.steps(); ++j) {
          FrenetState& n = plan_frenet[static_cast<std::size_t>(j)];
          const FrenetState& p = plan_frenet[static_cast<std::size_t>(j - 1)];
          n.s_dd = p.s_d > 0 ? -pc.max_decel_mps2 : 0.0;
          n.s_d = std::max(0.0, p.s_d + n.s_dd * sc.dt_s);
          n.s = p.s + 0.5 * (p.s_d + n.s_d) * sc.dt_s;
          n.d_d = n.d_dd = 0;
        }
      }
      if (from) {
        for (int j = 0; j < planner.steps(); ++j) {
          const std::size_t src = static_cast<std::size_t>(pick) * from->steps + j, dst = static_cast<std::size_t>(j);
          chosen.x[dst] = from->x[src];
          chosen.y[dst] = from->y[src];
          chosen.orientation_rad[dst] = from->orientation_rad[src];
          chosen.velocity_mps[dst] = from->velocity_mps[src];
        }
      }
      plan_age = 0;
    }
    if (!replan && !res.steps.empty()) {  // following the last plan: its figures still hold
      ds.max_risk = res.steps.back().max_risk;
      ds.candidates = res.steps.back().candidates;
      ds.feasible = res.steps.back().feasible;
      ds.fallback = res.steps.back().fallback;
    }
    if (safety) {
      ds.phantoms = safety->phantom_count();
      ds.tracked = safety->tracked_count();
    }
    ds.step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - c0).count();
    res.steps.push_back(ds);
    res.min_velocity_mps = std::min(res.min_velocity_mps, ds.velocity_mps);
    if (on_step) on_step(DriveView{o.mode, sc, net, eng, safety.get(), planner, chosen, replan && from == &planner.feasible() ? pick : -1,
                               res.steps.back(), route.reference.vertices()});
    if (ds.collision) {
      res.collision = true;
      res.collision_step = t;
      break;
    }
    if (in_goal(pp, net, pos) || (!route.reaches_goal && fs.s >= route.reference.length() - kPathEndGoalM)) {
      res.goal_reached = true;
      break;
    }
    // Follow the plan one step.
    ++plan_age;
    const std::size_t next = static_cast<std::size_t>(std::min(plan_age, planner.steps() - 1));
    const FrenetState nf = plan_frenet[next];
    if (from || !replan) {
      const Vec2 np = route.reference.point(nf.s, nf.d);
      if ((np - pos).norm() > 1e-6) heading = std::atan2(np.y() - pos.y(), np.x() - pos.x());
    }
    fs = nf;
    if (replan && plan_age >= o.replan_every) plan_frenet.clear();
    if (!replan && plan_age >= o.replan_every) plan_frenet.clear();
    // Keep following: shift the plan so that index plan_age stays meaningful.
  }
  if (res.steps.empty()) res.min_velocity_mps = 0;
  return res;
}

}  // namespace umbra::cli
