// The stages of a picture one at a time, for measuring where its time goes (bench/bench_render): an abstract
// Scene (render_scene.h) drawn offscreen into RGBA pixels, then encoded. render.h's functions chain the same
// stages; nothing here is needed to make pictures.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "crashsim/render_scene.h"

namespace crashsim::render {

class Canvas;
class VideoWriter;

// An offscreen OSMesa context of one size, as the stills and videos draw in (throws std::runtime_error).
class Raster {
 public:
  Raster(int width_px, int height_px, int msaa_samples);
  ~Raster();
  Raster(const Raster&) = delete;
  Raster& operator=(const Raster&) = delete;
  // RGBA, rows top to bottom; valid until the next draw.
  const std::vector<std::uint8_t>& draw(const Scene& scene);
  const std::vector<std::uint8_t>& draw3d(const Scene3D& scene);

 private:
  std::unique_ptr<Canvas> canvas_;
};

// The PNG file's bytes (as the stills write them, without provenance), and the same written to `path`.
std::string png_bytes(const std::vector<std::uint8_t>& rgba, int width_px, int height_px, int dpi);
void save_png(const std::string& path, const std::vector<std::uint8_t>& rgba, int width_px, int height_px, int dpi);

// An H.264 MP4 written frame by frame, as render_video encodes (finish() completes the file).
class Mp4Stream {
 public:
  Mp4Stream(const std::string& path, int width_px, int height_px, int fps);
  ~Mp4Stream();
  Mp4Stream(const Mp4Stream&) = delete;
  Mp4Stream& operator=(const Mp4Stream&) = delete;
  void add_frame(const std::vector<std::uint8_t>& rgba);  // width * height * 4 bytes, rows top to bottom
  void finish();

 private:
  std::unique_ptr<VideoWriter> writer_;
};

}  // namespace crashsim::render
