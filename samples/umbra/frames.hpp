// Pictures of what the engine saw, per step: the scene of a frame (road,
// obstacles, ego, cells or polygons, agents) and the PNG of it.
#pragma once

#include <string>
#include <vector>

#include "render.hpp"
#include "umbra/ego_path.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/occlusion_model.hpp"
#include "umbra/road_network.hpp"
#include "umbra/safety.hpp"
#include "umbra/scenario.hpp"

namespace umbra::cli {

// Road, obstacles at the ego's step k (visible ones by `visible`, indexed by
// obstacle), the ego, its sensor circle and route: what every frame shows.
render::FrameScene base_frame_scene(const Scenario& sc, const RoadNetwork& net, const std::vector<char>& visible,
                                    const EgoPath& ego, int k, double sensor_range_m);
// Sets f.sensors to the model's sensors mounted on the ego state e, and
// f.sensor_range_m to their reach (sensor_reach_m).
void add_sensor_fields(render::FrameScene& f, const OcclusionModel& model, const EgoState& e);
// The base scene with the grid's visible and occluded cells near the ego.
render::FrameScene grid_frame_scene(const Scenario& sc, const RoadNetwork& net, const GridOcclusion& eng,
                                    const EgoPath& ego, int k, const StepResult& r);
// DIR/frames/step_NNNN.png of a scene.
void write_scene_frame(const std::string& out_dir, int step, const render::FrameScene& f);
// The frame of step k of either model (grid cells or polygon rings).
void write_step_frame(const std::string& out_dir, const Scenario& sc, const RoadNetwork& net,
                      const OcclusionModel& model, const EgoPath& ego, int k, const StepResult& r);
// Every agent of the last update with the mean path of each prediction.
void add_safety_layers(render::FrameScene& f, const SafetyModule& safety);

}  // namespace umbra::cli
