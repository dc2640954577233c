// Inputs and outputs of `umbra run`: ego motion (route or CSV), JSON strings.
#pragma once

#include <cstdio>
#include <istream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "umbra/grid_engine.hpp"
#ifdef UMBRA_HAVE_RENDER
#include "render.hpp"
#endif
#include "umbra/road_network.hpp"
#include "umbra/scenario.hpp"

namespace umbra::cli {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct HelpRequested {};

struct EgoPath {
  std::vector<int> steps;        // scenario time step of each state
  std::vector<EgoState> states;
  std::vector<Vec2> route;       // reference path, for drawing
};

// Along the first planning problem's route at its initial speed (>= 1 m/s),
// for the scenario's duration or until the route ends. Throws InputError.
EgoPath ego_along_route(const Scenario& sc, const RoadNetwork& net);
// CSV with a header naming step,x,y,orientation,velocity (any order, more
// columns allowed). Throws InputError with file and line.
EgoPath read_ego_csv(const std::string& path);
// The same from a stream; `name` is used in messages in place of a path.
EgoPath read_ego_csv(std::istream& in, const std::string& name);

std::string json_escape(const std::string& s);

// Runs `parse` (which throws HelpRequested or UsageError): on -h prints
// `help` and gives exit code 0, on a usage error prints it and gives 1;
// otherwise nullopt (go on).
template <class Parse>
std::optional<int> parse_or_exit(Parse&& parse, const char* help) {
  try {
    parse();
  } catch (const HelpRequested&) {
    std::fputs(help, stdout);
    return 0;
  } catch (const UsageError& e) {
    print_error(e.what());
    return 1;
  }
  return std::nullopt;
}

// The value after option args[i] (advances i); throws UsageError when it is missing.
std::string option_value(const std::vector<std::string>& args, std::size_t& i);

// A number option's value; throws UsageError naming the option. `allow_inf`
// also takes "inf" / "infinity" (thresholds).
double parse_number(const std::string& opt, const std::string& v, bool allow_inf = false);
// The q-quantile (nearest rank) of v; 0 for an empty v.
double percentile(std::vector<double> v, double q);

#ifdef UMBRA_HAVE_RENDER
// Road, obstacles at the ego's step k (visible ones by `visible`, indexed by
// obstacle), the ego, its sensor circle and route: what every frame shows.
render::FrameScene base_frame_scene(const Scenario& sc, const RoadNetwork& net, const std::vector<char>& visible,
                                    const EgoPath& ego, int k, double sensor_range_m);
void write_step_frame(const std::string& out_dir, const Scenario& sc, const RoadNetwork& net,
                      const GridEngine& eng, const EgoPath& ego, int k, const StepResult& r);
// The same in two parts, so callers can add layers (phantoms, trajectories)
// before writing: the scene of step k, and DIR/frames/step_NNNN.png of it.
render::FrameScene grid_frame_scene(const Scenario& sc, const RoadNetwork& net, const GridEngine& eng,
                                    const EgoPath& ego, int k, const StepResult& r);
void write_scene_frame(const std::string& out_dir, int step, const render::FrameScene& f);
#endif

}  // namespace umbra::cli
