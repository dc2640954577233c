// Either engine variant behind one face, so `umbra run` and `umbra compare`
// drive the grid and the polygon variant the same way.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "umbra/grid_engine.hpp"
#include "umbra/polygon_engine.hpp"
#include "umbra/road_network.hpp"
#include "umbra/scenario.hpp"

namespace umbra::cli {

struct EgoPath;

class VariantEngine {
 public:
  // variant: "grid" or "polygon" (anything else throws UsageError).
  VariantEngine(const std::string& variant, const RoadNetwork& net, const EngineConfig& cfg, double dt_s,
                const std::string& file);
  const std::string& variant() const { return variant_; }
  StepResult step(int step, const EgoState& ego, const Occluders& occ, const Occluders& targets) {
    return grid_ ? grid_->step(step, ego, occ, targets) : poly_->step(step, ego, occ, targets);
  }
  void set_static_segments(const std::vector<std::array<Vec2, 2>>& segments);
  void set_obstacle_capacity(std::size_t n);
  Vec2 origin() const { return grid_ ? grid_->origin() : poly_->origin(); }
  // Grid cells; 0 for the polygon variant.
  std::size_t cell_count() const { return grid_ ? grid_->cell_count() : 0; }
  double road_area_m2() const { return grid_ ? grid_->road_area_m2() : poly_->road_area_m2(); }
  const std::vector<char>& visible_obstacle() const { return grid_ ? grid_->visible_obstacle() : poly_->visible_obstacle(); }
  const EngineConfig& config() const { return grid_ ? grid_->config() : poly_->config(); }
  const GridEngine* grid() const { return grid_.get(); }
  const PolygonEngine* polygon() const { return poly_.get(); }

 private:
  std::string variant_;
  std::unique_ptr<GridEngine> grid_;
  std::unique_ptr<PolygonEngine> poly_;
};

// Throws UsageError unless v is "grid" or "polygon".
void check_variant(const std::string& v);

void scenario_occluders(const Scenario& sc, int step, const VariantEngine& eng, bool bicycles_occlude,
                        Occluders& out, Occluders& targets);

// The grid's visible cells as polygons (world frame): per lanelet row, each
// run of consecutive visible cells is one quadrilateral (cells of a row share
// their two rungs), and runs with the same columns in consecutive rows merge
// into one polygon along the lanelet. Their union is the visible cell area.
std::vector<std::vector<Vec2>> visible_cell_polygons(const GridEngine& eng);

#ifdef UMBRA_HAVE_RENDER
void write_step_frame(const std::string& out_dir, const Scenario& sc, const RoadNetwork& net,
                      const VariantEngine& eng, const EgoPath& ego, int k, const StepResult& r);
#endif

}  // namespace umbra::cli
