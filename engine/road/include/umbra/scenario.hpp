// The CommonRoad scenario as read from a file: plain data, no behaviour beyond
// lookups. Units: metres, seconds, radians (CCW from +x), time in steps of dt.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace umbra {

using Vec2 = Eigen::Vector2d;
using Id = std::int64_t;

enum class LaneletType {
  Urban,
  Country,
  Highway,
  Interstate,
  Intersection,
  Sidewalk,
  Crosswalk,
  BusLane,
  BicycleLane,
  DriveWay,
  MainCarriageWay,
  AccessRamp,
  ExitRamp,
  Shoulder,
  BusStop,
  Unknown
};
enum class LineMarking { Dashed, Solid, BroadDashed, BroadSolid, NoMarking, Unknown };
enum class ObstacleRole { Static, Dynamic, Environment };
enum class ObstacleType {
  Unknown,
  Car,
  Truck,
  Bus,
  Bicycle,
  Pedestrian,
  PriorityVehicle,
  ParkedVehicle,
  ConstructionZone,
  Train,
  RoadBoundary,
  Motorcycle,
  Taxi,
  Building,
  Pillar,
  MedianStrip
};

const char* to_string(LaneletType t);
const char* to_string(LineMarking m);
const char* to_string(ObstacleRole r);
const char* to_string(ObstacleType t);
// The type whose to_string() equals `name`, ignoring case; none if unknown.
std::optional<ObstacleType> obstacle_type_from_string(const std::string& name);

// A value given as <exact> or <intervalStart>/<intervalEnd>; exact means lo == hi.
struct Interval {
  double lo = 0.0;
  double hi = 0.0;
  double mid() const { return 0.5 * (lo + hi); }
  bool contains(double v) const { return v >= lo && v <= hi; }
};

// One primitive of a shape. Rectangle and circle are centred at `center` with
// `orientation` (rectangle only); a polygon lists its vertices. Obstacle shapes
// are relative to the obstacle's state; occupancy and goal shapes are world.
struct ShapePrimitive {
  enum class Kind { Rectangle, Circle, Polygon } kind = Kind::Rectangle;
  double length_m = 0.0;  // rectangle, along orientation
  double width_m = 0.0;   // rectangle
  double radius_m = 0.0;  // circle
  Vec2 center{0.0, 0.0};
  double orientation_rad = 0.0;
  std::vector<Vec2> points;  // polygon
};
using Shape = std::vector<ShapePrimitive>;  // a shape group when size() > 1

// A state of an obstacle, an initial state or a goal. Goal states may leave any
// field out; obstacle states always have time and a point position.
struct State {
  std::optional<Interval> time_step;
  std::optional<Vec2> position;       // a point (interval midpoints when given as such)
  Shape position_shapes;              // goal regions
  std::vector<Id> position_lanelets;  // goal given as lanelet references
  std::optional<Interval> orientation_rad;
  std::optional<Interval> velocity_mps;
  std::optional<Interval> acceleration_mps2;
  std::optional<Interval> yaw_rate_radps;
  std::optional<Interval> slip_angle_rad;
  int line = 0;
};

struct Occupancy {
  Interval time_step;
  Shape shape;  // world frame
};

struct Obstacle {
  Id id = 0;
  ObstacleRole role = ObstacleRole::Static;
  ObstacleType type = ObstacleType::Unknown;
  Shape shape;
  State initial_state;
  std::vector<State> trajectory;  // time-ordered, after the initial state
  std::vector<Occupancy> occupancy_set;
  // Trajectory time steps that end a gap of skipped steps the obstacle could
  // not plausibly cross (the reader's judgement, docs/design.md "Skipped time
  // steps"): it is absent strictly inside each such gap. Ascending.
  std::vector<int> implausible_gap_ends;
  int line = 0;

  // First and last time step at which the obstacle exists. Static obstacles
  // exist forever (last = INT32_MAX).
  int first_step() const;
  int last_step() const;
  // Pose (centre, orientation) at a time step, from the initial state and
  // trajectory. Absent when the obstacle does not exist then or only has an
  // occupancy set.
  struct Pose {
    Vec2 position;
    double orientation_rad;
    double velocity_mps;
  };
  std::optional<Pose> pose_at(int step) const;
  // World-frame shape at a time step (trajectory pose or occupancy set).
  // Empty when the obstacle does not exist then.
  Shape footprint_at(int step) const;
};

struct LaneletRef {
  Id id = 0;
  bool same_direction = true;
};

struct Lanelet {
  Id id = 0;
  std::vector<Vec2> left_bound;
  std::vector<Vec2> right_bound;
  LineMarking left_marking = LineMarking::Unknown;
  LineMarking right_marking = LineMarking::Unknown;
  std::vector<Id> predecessors;
  std::vector<Id> successors;
  std::optional<LaneletRef> adjacent_left;
  std::optional<LaneletRef> adjacent_right;
  std::vector<LaneletType> types;
  std::vector<std::string> users_one_way;
  std::vector<std::string> users_bidirectional;
  std::vector<Id> traffic_signs;
  std::vector<Id> traffic_lights;
  std::optional<Id> stop_line_sign;
  std::optional<double> speed_limit_mps;  // 2018b <speedLimit> or sign 274 / R2-1
  int line = 0;

  bool has_type(LaneletType t) const;
  // Sidewalks and crosswalks: walkable, in both directions.
  bool walkable() const { return has_type(LaneletType::Sidewalk) || has_type(LaneletType::Crosswalk); }
};

struct TrafficSignElement {
  std::string sign_id;  // "274", "R2-1", ...
  std::vector<std::string> additional_values;
};
struct TrafficSign {
  Id id = 0;
  std::vector<TrafficSignElement> elements;
  std::optional<Vec2> position;
  bool is_virtual = false;
  int line = 0;
};
struct TrafficLight {
  Id id = 0;
  std::optional<Vec2> position;
  std::string direction;
  bool active = true;
  int line = 0;
};
struct IntersectionIncoming {
  Id id = 0;
  std::vector<Id> incoming_lanelets;
  std::vector<Id> successors_right;
  std::vector<Id> successors_straight;
  std::vector<Id> successors_left;
  std::optional<Id> is_left_of;
};
struct Intersection {
  Id id = 0;
  std::vector<IntersectionIncoming> incomings;
  std::vector<Id> crossings;
  int line = 0;
};

struct PlanningProblem {
  Id id = 0;
  State initial_state;
  std::vector<State> goal_states;
  int line = 0;
};

struct Scenario {
  std::string file;
  std::string version;  // "2020a", "2018b", ...
  std::string benchmark_id;
  double dt_s = 0.1;
  std::vector<Lanelet> lanelets;
  std::vector<TrafficSign> traffic_signs;
  std::vector<TrafficLight> traffic_lights;
  std::vector<Intersection> intersections;
  std::vector<Obstacle> obstacles;
  // <phantomObstacle>s (an occlusion module's output, as umbra run
  // --export-commonroad writes it): id, line and occupancy set only. They
  // are no road users: nothing replays, draws or checks them.
  std::vector<Obstacle> phantoms;
  std::vector<PlanningProblem> planning_problems;
  std::vector<std::string> warnings;  // "FILE:LINE: what" for lenient reads

  const Lanelet* find_lanelet(Id id) const;
  const Obstacle* find_obstacle(Id id) const;
  // The last time step at which anything in the scenario happens (obstacle
  // trajectories, occupancy sets, goal time intervals); 0 if nothing moves.
  int last_step() const;
};

}  // namespace umbra
