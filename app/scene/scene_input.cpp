#include "scene/scene_input.h"

#include <filesystem>

#include "scene/event_text.h"

namespace crashsim {
namespace {

// Vehicle k of a run as the pictures draw it: its parameters' shape and mass, and what it did.
SceneVehicle scene_vehicle(const VehicleParams& v, std::string name, const std::vector<Sample>& samples,
                           const std::vector<Event>& events, int k) {
  SceneVehicle out;
  out.name = std::move(name);
  out.contour_m = v.contour_m;
  out.wheel_pos_m[kFL] = Vec2(v.cg_to_front_axle_m, 0.5 * v.track_m[0]);
  out.wheel_pos_m[kFR] = Vec2(v.cg_to_front_axle_m, -0.5 * v.track_m[0]);
  out.wheel_pos_m[kRL] = Vec2(-v.cg_to_rear_axle_m, 0.5 * v.track_m[1]);
  out.wheel_pos_m[kRR] = Vec2(-v.cg_to_rear_axle_m, -0.5 * v.track_m[1]);
  out.wheel_radius_m = v.wheel_radius_m;
  out.mass_kg = v.total_mass_kg();
  out.samples = samples;
  for (const Event& e : events)
    out.events.push_back({e.t_s, event_kind_name(e.kind), event_label(e), e.x_m, e.y_m, e.yaw_rad});
  out.colour = vehicle_colour(k);
  return out;
}

}  // namespace

SceneInput scene_input(const Model& m, const Results& r) {
  SceneInput in;
  in.title = m.name;
  in.case_name = std::filesystem::path(m.case_path).filename().string();
  in.tool_version = std::string("crashsim ") + CRASHSIM_VERSION;
  in.case_sha256 = m.case_sha256;
  in.end_reason = r.end_reason;
  for (size_t k = 0; k < r.vehicles.size(); ++k) {
    const VehicleResults& v = r.vehicles[k];
    in.vehicles.push_back(scene_vehicle(m.vehicles[k].params(), v.name, v.samples, v.events, static_cast<int>(k)));
  }
  for (const Collision& c : r.collisions)
    in.collisions.push_back({c.t_s, c.point_m, c.vehicles, c.v_pre_mps, c.v_post_mps});
  in.road_nodes = m.road->nodes();
  in.road_triangles = m.road->triangles();
  in.surface_names = m.road->surface_names();
  in.markings = m.road->markings();
  in.bump_outlines_m = m.road->bump_outlines();
  in.guardrails = m.guardrails;
  in.off_road_surface = m.road->off_road_surface();
  return in;
}

}  // namespace crashsim
