// Draws abstract scenes in an offscreen OSMesa core-profile context, MSAA, read back as RGBA.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "crashsim/render_scene.h"

namespace crashsim::render {

struct Vertex {
  float x, y, u, v;  // u < 0: solid colour, else the glyph atlas alpha at (u, v)
  float r, g, b, a;
};

class GlyphAtlas;

// FXAA-style edge antialiasing of an RGBA image (rows top to bottom) in place: the 3-D view drawn without
// multisampling.
void antialias_edges(std::vector<std::uint8_t>& rgba, int width_px, int height_px);

// Camera matrix of a 3-D scene for a w x h image (image row 0 at the framebuffer's bottom).
Eigen::Matrix4f view_projection(const Scene3D& scene, int width_px, int height_px);

// Turns a scene into triangles; text uses (and grows) the atlas. item_ends (optional) receives the
// vertex count after each item.
void tessellate(const Scene& scene, GlyphAtlas& atlas, std::vector<Vertex>& out, std::vector<std::size_t>* item_ends);

class Canvas {
 public:
  Canvas(int width_px, int height_px, int msaa_samples);  // throws std::runtime_error
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  // Renders `scene` once (antialiased) at the scene's own size, which may exceed the canvas, and keeps
  // the pixels: the static layer of later frames.
  void set_static(const Scene& scene);
  // Fills with `background`, copies the static layer with its top-left corner at static_at (rounded to
  // whole pixels), composites `overlay` (may be null; only the rectangles it covers are rasterised) and
  // returns the pixels: RGBA, rows top to bottom.
  const std::vector<std::uint8_t>& draw(Color background, Px static_at, const Scene* overlay);
  // The 3-D view (depth-tested, lit), then `overlay` (may be null) composited on top.
  const std::vector<std::uint8_t>& draw3d(const Scene3D& scene, const Scene* overlay);
  // One scene alone, whole frame (stills).
  const std::vector<std::uint8_t>& draw(const Scene& scene);

  // Starts a new glyph atlas: text then packs (and so samples) exactly as on a new canvas.
  void reset_text();

  int width() const { return w_; }
  int height() const { return h_; }

 private:
  struct Gl;
  std::unique_ptr<Gl> gl_;
  std::unique_ptr<GlyphAtlas> atlas_;
  int w_, h_;
  void render(const std::vector<Vertex>& verts, Px offset, Color clear, const int* area);
  void composite(const Scene& overlay);  // only the rectangles the overlay covers are rasterised
  void init_3d();
  std::vector<Vertex> static_verts_, dynamic_verts_;
  std::vector<std::size_t> item_ends_;
  std::vector<std::uint8_t> static_px_;
  int static_w_ = 0, static_h_ = 0;
  bool has_static_ = false;
  std::vector<std::uint8_t> pixels_;
};

// A canvas for stills, kept per thread and reused while the size and sampling stay the same: a run's top view,
// charts and momentum diagram share one OSMesa context and its compiled shaders (creating them costs more than
// drawing a picture). Every draw(scene) clears and redraws the whole frame and the glyph atlas starts anew on
// each call here, so reuse changes no pixel.
Canvas& still_canvas(int width_px, int height_px, int msaa_samples);

}  // namespace crashsim::render
