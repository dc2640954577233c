#include "models.hpp"

#include "options.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/polygon_occlusion.hpp"

namespace umbra::cli {

std::unique_ptr<OcclusionModel> make_model(const std::string& variant, const RoadNetwork& net, const EngineConfig& cfg,
                                           double dt_s, const std::string& file) {
  check_variant(variant);
  if (variant == "grid") return std::make_unique<GridOcclusion>(net, cfg, dt_s, file);
  return std::make_unique<PolygonOcclusion>(net, cfg, dt_s, file);
}

}  // namespace umbra::cli
