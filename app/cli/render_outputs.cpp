#include "cli/render_outputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <chrono>

#include "cli/output_dir.h"
#include "cli/outputs.h"
#include "cli/progress.h"
#include "crashsim/render.h"

namespace crashsim::cli {

namespace {

std::string fmt_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

namespace {

// The video frame a report shows for it: the first at or after the first impact, else the last (the end of the run).
double poster_time_s(const VehicleResults& r, int fps) {
  const double last = std::floor(r.samples.back().t_s * fps + 1e-9) / fps;
  for (const Event& e : r.events)
    if (e.kind == EventKind::impact_start) return std::min(last, std::ceil(e.t_s * fps - 1e-9) / fps);
  return last;
}

}  // namespace

std::vector<std::string> write_pictures(const Model& m, const Results& r, const std::string& dir,
                                        const PictureOptions& o) {
  std::vector<std::string> written;
  if (!o.images && !o.video && o.chase_still_t_s < 0) return written;
  const SceneInput in = scene_input(m, r);
  if (o.images) {
    ImageOptions img;
    img.width_px = o.width_px, img.height_px = o.height_px, img.dpi = o.dpi;
    render_top_view_png(in, img, dir + "/trajectory.png");
    written.push_back(dir + "/trajectory.png");
    for (const auto& f : render_charts({&in}, dir + "/charts", img)) written.push_back(dir + "/charts/" + f);
    if (!in.collisions.empty()) {
      render_momentum_png(in, img, dir + "/momentum.png");
      written.push_back(dir + "/momentum.png");
      written.push_back(dir + "/momentum.svg");
    }
  }
  if (o.chase_still_t_s >= 0) {
    ImageOptions img;
    img.width_px = o.width_px, img.height_px = o.height_px, img.dpi = o.dpi;
    render_chase_view_png(in, img, o.chase_still_t_s, dir + "/chase.png");
    written.push_back(dir + "/chase.png");
  }
  if (o.video) {
    Progress bar("encoding");
    VideoOptions vid;
    vid.follow = o.camera == PictureOptions::Camera::follow;
    vid.perspective = o.camera == PictureOptions::Camera::chase;
    vid.progress = [&](double f) { bar.update(f); };
    render_video(in, vid, dir + "/animation.mp4", dir + "/animation.gif");
    written.push_back(dir + "/animation.mp4");
    written.push_back(dir + "/animation.gif");
    render_video_frame_png(in, vid, poster_time_s(r.vehicles.front(), vid.fps), o.dpi, dir + "/animation-poster.png");
    written.push_back(dir + "/animation-poster.png");
  }
  return written;
}

std::vector<std::string> write_run(const Model& m, const Results& r, const std::string& case_bytes, OutputDir& out,
                                   const std::string& sub, const PictureOptions& o, RunInfo info) {
  const auto t0 = std::chrono::steady_clock::now();
  out.write(sub + "case.json", case_bytes);
  for (size_t k = 0; k < r.vehicles.size(); ++k) out.write(sub + timeseries_file(k), timeseries_csv(r.vehicles[k]));
  out.write(sub + "summary.json", summary_json(m, r));
  std::string dir = out.path(sub);
  if (dir.back() == '/') dir.pop_back();  // pictures name their files dir + "/..."
  const std::vector<std::string> pictures = write_pictures(m, r, dir, o);
  info.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.write(sub + "run-info.json", run_info_json(info));
  return pictures;
}

namespace {

EvidenceOverlay overlay(const Evidence& e, const EvidenceResidual& r) {
  EvidenceOverlay o;
  o.kind = static_cast<EvidenceOverlay::Kind>(static_cast<int>(e.kind));
  o.label = e.label;
  o.vehicle = e.vehicle_index;
  o.has_heading = e.has_heading;
  o.heading_rad = e.heading_rad;
  o.measured_m = e.kind == EvidenceKind::mark ? e.points_m : std::vector<Vec2>{e.point_m};
  // A speed item has no measured place: its marker is where the run was at the item's time.
  if (e.kind == EvidenceKind::speed) o.measured_m = r.simulated_m;
  else o.simulated_m = r.simulated_m;
  return o;
}

}  // namespace

std::vector<std::string> write_reconstruction_pictures(const Model& m, const Results& r, const StudySpec& spec,
                                                       const Reconstruction& rec, const std::string& dir,
                                                       const PictureOptions& o) {
  std::vector<std::string> written;
  if (!o.images) return written;
  SceneInput in = scene_input(m, r);
  in.title = m.name + " \u2014 fitted run, objective " + fmt_number(rec.objective);
  for (size_t i = 0; i < spec.evidence.size(); ++i) in.evidence.push_back(overlay(spec.evidence[i], rec.residuals[i]));
  ImageOptions img;
  img.width_px = o.width_px, img.height_px = o.height_px, img.dpi = o.dpi;
  render_top_view_png(in, img, dir + "/evidence.png");
  written.push_back(dir + "/evidence.png");
  for (size_t k = 0; k < rec.unknowns.size(); ++k) {
    const FittedUnknown& f = rec.unknowns[k];
    ProfileChart c;
    c.title = f.unknown.pointer;
    c.x_label = f.unknown.pointer + " (case file units)";
    for (const ProfilePoint& p : f.profile) c.values.push_back(p.value), c.objectives.push_back(p.objective);
    c.fitted = f.value, c.low = f.low, c.high = f.high, c.minimum = rec.objective, c.determined = f.determined;
    const std::string png = dir + "/profile_" + std::to_string(k) + ".png";
    render_profile_png(in, c, img, png);
    written.push_back(png);
  }
  return written;
}

}  // namespace crashsim::cli
