// The animation: a static background uploaded once, the moving part drawn per frame at exact times.
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "assets.h"
#include "crashsim/render.h"
#include "crashsim/render_scene.h"
#include "encode/files.h"
#include "encode/video.h"
#include "gl/canvas.h"

namespace crashsim {
namespace {

// The frames of one view: its own size, canvas and static layer; frame(t) is the picture at time t.
struct Frames {
  int w, h;
  bool follow, perspective;
  std::vector<render::Vertex3> car;  // body mesh for the perspective view
  render::View bg_view;  // the static layer's view (the frame's when fixed, a larger area when following)
  render::Color bg_color;
  render::Canvas canvas;
  Frames(const SceneInput& in, int width, int height, bool follow_vehicle, bool chase, int msaa)
      : w(width), h(height), follow(follow_vehicle), perspective(chase), canvas(width, height, msaa) {
    if (perspective) {
      car = render::load_car_model(render::asset_dir() + "/models/car.obj");
      return;
    }
    int bw = w, bh = h;
    bg_view = render::video_view(in, w, h, follow, 0);
    if (follow) bg_view = render::follow_background_view(in, bg_view.px_per_m, 8192, bw, bh);
    const render::Scene bg = render::build_video_background(in, bg_view, bw, bh, !follow);
    bg_color = bg.background;
    canvas.set_static(bg);
  }
  const std::vector<std::uint8_t>& frame(const SceneInput& in, double t) {
    if (perspective) {
      render::Scene caption;
      caption.width_px = w, caption.height_px = h;
      render::add_caption(caption, in, t, h);
      return canvas.draw3d(render::build_chase_scene(in, car, t), &caption);
    }
    const render::View v = follow ? render::video_view(in, w, h, true, t) : bg_view;
    const render::Scene fg = render::build_video_frame(in, v, t, w, h, follow);
    // Same scale in both views: the static layer moves by where one world point lands in each.
    const render::Px a = v.to_px({0, 0}), b = bg_view.to_px({0, 0});
    return canvas.draw(bg_color, {a.x - b.x, a.y - b.y}, &fg);
  }
};

// One output stream (MP4 or GIF): its frames at its rate into its encoder.
struct Track {
  Frames frames;
  render::VideoWriter writer;
  Track(const SceneInput& in, render::VideoWriter::Kind kind, const std::string& path, int width, int height,
        int rate, bool follow_vehicle, bool chase, int msaa)
      : frames(in, width, height, follow_vehicle, chase, msaa),
        writer(kind, path, width, height, rate, render::provenance(in)) {}
  void frame(const SceneInput& in, double t) { writer.add_frame(frames.frame(in, t)); }
};

int samples(const VideoOptions& opt) { return opt.perspective ? opt.chase_msaa_samples : opt.msaa_samples; }

}  // namespace

void render_video(const SceneInput& in, const VideoOptions& opt, const std::string& mp4_path,
                  const std::string& gif_path) {
  if (in.vehicles.empty() || in.vehicles.front().samples.empty())
    throw std::runtime_error("render_video: the run has no samples");
  double t_end = 0;
  for (const SceneVehicle& veh : in.vehicles)
    if (!veh.samples.empty()) t_end = std::max(t_end, veh.samples.back().t_s);
  std::unique_ptr<Track> mp4, gif;
  if (!mp4_path.empty())
    mp4 = std::make_unique<Track>(in, render::VideoWriter::Kind::mp4, mp4_path, opt.width_px, opt.height_px, opt.fps,
                                  opt.follow, opt.perspective, samples(opt));
  if (!gif_path.empty()) {
    const int gh = static_cast<int>(std::lround(static_cast<double>(opt.gif_width_px) * opt.height_px / opt.width_px));
    gif = std::make_unique<Track>(in, render::VideoWriter::Kind::gif, gif_path, opt.gif_width_px, gh,
                                  opt.gif_fps, opt.follow, opt.perspective, samples(opt));
  }
  // Frame k of a stream shows t = k / fps exactly; both streams advance in time order.
  const long n_mp4 = mp4 ? static_cast<long>(std::floor(t_end * opt.fps + 1e-9)) + 1 : 0;
  const long n_gif = gif ? static_cast<long>(std::floor(t_end * opt.gif_fps + 1e-9)) + 1 : 0;
  long k = 0, j = 0;
  while (k < n_mp4 || j < n_gif) {
    const double tk = k < n_mp4 ? static_cast<double>(k) / opt.fps : 1e300;
    const double tj = j < n_gif ? static_cast<double>(j) / opt.gif_fps : 1e300;
    if (tk <= tj) mp4->frame(in, tk), ++k;
    else gif->frame(in, tj), ++j;
    if (opt.progress) opt.progress(static_cast<double>(k + j) / static_cast<double>(n_mp4 + n_gif));
  }
  if (mp4) mp4->writer.finish();
  if (gif) gif->writer.finish();
}

void render_video_frame_png(const SceneInput& in, const VideoOptions& opt, double t_s, int dpi,
                            const std::string& png_path) {
  if (in.vehicles.empty() || in.vehicles.front().samples.empty())
    throw std::runtime_error("render_video_frame_png: no samples");
  Frames f(in, opt.width_px, opt.height_px, opt.follow, opt.perspective, samples(opt));
  render::write_png(png_path, f.frame(in, t_s), opt.width_px, opt.height_px, dpi, render::provenance(in));
}

}  // namespace crashsim
