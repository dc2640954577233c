// The occlusion model a command runs: --variant grid (GridOcclusion, the
// default) or polygon (PolygonOcclusion).
#pragma once

#include <memory>
#include <string>

#include "umbra/occlusion_model.hpp"

namespace umbra::cli {

// variant: "grid" or "polygon" (anything else throws UsageError).
std::unique_ptr<OcclusionModel> make_model(const std::string& variant, const RoadNetwork& net, const EngineConfig& cfg,
                                           double dt_s, const std::string& file);

}  // namespace umbra::cli
