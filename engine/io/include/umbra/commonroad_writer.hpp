// Writing CommonRoad XML: a scenario with what the occlusion module found
// (phantoms and obstacles tracked out of sight), and a planning-problem
// solution of a driven trajectory, both as commonroad-io reads them.
#pragma once

#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

// An agent's predicted motion from one step on: states[k] is at time step
// first_step + k. Several predictions of one agent (other paths it may take)
// share the time steps: poses[p][k].
struct ExportedAgent {
  ObstacleType type = ObstacleType::Unknown;
  double length_m = 0, width_m = 0;  // the rectangle the agent occupies
  int first_step = 0;
  std::vector<std::vector<Obstacle::Pose>> poses;  // [prediction][k]
};

// Copies `source_file` (a CommonRoad scenario; InputError when unreadable)
// to `out` with, appended after its own elements:
// - each phantom as <phantomObstacle> whose occupancy set holds, per time
//   step, the rectangles of all its predictions (a shape group if several);
// - each tracked agent as a <dynamicObstacle> whose initial state and
//   trajectory are its first prediction.
// New ids follow the largest id in the file, in the order given.
// Complexity: O(file size + total poses).
void write_commonroad_export(std::ostream& out, const std::string& source_file,
                             const std::vector<ExportedAgent>& phantoms, const std::vector<ExportedAgent>& tracked);
// The same from the scenario's text (`name` in messages).
void write_commonroad_export_string(std::ostream& out, std::string_view source_xml, const std::string& name,
                                    const std::vector<ExportedAgent>& phantoms,
                                    const std::vector<ExportedAgent>& tracked);

// A driven trajectory for a CommonRoad solution file (commonroad-io's
// CommonRoadSolution with one ksTrajectory: the kinematic single-track
// model's states x, y, steeringAngle, velocity, orientation, time).
struct SolutionTrajectory {
  std::string scenario_id;  // the benchmark id, e.g. DEU_Ffb-1_2_S-1
  std::string version = "2020a";
  Id planning_problem = 0;
  // "KS2": kinematic single-track model of vehicle type 2 (the BMW 320i,
  // whose wheelbase is the default below); "SM1": CommonRoad's cost function.
  std::string vehicle = "KS2", cost_function = "SM1";
  double wheelbase_m = 2.578;
  double computation_time_s = 0;  // written when > 0
  std::vector<int> time_steps;
  std::vector<double> x, y, orientation_rad, velocity_mps;
};

// Writes the solution; the steering angle of each state is atan(wheelbase x
// curvature), the curvature from the heading change to the next state over
// the distance driven (the last state repeats its predecessor's).
void write_commonroad_solution(std::ostream& out, const SolutionTrajectory& t);

}  // namespace umbra
