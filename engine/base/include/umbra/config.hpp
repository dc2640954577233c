// Every parameter of the grid engine, with its default and unit. `umbra config`
// prints them as YAML; `--config FILE.yaml` reads them back.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace umbra {

// One kind of vehicle phantom: its body, speed and the space it needs.
struct PhantomClass {
  double length_m, width_m;          // body, for the prediction and the drawing
  double speed_mps;                  // initial speed of every profile
  double fit_length_m, fit_width_m;  // this rectangle must lie in occluded cells
  double min_area_m2;                // the occluded region must be at least this large
};

// Every parameter of the safety assessment, with its default and unit. The
// defaults are the `paper` profile: the reference implementation's semantics
// (docs/safety.md, "Profiles"); profile_config("strict") holds umbra's stricter choices.
struct SafetyConfig {
  // Area of interest: along the reference path from the ego to
  // max(aoi_time_s * v_ego, aoi_min_length_m) ahead, within aoi_half_width_m.
  double aoi_time_s = 3.0;
  double aoi_min_length_m = 25.0;
  double aoi_half_width_m = 20.0;
  double min_occluded_area_m2 = 2.0;  // smaller occluded regions are ignored
  int route_depth = 2;                // successors followed from a phantom's lanelet
  // Vehicle phantoms (cars, bicycles, trucks). Their search area: occluded
  // cells within aoi_half_width_m of the path, from s_ego + begin to s_ego +
  // end along it (the reference: 2 and 52 m; the pedestrians' area of
  // interest above does not apply to them); spawn points at least
  // vehicle_point_min_ahead_m ahead of the ego along the path.
  double vehicle_search_begin_m = 2.0;
  double vehicle_search_end_m = 52.0;
  double vehicle_point_min_ahead_m = 5.0;
  // Lanes of the ego's own route hold vehicle phantoms too (a car hidden
  // behind a truck parked in the ego's lane), as in the reference.
  bool phantoms_on_route = true;
  // How a vehicle phantom fits an occluded region:
  //   "partial" (the reference): its fit rectangle's overlap with the occluded
  //             cells of the search area is at least the class's min_area_m2;
  //   "whole"   (strict): every cell under the fit rectangle is occluded.
  std::string vehicle_fit = "partial";
  // Which spawn point of a region is taken, and which vehicles are kept:
  //   "nearest" (the reference): points along the region's skeleton, nearest
  //             the ego first ((s - s_ego)^2 + d^2 along the path); the
  //             max_vehicles nearest are kept;
  //   "front"   (strict): the region's downstream front; the max_vehicles
  //             soonest at their crossing are kept.
  std::string vehicle_order = "nearest";
  // Caps: at most this many phantoms of each group (phantoms are ranked by the
  // time they need to reach the reference path; the first ones are kept).
  int max_pedestrians = 3;
  int max_vehicles = 4;  // cars, bicycles and trucks together
  bool spawn_cars = true, spawn_bicycles = true, spawn_trucks = false;
  PhantomClass car{4.8, 2.0, 10.0, 5.5, 2.5, 9.0};
  PhantomClass bicycle{2.0, 0.9, 5.0, 2.0, 1.0, 1.7};
  PhantomClass truck{9.0, 2.5, 10.0, 9.5, 3.0, 28.0};
  // Pedestrians: walk straight toward the reference path.
  double pedestrian_speed_mps = 1.4;
  double pedestrian_length_m = 0.36, pedestrian_width_m = 0.65;
  double pedestrian_obstacle_range_m = 30.0;  // behind visible static obstacles this close to the ego
  double pedestrian_offset_m = 0.6;  // spawn point this far past the obstacle's silhouette corner, along the sight line
  // Where pedestrian phantoms hide. The reference: behind visible static
  // obstacles that are not buildings, and behind turns of the path. strict
  // adds every walkable lanelet's occluded cells and buildings.
  bool pedestrians_on_walkable = false;
  bool pedestrians_behind_buildings = false;
  bool pedestrians_behind_turns = true;
  // A turn: the path's heading changes by at least turn_min_angle_rad over
  // turn_window_m, within pedestrian_obstacle_range_m ahead of the ego. The
  // pedestrian stands at the first occluded point on the inner side of the
  // turn, at most turn_probe_m from the path.
  double turn_min_angle_rad = 0.5235987755982988;  // 30 deg
  double turn_window_m = 10.0;
  double turn_probe_m = 15.0;
  // Predictions over horizon_s at the scenario dt: vehicle phantoms get one
  // per (path, end-speed factor), at most max_predictions_per_agent; the
  // speed changes linearly from v to factor * v over the horizon.
  double horizon_s = 3.0;
  std::vector<double> end_speed_factors{0.6, 1.0, 1.3};
  int max_predictions_per_agent = 6;
  // A phantom's prediction shape is its body scaled by these (the
  // reference's 1.2 and 1.3); a car's mass follows from that shape.
  double prediction_length_scale = 1.2, prediction_width_scale = 1.3;
  // Position covariance at prediction step k: variance0_m2 * growth^k * I.
  double variance0_m2 = 0.1;
  double variance_growth_per_step = 1.05;
  // Obstacles out of sight: predicted for at most this long, with the same
  // covariance law counted from the last step they were seen.
  double track_timeout_s = 2.0;
  int max_tracked = 64;
  // Drop an obstacle tracked out of sight once one sensor sees every place
  // it could have reached since it was last seen: the disc of radius
  // |v| t + track_reach_accel_mps2 t^2 / 2 + half its diagonal around its
  // last position (t: time unseen). It would be seen there, so it is gone
  // (an obstacle whose data end in view, a detection that stops). Off by
  // default: the reference keeps every one for track_timeout_s.
  bool drop_tracks_in_view = false;
  double track_reach_accel_mps2 = 10.0;  // bounds any road user's speed change
  // Risk: the ego footprint enlarged by the margins; masses; thresholds.
  double ego_length_m = 4.508, ego_width_m = 1.61;
  double margin_length_m = 1.0, margin_width_m = 1.0;  // added to the full length and width
  double ego_mass_kg = 1093.0;
  double max_distance_m = 10.0;        // centres farther apart: probability 0
  double r_max = 0.10;                 // reject when max risk > r_max
  double harm_max = 0.20;              // or, for some prediction, the harm at its most probable step > harm_max
  double harm_probability_min = 0.01;  // ... when that probability exceeds this
  // Whose harm counts: "phantom" (the reference: the other party's) or
  // "both" (strict: the larger of the ego occupants' and the other party's).
  std::string harm_parties = "phantom";
  // When no candidate passes: "feasible" (the reference: the lowest end speed
  // among the kinematically feasible candidates, collisions not considered)
  // or "collision_free" (strict: the lowest end speed among those that pass
  // the planner's collision check).
  std::string fallback = "feasible";
  double pedestrian_mass_kg = 75, bicycle_mass_kg = 90, motorcycle_mass_kg = 250;
  double bus_mass_kg = 13000, truck_mass_kg = 25000;
  int max_trajectories = 2000;  // budget of one assess() call
};

// One sensor on the ego (docs/inputs.md, "Several sensors"). The mount is
// given in the ego frame of EgoState (x forward along the heading, y left).
struct SensorMount {
  double x_m = 0.0, y_m = 0.0;  // mount offset from the ego position (m)
  double yaw_rad = 0.0;         // mount heading relative to the ego heading
  double range_m = 60.0;        // disc radius (m), > 0
  double fov_deg = 360.0;       // field of view centred on the mount heading, in (0, 360]
};

// Most sensors one configuration may list: each has its own depth buffer,
// so the step's cost and memory grow with the count.
inline constexpr std::size_t kMaxSensors = 8;
// A mount farther than this from the ego position is not on the ego (a typo
// or a unit error): check_sensor_mount rejects it.
inline constexpr double kMaxSensorOffsetM = 100.0;

struct EngineConfig {
  // The preset this configuration started from: "paper" (the default, the
  // reference's semantics) or "strict" (umbra's stricter choices); see
  // profile_config(). Informational once the fields are set.
  std::string profile = "paper";
  // The whole module (visibility, tracking, phantoms, risk) and replanning
  // run every K steps; the occluded area is logged at those steps. 1: every
  // step (0.1 s), the cautious real-time choice; 3 reproduces the published code.
  int cadence_steps = 1;
  double resolution_m = 0.25;     // lane grid cell size along s and across d
  double sensor_range_m = 60.0;   // sensor disc radius
  double sensor_fov_deg = 360.0;  // field of view, centred on the ego heading
  // Several sensors: when the list is empty (the default) the ego has one
  // sensor at its position with sensor_range_m and sensor_fov_deg; when it
  // is not, these mounts replace that sensor and sensor_range_m /
  // sensor_fov_deg are not used. At most kMaxSensors. A cell or obstacle is
  // visible when any sensor sees it.
  std::vector<SensorMount> sensors;
  double sensor_height_m = 1.5;   // for static occluders from an OctoMap
  double occluder_band_m = 1.0;   // voxels within +- this of the sensor height occlude
  bool bicycles_occlude = false;  // the reference lets bicycles not occlude
  bool tracking = true;           // false: occluded = not visible, each step
  int update_every = 1;           // tracking updates every K steps (dt = K * scenario dt)
  // How hidden space grows per update (docs/occlusion-tracking.md):
  //   "disc"    the paper's round growth: every point reachable within v * dt
  //             inside the lanelet (forward and sideways; walkable lanelets
  //             every way), carried on through joins for as many lanelets as
  //             that distance crosses;
  //   "along_s" umbra's first model: fronts move along s only (plus
  //             lateral_speed_mps), one lanelet hop per update.
  std::string tracking_model = "disc";
  // Road users entering the map: the entry rows of lanelets without
  // predecessor (and open ends of walkable lanelets) are hidden again at every
  // step unless seen now.
  bool inflow = true;
  // When a tracked set is empty after an update, it starts again from "not
  // visible now": "lanelet" per lanelet (the paper's Algorithm 2, per lane),
  // "global" only when nothing is left anywhere (the published code), "none".
  std::string reinit = "lanelet";
  // After each update, connected occluded pieces (within lanelets and through
  // joins) of at most this area are dropped, as the published code does with
  // 1.0. Not conservative (a pedestrian needs less): 0 keeps every piece.
  double min_area_m2 = 0.0;
  // Propagation speed of hidden road users by lanelet type (m/s).
  double speed_urban_mps = 20.0 / 3.6;
  double speed_sidewalk_mps = 1.5;  // sidewalks and crosswalks, both directions
  double speed_country_mps = 80.0 / 3.6;
  double speed_highway_mps = 100.0 / 3.6;
  double speed_other_mps = 20.0 / 3.6;
  bool speed_from_limit = false;       // use a lanelet's speed limit where it has one
  double lateral_speed_mps = 0.0;      // spread across the lane
  std::size_t max_cells = 50'000'000;  // budget: scenarios needing more are rejected
  int max_columns = 512;               // budget: widest lane in cells
  int threads = 0;                     // 0: all cores
  SafetyConfig safety;                 // tracked obstacles, phantoms, risk (SafetyModule)
  // Polygon variant (PolygonOcclusion, docs/polygon-variant.md).
  double polygon_road_buffer_m = 5.0;        // obstacles count as visible within this of the road (the reference's 5 m)
  double polygon_min_area_m2 = 1.0;          // tracked occluded pieces of at most this area are dropped
  double polygon_chain_length_m = 500.0;     // lane chains merge successors until at least this long
  int polygon_sensor_vertices = 256;         // sensor disc as an inscribed polygon (radius error R * (1 - cos(pi / n)))
  int polygon_circle_vertices = 64;          // obstacle circles as inscribed polygons
  int polygon_buffer_quadrant_segments = 8;  // segments per quarter circle of the tracking growth's round buffer
  std::size_t polygon_max_chains = 100'000;  // budget: road networks with more lane chains are rejected
};

// The sensors the models use: `sensors` when not empty, else the single
// default {0, 0, 0, sensor_range_m, sensor_fov_deg}. Allocates (call it at
// construction, not per step).
std::vector<SensorMount> effective_sensors(const EngineConfig& c);
// How far from the ego position any sensor sees: max over the effective
// sensors of |mount offset| + range_m (m). For drawing and extents.
double sensor_reach_m(const EngineConfig& c);

// Throws InputError (naming `file` and `line`, 0: none) unless range_m > 0,
// fov_deg in (0, 360], |x_m|, |y_m| <= kMaxSensorOffsetM and yaw_rad finite.
void check_sensor_mount(const SensorMount& m, const std::string& file, int line);

// Throws InputError (naming `file`) when a value is out of its range: not
// finite, resolution or range not positive, field of view outside (0, 360],
// more than kMaxSensors sensors or a sensor with a range, field of view or
// offset out of range,
// update_every < 1, negative speeds, threads outside [0, 1024], budgets < 1.
// config_from_yaml_* and GridOcclusion call it.
void check_config(const EngineConfig& c, const std::string& file);

// The names profile_config() takes, in the order docs list them.
inline constexpr const char* kProfiles[] = {"paper", "strict"};
// The defaults of a profile: "paper" is EngineConfig{}; "strict" changes
// harm_parties, vehicle_fit, vehicle_order, the vehicle search area,
// pedestrians_on_walkable, pedestrians_behind_buildings and fallback
// (docs/safety.md, "Profiles"). Throws std::invalid_argument for another name.
EngineConfig profile_config(const std::string& name);

}  // namespace umbra
