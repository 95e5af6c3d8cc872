// render_stages.h: the GL canvas and the encoders behind a public face, for benchmarks.
#include "crashsim/render_stages.h"

#include "encode/files.h"
#include "encode/video.h"
#include "gl/canvas.h"

namespace crashsim::render {

Raster::Raster(int width_px, int height_px, int msaa_samples)
    : canvas_(std::make_unique<Canvas>(width_px, height_px, msaa_samples)) {}
Raster::~Raster() = default;
const std::vector<std::uint8_t>& Raster::draw(const Scene& scene) { return canvas_->draw(scene); }
const std::vector<std::uint8_t>& Raster::draw3d(const Scene3D& scene) { return canvas_->draw3d(scene, nullptr); }

std::string png_bytes(const std::vector<std::uint8_t>& rgba, int width_px, int height_px, int dpi) {
  return encode_png(rgba, width_px, height_px, dpi);
}
void save_png(const std::string& path, const std::vector<std::uint8_t>& rgba, int width_px, int height_px, int dpi) {
  write_png(path, rgba, width_px, height_px, dpi);
}

Mp4Stream::Mp4Stream(const std::string& path, int width_px, int height_px, int fps)
    : writer_(std::make_unique<VideoWriter>(VideoWriter::Kind::mp4, path, width_px, height_px, fps)) {}
Mp4Stream::~Mp4Stream() = default;
void Mp4Stream::add_frame(const std::vector<std::uint8_t>& rgba) { writer_->add_frame(rgba); }
void Mp4Stream::finish() { writer_->finish(); }

}  // namespace crashsim::render
