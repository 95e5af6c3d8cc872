// Render tests: scene structure and scale against the fixture's metre coordinates, raster fidelity,
// golden images (CRASHSIM_UPDATE_GOLDEN=1 rewrites them), video frame count and duration read back.
#include <doctest/doctest.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}
#include <stb/stb_image.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include "crashsim/render.h"
#include "crashsim/render_scene.h"
#include "../render/encode/files.h"
#include "../render/gl/canvas.h"
#include "../render/scene/draw_util.h"
#include "../render/text/font.h"
#include "render_fixture.h"

using namespace crashsim;
using namespace crashsim::render;

namespace {

const std::string kOut = std::string(CRASHSIM_BINARY_DIR) + "/test_render_out";

std::string out_path(const std::string& name) {
  std::filesystem::create_directories(kOut);
  return kOut + "/" + name;
}

struct Image {
  int w = 0, h = 0;
  std::vector<std::uint8_t> px;
  const std::uint8_t* at(double x, double y) const {
    const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
    REQUIRE(ix >= 0);
    REQUIRE(iy >= 0);
    REQUIRE(ix < w);
    REQUIRE(iy < h);
    return &px[(static_cast<std::size_t>(iy) * w + ix) * 4];
  }
};

Image raster(const Scene& sc) {
  Canvas c(sc.width_px, sc.height_px, 4);
  return {sc.width_px, sc.height_px, c.draw(sc)};
}

// Colour distance in 0..255 units (max over channels).
int dist(const std::uint8_t* p, Color c) {
  return std::max({std::abs(p[0] - static_cast<int>(std::lround(c.r * 255))),
                   std::abs(p[1] - static_cast<int>(std::lround(c.g * 255))),
                   std::abs(p[2] - static_cast<int>(std::lround(c.b * 255)))});
}

// Golden comparison robust to rasteriser differences: a pixel differs when a channel is off by more
// than 40/255; at most 0.5 % of the pixels may differ. On failure a diff image goes to the build dir.
void check_golden(const std::string& name, const std::vector<std::uint8_t>& rgba, int w, int h) {
  const std::string golden = std::string(CRASHSIM_SOURCE_DIR) + "/tests/golden/" + name + ".png";
  const char* update = std::getenv("CRASHSIM_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    write_png(golden, rgba, w, h, 96);
    MESSAGE("updated golden " << golden);
    return;
  }
  int gw = 0, gh = 0, gn = 0;
  unsigned char* g = stbi_load(golden.c_str(), &gw, &gh, &gn, 4);
  REQUIRE_MESSAGE(g != nullptr, "missing golden " << golden << " (run with CRASHSIM_UPDATE_GOLDEN=1)");
  REQUIRE(gw == w);
  REQUIRE(gh == h);
  std::vector<std::uint8_t> diff(rgba.size());
  long differing = 0;
  for (std::size_t i = 0; i < rgba.size(); i += 4) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(rgba[i + c] - g[i + c]));
    const bool bad = d > 40;
    differing += bad;
    diff[i] = bad ? 255 : rgba[i] / 4;
    diff[i + 1] = bad ? 0 : rgba[i + 1] / 4;
    diff[i + 2] = bad ? 0 : rgba[i + 2] / 4;
    diff[i + 3] = 255;
  }
  stbi_image_free(g);
  const double share = static_cast<double>(differing) / (static_cast<double>(w) * h);
  if (share > 0.005) {
    write_png(out_path(name + "_actual.png"), rgba, w, h, 96);
    write_png(out_path(name + "_diff.png"), diff, w, h, 96);
  }
  CHECK_MESSAGE(share <= 0.005, name << ": " << share * 100 << " % of pixels differ; see " << kOut);
}

struct VideoInfo {
  long frames = 0;
  double duration_s = 0, fps = 0;
  int w = 0, h = 0;
  std::string codec, comment;  // comment: the container's "comment" metadata as the demuxer reads it
};

// Decoded frame as RGBA (for looking at it and for pixel checks).
std::vector<std::uint8_t> to_rgba(const AVFrame* f) {
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(f->width) * f->height * 4);
  SwsContext* sws = sws_getContext(f->width, f->height, static_cast<AVPixelFormat>(f->format), f->width, f->height,
                                   AV_PIX_FMT_RGBA, SWS_BILINEAR, nullptr, nullptr, nullptr);
  std::uint8_t* dst[1] = {rgba.data()};
  const int stride[1] = {f->width * 4};
  sws_scale(sws, f->data, f->linesize, 0, f->height, dst, stride);
  sws_freeContext(sws);
  return rgba;
}

// Counts decoded frames and reads the container's duration with libavformat; frame `keep` is
// written next to the video as PNG.
VideoInfo probe(const std::string& path, long keep = -1) {
  VideoInfo vi;
  AVFormatContext* fmt = nullptr;
  REQUIRE(avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) == 0);
  REQUIRE(avformat_find_stream_info(fmt, nullptr) >= 0);
  const int si = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  REQUIRE(si >= 0);
  AVStream* st = fmt->streams[si];
  const AVCodec* dec = avcodec_find_decoder(st->codecpar->codec_id);
  AVCodecContext* ctx = avcodec_alloc_context3(dec);
  avcodec_parameters_to_context(ctx, st->codecpar);
  REQUIRE(avcodec_open2(ctx, dec, nullptr) == 0);
  vi.codec = dec->name;
  vi.w = st->codecpar->width, vi.h = st->codecpar->height;
  vi.fps = av_q2d(st->avg_frame_rate);
  vi.duration_s = fmt->duration / static_cast<double>(AV_TIME_BASE);
  if (const AVDictionaryEntry* c = av_dict_get(fmt->metadata, "comment", nullptr, 0)) vi.comment = c->value;
  AVPacket* pkt = av_packet_alloc();
  AVFrame* fr = av_frame_alloc();
  auto receive = [&] {
    while (avcodec_receive_frame(ctx, fr) == 0) {
      if (vi.frames == keep) write_png(path + ".frame" + std::to_string(keep) + ".png", to_rgba(fr), fr->width, fr->height, 96);
      ++vi.frames;
    }
  };
  while (av_read_frame(fmt, pkt) >= 0) {
    if (pkt->stream_index == si) avcodec_send_packet(ctx, pkt), receive();
    av_packet_unref(pkt);
  }
  avcodec_send_packet(ctx, nullptr);
  receive();
  av_frame_free(&fr);
  av_packet_free(&pkt);
  avcodec_free_context(&ctx);
  avformat_close_input(&fmt);
  return vi;
}

}  // namespace

TEST_CASE("interpolate: linear between samples, yaw the short way round, clamped at the ends") {
  std::vector<Sample> ss(2);
  ss[0].t_s = 1.0, ss[0].x_m = 10, ss[0].yaw_rad = 3.0, ss[0].w[kRR].slip = -0.2;
  ss[1].t_s = 1.1, ss[1].x_m = 12, ss[1].yaw_rad = -3.0, ss[1].w[kRR].slip = -1.0;
  const Sample m = interpolate(ss, 1.025);
  CHECK(m.t_s == doctest::Approx(1.025));
  CHECK(m.x_m == doctest::Approx(10.5));
  CHECK(m.w[kRR].slip == doctest::Approx(-0.4));
  // 3.0 -> -3.0 rad is a +0.283 rad turn through pi, not -6 rad: a quarter of it is 3.0708.
  CHECK(m.yaw_rad == doctest::Approx(3.0 + 0.25 * (2 * kPi - 6.0)));
  CHECK(interpolate(ss, 0.0).x_m == 10);
  CHECK(interpolate(ss, 5.0).x_m == 12);
}

TEST_CASE("triangulate: a concave L-shape is covered exactly once") {
  const std::vector<Px> L = {{0, 0}, {4, 0}, {4, 1}, {1, 1}, {1, 3}, {0, 3}};  // area 4 + 2 = 6
  const auto tris = triangulate(L);
  CHECK(tris.size() == 4);
  double area = 0;
  for (const auto& t : tris) {
    const Px a = L[t[0]], b = L[t[1]], c = L[t[2]];
    area += std::abs((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y)) / 2;
  }
  CHECK(area == doctest::Approx(6.0));
}

TEST_CASE("top view scale: the road's metre edges land on the predicted pixels") {
  auto run = fixture::make_run();
  ImageOptions o;  // 1920x1080
  o.fit_road = true;
  const View v = top_view_layout(run->in, o.width_px, o.height_px, o.fit_road).map;
  // Hand layout: map 1920-70-25 = 1825 px wide, 1080-95-80 = 905 high; road + rail box x 0..80,
  // y -5..5 plus 1 m margin -> 82 m x 12 m: the width limits, 1825/82 px per metre.
  CHECK(v.px_per_m == doctest::Approx(1825.0 / 82.0));
  CHECK(v.to_px({40, 0}).x == doctest::Approx(70 + 1825 / 2.0));
  CHECK(v.to_px({0, 1}).y < v.to_px({0, 0}).y);  // y (left) points up the picture

  const Image img = raster(build_top_view(run->in, o));
  const Color gravel = surface_color("gravel", 1), ice = surface_color("ice", 2), asphalt = surface_color("dry_asphalt", 0);
  CHECK(dist(img.at(v.to_px({52.5, -2.5}).x, v.to_px({52.5, -2.5}).y), ice) < 12);
  CHECK(dist(img.at(v.to_px({22.5, 1.5}).x, v.to_px({22.5, 1.5}).y), asphalt) < 12);
  CHECK(dist(img.at(v.to_px({72.5, -4.3}).x, v.to_px({72.5, -4.3}).y), gravel) < 12);
  // Scan down a column at x = 72.5 m: the gravel shoulder ends at y = -5 m, within a pixel of prediction.
  const double px = v.to_px({72.5, 0}).x;
  double edge = -1;
  for (double y = v.to_px({72.5, -4.5}).y; y < v.to_px({72.5, -5.8}).y; y += 1)
    if (dist(img.at(px, y), gravel) > 30) {
      edge = y;
      break;
    }
  CHECK(std::abs(edge - v.to_px({72.5, -5}).y) <= 1.5);
  // The ice patch starts at x = 40 m: scan along y = -2 m.
  double ice_start = -1;
  for (double x = v.to_px({38, 0}).x; x < v.to_px({42, 0}).x; x += 1)
    if (dist(img.at(x, v.to_px({0, -2}).y), ice) < 12) {
      ice_start = x;
      break;
    }
  // Element boundaries split half-way between nodes: 0.25 m before x = 40 on a 0.5 m grid.
  CHECK(std::abs(ice_start - v.to_px({39.75, 0}).x) <= 1.5);
}

TEST_CASE("top view: a vehicle turned 90 degrees points up the picture, outline on predicted pixels") {
  auto run = fixture::make_run();
  Sample s;
  s.x_m = 20, s.y_m = 0, s.yaw_rad = kPi / 2;
  run->in.vehicles[0].samples = {s};
  run->in.vehicles[0].events.clear();
  ImageOptions o;
  o.width_px = 960, o.height_px = 540;
  const View v = top_view_layout(run->in, o.width_px, o.height_px, false).map;
  const Image img = raster(build_top_view(run->in, o));
  const Color blue{0.10f, 0.30f, 0.70f, 1};
  // Body frame front (2.2, 0) at yaw 90 degrees is world (20, 2.2): above the CG in the picture.
  const Px front = v.to_px({20, 2.2}), cg = v.to_px({20, 0});
  CHECK(front.y < cg.y);
  CHECK(std::abs(front.x - cg.x) < 1e-9);
  // The outline stroke is 1.6 px wide (scale 0.5 -> 0.8 px): look within a pixel of the edge.
  int best = 255;
  for (double dy = -1; dy <= 1; dy += 0.5) best = std::min(best, dist(img.at(front.x, front.y + dy), blue));
  CHECK(best < 90);
  // The left flank, body (0, 0.86) -> world (19.14, 0): outline there, road 6 px further out.
  const Px flank = v.to_px({20 - 0.86, 0});
  best = 255;
  for (double dx = -1; dx <= 1; dx += 0.5) best = std::min(best, dist(img.at(flank.x + dx, flank.y), blue));
  CHECK(best < 90);
  CHECK(dist(img.at(flank.x - 6, flank.y), surface_color("dry_asphalt", 0)) < 20);
}

TEST_CASE("clipped_length: the part of a segment inside a box") {
  const Box b{2, -1, 5, 1};
  CHECK(clipped_length({0, 0}, {10, 0}, b) == doctest::Approx(3.0));
  CHECK(clipped_length({3, 0}, {4, 0}, b) == doctest::Approx(1.0));           // wholly inside
  CHECK(clipped_length({0, 0}, {10, 10}, {0, 0, 5, 5}) == doctest::Approx(5 * std::sqrt(2.0)));
  CHECK(clipped_length({0, 2}, {10, 2}, b) == 0);                             // parallel, above
  CHECK(clipped_length({0, 0}, {1.9, 0}, b) == 0);                            // stops short
  CHECK(clipped_length({0, 3}, {6, -3}, b) == doctest::Approx(2 * std::sqrt(2.0)));  // corner to corner of y
}

namespace {
const Text* find_text(const Scene& sc, const std::string& s) {
  for (const Item& it : sc.items)
    if (const auto* t = std::get_if<Text>(&it); t && t->utf8 == s) return t;
  return nullptr;
}
bool inside(const Box& b, Px p) { return p.x >= b.x0 && p.x <= b.x1 && p.y >= b.y0 && p.y <= b.y1; }
}  // namespace

TEST_CASE("top-view legend: a rail across the top-right corner sends it to a free corner, clear of rail and path") {
  auto run = fixture::make_run();  // parapet along y = 5 m, x 0..80 m: through the top of the map
  const TopViewLayout lay = top_view_layout(run->in, 1920, 1080, false);
  const View& v = lay.map;
  const double w = lay.legend.x1 - lay.legend.x0, h = lay.legend.y1 - lay.legend.y0;
  // Map 70..1895 x 95..1000 (hand layout above); the top-right corner box, 12 px in, holds the rail.
  const double rail_y = v.to_px({0, 5}).y, rail_half = 0.5 * std::max(3.0, 0.5 * v.px_per_m);
  REQUIRE(rail_y > 107 - rail_half);
  REQUIRE(rail_y < 107 + h + rail_half);
  REQUIRE(v.to_px({80, 5}).x > 1895 - 12);
  CHECK(lay.where != TopViewLayout::Legend::top_right);
  CHECK(lay.where != TopViewLayout::Legend::beside);  // the bottom corners are free
  CHECK(lay.legend.x0 >= 70 + 12 - 1e-9);
  CHECK(lay.legend.x1 <= 1895 - 12 + 1e-9);
  CHECK(lay.legend.y1 <= 1000 - 12 + 1e-9);
  // Clear of the rail's stroke (a horizontal band from x = 0 to 80 m), of the road mesh edges (y = -5 m,
  // x = 0) and of every CG position.
  const bool beside_rail = lay.legend.x1 < v.to_px({0, 5}).x - rail_half || lay.legend.x0 > v.to_px({80, 5}).x + rail_half;
  CHECK((beside_rail || lay.legend.y0 > rail_y + rail_half || lay.legend.y1 < rail_y - rail_half));
  CHECK((lay.legend.x1 < v.to_px({0, 0}).x || lay.legend.y0 > v.to_px({0, -5}).y || lay.legend.y1 < v.to_px({0, -5}).y));
  for (const Sample& smp : run->results.vehicles[0].samples) CHECK_FALSE(inside(lay.legend, v.to_px({smp.x_m, smp.y_m})));
  // The scene draws it there, at the same size wherever it goes.
  const Scene sc = build_top_view(run->in, ImageOptions{});
  const Text* title = find_text(sc, "Legend");
  REQUIRE(title);
  CHECK(inside(lay.legend, title->at));
  const TopViewLayout road = top_view_layout(run->in, 1920, 1080, true);
  CHECK(road.legend.x1 - road.legend.x0 == doctest::Approx(w));
  CHECK(road.legend.y1 - road.legend.y0 == doctest::Approx(h));
}

TEST_CASE("top-view legend: when rails cross all four corners it goes beside a narrower map") {
  auto run = fixture::make_run();
  Guardrail low;
  low.nodes_m = {Vec3{-40, -11, 0}, Vec3{120, -11, 0}};
  run->in.guardrails[0].nodes_m = {Vec3{-40, 5, 0}, Vec3{120, 5, 0}};
  run->in.guardrails.push_back(low);
  const TopViewLayout lay = top_view_layout(run->in, 1920, 1080, false);
  REQUIRE(lay.where == TopViewLayout::Legend::beside);
  const double w = lay.legend.x1 - lay.legend.x0;
  // The map gives up the legend's width and a 12 px gap: 1825 - w - 12 px, legend right of it, top aligned.
  CHECK(lay.map.vw_px == doctest::Approx(1825 - w - 12));
  CHECK(lay.legend.x0 == doctest::Approx(70 + lay.map.vw_px + 12));
  CHECK(lay.legend.x1 <= 1920 - 25 + 1e-9);
  CHECK(lay.legend.y0 == doctest::Approx(95));
  // The trajectory frame (42 m wide) is width-limited, so the scale drops with the width.
  CHECK(lay.map.px_per_m < top_view_layout(fixture::make_run()->in, 1920, 1080, false).map.px_per_m);
  // Drawn after the white margins, so it shows.
  const Scene sc = build_top_view(run->in, ImageOptions{});
  const Image img = raster(sc);
  write_png(out_path("legend_beside.png"), img.px, img.w, img.h, 150);  // to look at
  const Text* title = find_text(sc, "Legend");
  REQUIRE(title);
  CHECK(title->at.x > 70 + lay.map.vw_px);
  CHECK(dist(img.at(lay.legend.x0 + 0.5, lay.legend.y0 + 0.5 * (lay.legend.y1 - lay.legend.y0)), Color{0.1f, 0.1f, 0.12f, 1}) < 160);
}

TEST_CASE("top view: locked-wheel marks cover exactly the rear wheels' locked interval") {
  auto run = fixture::make_run();
  const Scene sc = build_top_view(run->in, ImageOptions{});
  const View v = top_view_layout(run->in, 1920, 1080, false).map;
  int locked = 0;
  for (const Item& it : sc.items)
    if (const auto* l = std::get_if<Polyline>(&it); l && l->color.a == 0.85f && l->pts.size() > 2) {
      // From the first locked sample (t = 0.81 s) to the first free one (t = 1.30 s), at the rear
      // wheel's contact point: CG + R(yaw) (-1.40, +-0.75).
      const double side = locked++ == 0 ? 0.75 : -0.75;
      auto rear_x = [side](double t) {
        const double yaw = fixture::yaw_at(t);
        return fixture::x_at(t, 7.0) - 1.40 * std::cos(yaw) - side * std::sin(yaw);
      };
      CHECK(v.to_world(l->pts.front()).x() == doctest::Approx(rear_x(0.81)).epsilon(1e-9));
      CHECK(v.to_world(l->pts.back()).x() == doctest::Approx(rear_x(1.30)).epsilon(1e-9));
    }
  CHECK(locked == 2);
}

TEST_CASE("PNG carries the requested dpi") {
  const std::vector<std::uint8_t> px(16 * 16 * 4, 200);
  const std::string png = encode_png(px, 16, 16, 150);
  const auto pos = png.find("pHYs");
  REQUIRE(pos != std::string::npos);
  auto u32 = [&](std::size_t at) {
    return (static_cast<std::uint32_t>(static_cast<unsigned char>(png[at])) << 24) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(png[at + 1])) << 16) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(png[at + 2])) << 8) |
           static_cast<unsigned char>(png[at + 3]);
  };
  CHECK(u32(pos + 4) == 5906);  // 150 / 0.0254 = 5905.5 px per metre
  int w = 0, h = 0, n = 0;
  unsigned char* back = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()),
                                              static_cast<int>(png.size()), &w, &h, &n, 4);
  REQUIRE(back);
  CHECK(w == 16);
  CHECK(back[0] == 200);
  stbi_image_free(back);
}

TEST_CASE("PNG deflate: every pixel decodes back exactly, flat, noisy and run-length content alike") {
  // A picture's mix: flat areas (long runs), repeated row-to-row changes, every byte value (noise), runs of every length, odd sizes.
  for (const auto& [w, h] : {std::pair{1920, 1080}, std::pair{333, 77}, std::pair{1, 1}, std::pair{17, 3}}) {
    CAPTURE(w);
    std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 4, 255);
    std::uint32_t seed = 12345;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        std::uint8_t* p = &px[(static_cast<std::size_t>(y) * w + x) * 4];
        seed = seed * 1664525u + 1013904223u;
        if (y % 7 == 3) p[0] = static_cast<std::uint8_t>(seed >> 24), p[1] = static_cast<std::uint8_t>(seed >> 16);
        if (x % 97 < y % 70) p[2] = static_cast<std::uint8_t>(x + y);  // runs of every length
        if (x > w / 2 && y < h / 3) p[3] = static_cast<std::uint8_t>(x * 3);
      }
    const std::string png = encode_png(px, w, h, 150);
    int bw = 0, bh = 0, n = 0;
    unsigned char* back = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()),
                                                static_cast<int>(png.size()), &bw, &bh, &n, 4);
    REQUIRE(back);
    CHECK(bw == w);
    CHECK(bh == h);
    CHECK(std::equal(px.begin(), px.end(), back));
    stbi_image_free(back);
  }
}

TEST_CASE("golden: top view and a chart at 480x270") {
  auto run = fixture::make_run();
  ImageOptions o;
  o.width_px = 480, o.height_px = 270;
  const Scene top = build_top_view(run->in, o);
  Canvas c(480, 270, 4);
  check_golden("top_view_480", c.draw(top), 480, 270);
  auto wet = fixture::make_run(4.5, "wet asphalt");
  run->in.title = "dry asphalt";
  const auto figs = build_charts({&run->in, &wet->in}, 480, 270);
  REQUIRE(figs.size() == 7);
  CHECK(figs[4].name == "fig15_braking_dynamics");
  check_golden("fig15_480", c.draw(figs[4].scene), 480, 270);
}

namespace {
std::vector<Polyline> marker_lines(const Scene& sc) {  // vertical dashed two-point lines: nothing else is
  std::vector<Polyline> out;
  for (const Item& it : sc.items)
    if (const auto* l = std::get_if<Polyline>(&it); l && l->pts.size() == 2 && l->dash_px > 0 && l->pts[0].x == l->pts[1].x)
      out.push_back(*l);
  return out;
}
}  // namespace

TEST_CASE("chart event markers: a dashed line per event at its time's pixel, labels staggered clear of each other") {
  auto run = fixture::make_run();
  // Brake on at 0.50 s and an ABS start 20 ms later (as in cases/default.json): 12 px apart at this scale.
  run->results.vehicles[0].events.push_back({0.52, EventKind::abs_start, -1, 8.6, -1.75, 0});
  run->in.vehicles[0].events.push_back({0.52, SceneEventKind::abs_start, "ABS start", 8.6, -1.75, 0});
  const auto figs = build_charts({&run->in}, 1920, 1080);
  REQUIRE(figs[3].name == "fig14_braking_force");
  const Scene& sc = figs[3].scene;
  // Hand layout of a one-panel figure at 1920x1080: plot x 20 + 78 = 98 px, width 1880 - 78 - 16 = 1786 px,
  // y from 95 + 34 = 129 px, height (1080 - 95 - 34) - 34 - 52 = 865 px; the time axis 0 .. 2.881 s padded by
  // 3 % and rounded to its 0.2 s step is 0 .. 3 s.
  const auto X = [](double t) { return 98 + t / 3.0 * 1786; };
  const auto lines = marker_lines(sc);
  REQUIRE(lines.size() == run->results.vehicles[0].events.size());
  std::vector<double> got, want;
  for (const auto& l : lines) {
    got.push_back(l.pts[0].x);
    CHECK(l.pts[0].y == doctest::Approx(129));
    CHECK(l.pts[1].y == doctest::Approx(129 + 865));
  }
  for (const Event& e : run->results.vehicles[0].events) want.push_back(X(e.t_s));
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  for (std::size_t i = 0; i < got.size(); ++i) CHECK(got[i] == doctest::Approx(want[i]).epsilon(1e-12));
  // Each event's label starts 2 px right of its line (or ends 2 px left of it); no two label boxes overlap.
  std::vector<Box> boxes;
  for (const SceneEvent& e : run->in.vehicles[0].events) {
    const Text* t = find_text(sc, e.label);
    REQUIRE(t);
    CHECK(t->size_px == 12);
    const double x0 = t->at.x - 3, w = text_width(t->utf8, 12, false) + 6, row_h = 12 * 1.4 - 1;
    boxes.push_back({x0, t->at.y - row_h / 2, x0 + w, t->at.y + row_h / 2});
    CHECK((x0 == doctest::Approx(X(e.t_s) + 2) || x0 + w == doctest::Approx(X(e.t_s) - 2)));
  }
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (std::size_t j = i + 1; j < boxes.size(); ++j) CHECK_FALSE(boxes[i].overlaps(boxes[j]));
  CHECK(std::abs(boxes[0].y0 - boxes[4].y0) >= 12 * 1.4 - 1e-9);  // brake on and ABS start: different rows
}

TEST_CASE("chart event markers on the distance axis: at the CG's x of each event, as the tick labels read") {
  auto run = fixture::make_run();
  const auto figs = build_charts({&run->in}, 1920, 1080);
  REQUIRE(figs[0].name == "fig10_wheel_travel");
  const Scene& sc = figs[0].scene;
  // The x tick labels (centred, hanging below the plot) give the axis as drawn.
  double x10 = -1, x20 = -1;
  for (const Item& it : sc.items)
    if (const auto* t = std::get_if<Text>(&it); t && t->align == Align::center && t->valign == VAlign::top) {
      if (t->utf8 == "10") x10 = t->at.x;
      if (t->utf8 == "20") x20 = t->at.x;
    }
  REQUIRE(x10 > 0);
  REQUIRE(x20 > x10);
  const auto lines = marker_lines(sc);
  REQUIRE(lines.size() == run->results.vehicles[0].events.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const double x_m = run->results.vehicles[0].events[i].x_m;  // fixture: the CG's x at the event's sample
    CHECK(lines[i].pts[0].x == doctest::Approx(x10 + (x_m - 10) * (x20 - x10) / 10).epsilon(1e-9));
  }
  // Two overlaid runs: the events both have at the same time once (brake on 0.5 s, lock 0.8 s, ABS 1.0 s), the
  // rests (2.881 s, 4.204 s) once per run, labelled with the run.
  auto wet = fixture::make_run(4.5, "wet asphalt");
  const auto both = build_charts({&run->in, &wet->in}, 1920, 1080);
  CHECK(marker_lines(both[3].scene).size() == 5);
  CHECK(find_text(both[3].scene, "Brake on"));
  CHECK(find_text(both[3].scene, "Rest \u00b7 wet asphalt"));
  const Image img = raster(both[4].scene);
  write_png(out_path("fig15_events.png"), img.px, img.w, img.h, 150);  // to look at
}

TEST_CASE("public API writes whole files; bad paths throw one-line errors") {
  auto run = fixture::make_run();
  auto wet = fixture::make_run(4.5, "wet asphalt");
  ImageOptions o;
  render_top_view_png(run->in, o, out_path("trajectory.png"));
  int w = 0, h = 0, n = 0;
  REQUIRE(stbi_info(out_path("trajectory.png").c_str(), &w, &h, &n));
  CHECK(w == 1920);
  CHECK(h == 1080);
  const auto files = render_charts({&run->in, &wet->in}, out_path("charts"), o);
  CHECK(files.size() == 14);
  for (const auto& f : files) CHECK(std::filesystem::file_size(out_path("charts/" + f)) > 1000);
  CHECK_THROWS_AS(render_top_view_png(run->in, o, "/nonexistent-dir/x.png"), std::runtime_error);
  o.width_px = 4;
  CHECK_THROWS_AS(render_top_view_png(run->in, o, out_path("tiny.png")), std::runtime_error);
}

TEST_CASE("video: the same run gives the same bytes again, top view and 3-D chase (encoding on its own thread)") {
  auto run = fixture::make_run();
  auto bytes = [](const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  };
  for (const bool chase : {false, true}) {
    CAPTURE(chase);
    VideoOptions o;
    o.width_px = 640, o.height_px = 360, o.fps = 10, o.gif_width_px = 320, o.gif_fps = 10, o.perspective = chase;
    render_video(run->in, o, out_path("same_a.mp4"), out_path("same_a.gif"));
    // The second time the caller is slowed down, so the worker's position relative to it differs.
    o.progress = [](double) { std::this_thread::sleep_for(std::chrono::milliseconds(2)); };
    render_video(run->in, o, out_path("same_b.mp4"), out_path("same_b.gif"));
    const std::string a = bytes(out_path("same_a.mp4"));
    CHECK(a.size() > 1000);
    CHECK(a == bytes(out_path("same_b.mp4")));
    CHECK(bytes(out_path("same_a.gif")) == bytes(out_path("same_b.gif")));
  }
}

TEST_CASE("edge antialiasing: flat areas untouched, a hard diagonal edge gets intermediate shades next to it only") {
  const int w = 64, h = 48;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 4, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (x > y / 3 + 20) std::fill_n(&px[(static_cast<std::size_t>(y) * w + x) * 4], 3, std::uint8_t{0});
  const std::vector<std::uint8_t> before = px;
  antialias_edges(px, w, h);
  int changed = 0, grey = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * w + x) * 4;
      if (std::equal(&px[i], &px[i] + 4, &before[i])) continue;
      ++changed;
      CHECK(std::abs(x - (y / 3 + 20)) <= 2);  // only beside the edge
      CHECK(px[i + 3] == 255);                 // alpha kept
      if (px[i] > 20 && px[i] < 235) ++grey;
    }
  CHECK(changed > h / 2);  // the staircase is smoothed along its length
  CHECK(grey > h / 2);
}

TEST_CASE("video: frame count and duration follow t = k / fps up to the end of the run") {
  auto run = fixture::make_run();  // ends at t = 0.5 + (60/3.6)/7 = 2.881 s
  VideoOptions o;
  o.width_px = 640, o.height_px = 360, o.fps = 30, o.gif_width_px = 320, o.gif_fps = 20;
  double last = -1;
  int calls = 0;
  o.progress = [&](double f) {
    CHECK(f >= last);
    last = f;
    ++calls;
  };
  render_video(run->in, o, out_path("anim.mp4"), out_path("anim.gif"));
  const VideoInfo mp4 = probe(out_path("anim.mp4"), 40);
  CHECK(mp4.frames == 87);  // floor(2.881 * 30) + 1
  CHECK(mp4.duration_s == doctest::Approx(87 / 30.0).epsilon(0.01));
  CHECK(mp4.w == 640);
  CHECK(mp4.codec == "h264");
  const VideoInfo gif = probe(out_path("anim.gif"), 30);
  CHECK(gif.frames == 58);  // floor(2.881 * 20) + 1
  CHECK(gif.duration_s == doctest::Approx(58 / 20.0).epsilon(0.02));
  CHECK(gif.w == 320);
  CHECK(gif.h == 180);
  // Both name the program and the case (the GIF through the comment extension we insert).
  const std::string made_by = "crashsim 0.1.0; case sha256 " + run->in.case_sha256;
  CHECK(mp4.comment == made_by);
  CHECK(gif.comment == made_by);
  CHECK(calls == 87 + 58);
  CHECK(last == doctest::Approx(1.0));
  o.gif_fps = 15;  // 6.67 cs per frame cannot be exact in GIF
  CHECK_THROWS_AS(render_video(run->in, o, "", out_path("bad.gif")), std::runtime_error);
  CHECK_FALSE(std::filesystem::exists(out_path("bad.gif")));
}

TEST_CASE("poster frame: the PNG is the video's frame at that time") {
  auto run = fixture::make_run();
  VideoOptions o;
  o.width_px = 320, o.height_px = 180, o.fps = 30;
  render_video(run->in, o, out_path("poster.mp4"), "");
  probe(out_path("poster.mp4"), 45);  // frame 45: t = 1.5 s
  render_video_frame_png(run->in, o, 1.5, 96, out_path("poster_at_1.5.png"));
  render_video_frame_png(run->in, o, 0.5, 96, out_path("poster_at_0.5.png"));
  // The largest difference of 8 x 8 block means: H.264's small errors average out, a moved car does not.
  const auto block_difference = [](const std::string& a, const std::string& b) {
    int w1, h1, w2, h2, n;
    unsigned char* p = stbi_load(a.c_str(), &w1, &h1, &n, 3);
    unsigned char* q = stbi_load(b.c_str(), &w2, &h2, &n, 3);
    REQUIRE(p);
    REQUIRE(q);
    REQUIRE(w1 == w2);
    REQUIRE(h1 == h2);
    double worst = 0;
    for (int by = 0; by + 8 <= h1; by += 8)
      for (int bx = 0; bx + 8 <= w1; bx += 8)
        for (int c = 0; c < 3; ++c) {
          double d = 0;
          for (int y = by; y < by + 8; ++y)
            for (int x = bx; x < bx + 8; ++x) d += p[3 * (y * w1 + x) + c] - q[3 * (y * w1 + x) + c];
          worst = std::max(worst, std::abs(d) / 64);
        }
    stbi_image_free(p);
    stbi_image_free(q);
    return worst;
  };
  const std::string frame = out_path("poster.mp4") + ".frame45.png";
  const double same = block_difference(frame, out_path("poster_at_1.5.png"));
  const double other = block_difference(frame, out_path("poster_at_0.5.png"));
  MESSAGE("poster vs MP4 frame 45, largest 8x8 block difference: " << same << " (same time), " << other
                                                                   << " (t = 0.5 s) per channel");
  CHECK(same < 12);  // H.264 at its default quality
  CHECK(other > 40);
}

TEST_CASE("GIF comment: longer than one 255-byte sub-block, read back whole by libavformat") {
  auto run = fixture::make_run();
  run->in.tool_version = "crashsim " + std::string(250, 'v');
  VideoOptions o;
  o.width_px = 64, o.height_px = 36, o.gif_width_px = 32;
  render_video(run->in, o, "", out_path("comment.gif"));
  const VideoInfo vi = probe(out_path("comment.gif"));
  CHECK(vi.frames == 58);
  CHECK(vi.comment == run->in.tool_version + "; case sha256 " + run->in.case_sha256);
  CHECK(vi.comment.size() > 300);
}

TEST_CASE("video: following camera keeps the vehicle at the frame centre") {
  auto run = fixture::make_run();
  VideoOptions o;
  o.width_px = 640, o.height_px = 360, o.follow = true;
  render_video(run->in, o, out_path("follow.mp4"), "");
  CHECK(probe(out_path("follow.mp4"), 40).frames == 87);
  for (double t : {0.0, 1.0, 2.5}) {
    const View v = video_view(run->in, 640, 360, true, t);
    const Px p = v.to_px({fixture::x_at(t, 7.0), interpolate(run->results.vehicles[0].samples, t).y_m});
    CHECK(p.x == doctest::Approx(320));
    CHECK(p.y == doctest::Approx(180));
  }
}

TEST_CASE("video frames are drawn at exact interpolated times") {
  auto run = fixture::make_run();
  // Frame 13 at 30 fps is t = 0.4333 s, between the 100 Hz samples 0.43 and 0.44.
  const double t = 13.0 / 30.0;
  const View v = video_view(run->in, 640, 360, false, t);
  const Scene fr = build_video_frame(run->in, v, t, 640, 360, false);
  // The CG disc of the vehicle is the first 12-gon after the outline; find its centre.
  bool found = false;
  for (const Item& it : fr.items)
    if (const auto* p = std::get_if<Polygon>(&it); p && p->pts.size() == 12) {
      double cx = 0;
      for (const Px& q : p->pts) cx += q.x / 12;
      CHECK(v.to_world({cx, 0}).x() == doctest::Approx(fixture::kV0 * t).epsilon(1e-9));
      found = true;
      break;
    }
  CHECK(found);
}

TEST_CASE("axis helpers: 1-2-5 steps and labels with just enough decimals") {
  CHECK(nice_step(0.37) == doctest::Approx(0.5));
  CHECK(nice_step(3.0) == doctest::Approx(5.0));
  CHECK(nice_step(10.0) == doctest::Approx(10.0));
  CHECK(nice_step(0.011) == doctest::Approx(0.02));
  CHECK(tick_label(2.5, 2.5) == "2.5");
  CHECK(tick_label(0.75, 0.25) == "0.75");
  CHECK(tick_label(20, 5) == "20");
  CHECK(tick_label(-5, 5) == "\u22125");
  CHECK(tick_label(1e-17, 0.1) == "0.0");
}

TEST_CASE("3-D chase view: look-at point at the image centre, car body below it, sky above") {
  auto run = fixture::make_run();
  const std::string car_path = std::string(CRASHSIM_SOURCE_DIR) + "/assets/models/car.obj";
  const auto car = load_car_model(car_path);
  float x0 = 1e9f, x1 = -1e9f;
  for (const Vertex3& v : car) x0 = std::min(x0, v.x), x1 = std::max(x1, v.x);
  CHECK(x1 - x0 == doctest::Approx(4.22).epsilon(0.01));  // tools/make_car_obj.py: x -2.12 .. 2.10
  const double t = 1.0;
  const Scene3D sc = build_chase_scene(run->in, car, t);
  const Eigen::Matrix4f m = view_projection(sc, 960, 540);
  auto project = [&](const Vec3& p) {
    const Eigen::Vector4f c = m * Eigen::Vector4f(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                                  static_cast<float>(p.z()), 1.f);
    return Px{(c.x() / c.w() + 1) * 0.5 * 960, (c.y() / c.w() + 1) * 0.5 * 540};
  };
  const Px centre = project(sc.target);
  CHECK(centre.x == doctest::Approx(480).epsilon(1e-4));
  CHECK(centre.y == doctest::Approx(270).epsilon(1e-4));
  ImageOptions o;
  o.width_px = 960, o.height_px = 540;
  render_chase_view_png(run->in, o, t, out_path("chase.png"));
  Canvas c(960, 540, 4);
  const Image img{960, 540, c.draw3d(sc, nullptr)};
  // The boot lid, 2 m behind and 0.6 m above the CG's ground point, is the blue body; it sits lower
  // in the picture than the look-at point because the camera looks down.
  const Sample s = interpolate(run->results.vehicles[0].samples, t);
  const Px boot = project({s.x_m - 2.0, s.y_m, 0.6});
  CHECK(boot.y > centre.y);
  const std::uint8_t* p = img.at(boot.x, boot.y);
  CHECK(p[2] > p[0] + 20);
  CHECK(dist(img.at(480, 5), sc.sky) < 8);

  VideoOptions vo;
  vo.width_px = 320, vo.height_px = 180, vo.perspective = true;
  render_video(run->in, vo, out_path("chase.mp4"), "");
  CHECK(probe(out_path("chase.mp4"), 60).frames == 87);
}

// ---- Several vehicles (issue 18) ----
namespace {

bool same_color(const Color& c, const Rgb& k) { return c.r == k.r && c.g == k.g && c.b == k.b; }

template <class T>
std::vector<const T*> items_of(const Scene& sc) {
  std::vector<const T*> out;
  for (const Item& it : sc.items)
    if (const auto* p = std::get_if<T>(&it)) out.push_back(p);
  return out;
}

bool has_text(const Scene& sc, const std::string& s) {
  for (const Text* t : items_of<Text>(sc))
    if (t->utf8 == s) return true;
  return false;
}

}  // namespace

TEST_CASE("two vehicles, top view: each path in its colour through its samples, impact mark and label, legend") {
  auto run = fixture::make_two_vehicle_run();
  const SceneInput& in = run->in;
  ImageOptions o;
  const Scene sc = build_top_view(in, o);
  const View v = top_view_layout(in, o.width_px, o.height_px, false).map;
  // The CG path of each vehicle: one polyline of its colour, 2 px wide, through every sample's pixel.
  for (const SceneVehicle& veh : in.vehicles) {
    const Polyline* path = nullptr;
    for (const Polyline* l : items_of<Polyline>(sc))
      if (same_color(l->color, veh.colour) && l->width_px == 2.0 && l->pts.size() == veh.samples.size()) path = l;
    REQUIRE(path != nullptr);
    for (std::size_t i = 0; i < veh.samples.size(); i += 50) {
      const Px want = v.to_px({veh.samples[i].x_m, veh.samples[i].y_m});
      CHECK(path->pts[i].x == doctest::Approx(want.x));
      CHECK(path->pts[i].y == doctest::Approx(want.y));
    }
  }
  CHECK(has_text(sc, "Impact A \u00d7 B  t = 1.50 s"));
  CHECK(has_text(sc, "A: path of the CG, outline every 0.5 s"));
  CHECK(has_text(sc, "B: path of the CG, outline every 0.5 s"));
  CHECK(has_text(sc, "impact point"));
  CHECK(has_text(sc, "B: Rest  t = 2.29 s"));  // 1.5 + |(4.218, -2.173)| m/s / 6 m/s^2
  CHECK_FALSE(has_text(sc, "path of the centre of gravity"));  // the single-vehicle row
  // Raster: the impact mark's ring (red) 9 px (at 1080 p) around the point, white inside it near the centre.
  const Image img = raster(sc);
  const Px at = v.to_px(in.collisions[0].point_m);
  int best = 255;
  for (double a = 0; a < 2 * kPi; a += 0.1) best = std::min(best, dist(img.at(at.x + 9 * std::cos(a), at.y + 9 * std::sin(a)), {0.85f, 0, 0, 1}));
  CHECK(best < 40);
  // Both vehicles' first outlines (t = 0, a regular one) in their colours, on their fronts.
  for (const SceneVehicle& veh : in.vehicles) {
    const Sample& r = veh.samples.front();
    const Px front = v.to_px({r.x_m + 2.2 * std::cos(r.yaw_rad), r.y_m + 2.2 * std::sin(r.yaw_rad)});
    int near = 255;
    for (double dx = -1.5; dx <= 1.5; dx += 0.5)
      for (double dy = -1.5; dy <= 1.5; dy += 0.5)
        near = std::min(near, dist(img.at(front.x + dx, front.y + dy), {veh.colour.r, veh.colour.g, veh.colour.b, 1}));
    CHECK(near < 60);
  }
}

TEST_CASE("two vehicles, momentum diagram: head to tail at one scale, sums before and after coincide") {
  auto run = fixture::make_two_vehicle_run();
  const SceneInput& in = run->in;
  const SceneCollision& c = in.collisions[0];
  const Scene sc = build_momentum_diagram(in, 1920, 1080);
  // Arrow heads are triangles whose first point is the tip; shafts are polylines from the tail.
  auto heads = [&](const Color& col) {
    std::vector<Px> tips;
    for (const Polygon* p : items_of<Polygon>(sc))
      if (p->pts.size() == 3 && p->fill.r == col.r && p->fill.g == col.g && p->fill.b == col.b) tips.push_back(p->pts[0]);
    return tips;
  };
  const Rgb ka = in.vehicles[0].colour, kb = in.vehicles[1].colour;
  const auto a = heads({ka.r, ka.g, ka.b, 1}), b = heads({kb.r, kb.g, kb.b, 1}), sum = heads({0.10f, 0.10f, 0.12f, 1});
  REQUIRE(a.size() == 2);  // before, after
  REQUIRE(b.size() == 2);
  REQUIRE(sum.size() == 2);
  // The origin: where vehicle A's shafts start.
  Px o{};
  for (const Polyline* l : items_of<Polyline>(sc))
    if (same_color(l->color, ka) && l->pts.size() == 2) o = l->pts[0];
  const double mA = in.vehicles[0].mass_kg, mB = in.vehicles[1].mass_kg;
  for (int after = 0; after < 2; ++after) {
    const auto& v = after ? c.v_post_mps : c.v_pre_mps;
    const Vec2 pA = mA * v[0], P = mA * v[0] + mB * v[1];
    // One scale on both axes and for every vector (y up in the world, down in pixels).
    const double k = (a[after].x - o.x) / pA.x();
    CHECK(-(a[after].y - o.y) == doctest::Approx(k * pA.y()));
    CHECK(sum[after].x - o.x == doctest::Approx(k * P.x()));
    CHECK(-(sum[after].y - o.y) == doctest::Approx(k * P.y()));
    // Head to tail: B's vector ends where the sum does.
    CHECK(b[after].x == doctest::Approx(sum[after].x));
    CHECK(b[after].y == doctest::Approx(sum[after].y));
  }
  // Momentum conserved by the fixture's exchange: the two sums end on one pixel; the numbers say so.
  CHECK(sum[0].x == doctest::Approx(sum[1].x));
  CHECK(sum[0].y == doctest::Approx(sum[1].y));
  // P = 1400 (14, 0) + 1200 (-9, -2) = (8800, -2400) kg m/s: 9.12 kN s at -15.3 deg.
  CHECK(has_text(sc, "sum: before 9.1 kN\u00b7s at -15\u00b0,  after 9.1 kN\u00b7s at -15\u00b0"));
  CHECK(has_text(sc, "|sum after \u2212 sum before| = 0.00 kN\u00b7s (0.00 % of the sum before)"));
  CHECK(has_text(sc, "A (1400 kg): before 19.6 kN\u00b7s at 0\u00b0,  after " +
                         fmt("%.1f kN\u00b7s", (mA * c.v_post_mps[0]).norm() * 1e-3) +
                         fmt(" at %.0f\u00b0", std::atan2(c.v_post_mps[0].y(), c.v_post_mps[0].x()) * 180 / kPi)));
  CHECK_THROWS_AS(render_momentum_png(fixture::make_run()->in, ImageOptions{}, out_path("none.png")), std::runtime_error);
}

TEST_CASE("two vehicles, momentum diagram: collinear vectors (a rear-end) keep their names apart") {
  auto run = fixture::make_two_vehicle_run();
  SceneInput in = run->in;
  SceneCollision& c = in.collisions[0];
  // A rear-end: every momentum along +x, before and after nearly the same (the gallery's second rear-end panel).
  c.v_pre_mps = {Vec2(6.1, 0), Vec2(7.5, 0)};
  c.v_post_mps = {Vec2(6.9, 0), Vec2(6.8, 0)};
  const Scene sc = build_momentum_diagram(in, 1920, 1080);
  struct Box {
    std::string name;
    double x0, y0, x1, y1;
  };
  std::vector<Box> boxes;
  for (const Text* t : items_of<Text>(sc))
    for (const std::string n : {"pA", "pB", "pA'", "pB'"})
      if (t->utf8 == n) {
        const double w = text_width(t->utf8, t->size_px, t->bold), h = t->size_px;  // centred on `at`
        boxes.push_back({n, t->at.x - w / 2, t->at.y - h / 2, t->at.x + w / 2, t->at.y + h / 2});
      }
  REQUIRE(boxes.size() == 4);
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      const Box &a = boxes[i], &b = boxes[j];
      const bool overlap = a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
      CHECK_MESSAGE(!overlap, a.name << " and " << b.name << " overlap");
    }
  // Before-impact names above the line of the vectors, after-impact names below it (y down in pixels).
  double pre_bottom = -1e300, post_top = 1e300;
  for (const Box& b : boxes)
    if (b.name.back() == '\'') post_top = std::min(post_top, b.y0);
    else pre_bottom = std::max(pre_bottom, b.y1);
  CHECK(pre_bottom < post_top);
}

TEST_CASE("two vehicles, charts: one curve per vehicle with its name in the legend, events named by vehicle") {
  auto run = fixture::make_two_vehicle_run();
  const auto figs = build_charts({&run->in}, 1920, 1080);
  REQUIRE(figs[6].name == "accelerations");
  const Scene& sc = figs[6].scene;
  CHECK(has_text(sc, "A"));
  CHECK(has_text(sc, "B"));
  // The speed panel: a curve per vehicle in its colour, as long as its samples.
  int curves = 0;
  for (const Polyline* l : items_of<Polyline>(sc))
    for (const SceneVehicle& veh : run->in.vehicles)
      curves += same_color(l->color, veh.colour) && l->pts.size() == veh.samples.size();
  CHECK(curves == 3 * 2);  // a_x, a_y, a_z
  // The collision is marked once, by the two vehicles' names; the rests differ and name their vehicle.
  CHECK(has_text(sc, "impact A \u00d7 B"));
  CHECK(has_text(sc, "Rest \u00b7 A"));
  CHECK(has_text(sc, "Rest \u00b7 B"));
  int impact_lines = 0;  // the accelerations figure's three panels, one dashed line each
  const Color red = event_color(SceneEventKind::impact_start);
  for (const Polyline* l : items_of<Polyline>(sc))
    impact_lines += l->color.r == red.r && l->color.g == red.g && l->color.b == red.b && l->dash_px > 0;
  CHECK(impact_lines == 3);
}

TEST_CASE("two vehicles, animation and chase: every vehicle in the frame, camera on the first") {
  auto run = fixture::make_two_vehicle_run();
  const SceneInput& in = run->in;
  const double t = 1.0;
  const View v = video_view(in, 1280, 720, false, t);
  const Scene fg = build_video_frame(in, v, t, 1280, 720, false);
  for (const SceneVehicle& veh : in.vehicles) {
    int outlines = 0;
    for (const Polyline* l : items_of<Polyline>(fg)) outlines += l->closed && same_color(l->color, veh.colour);
    CHECK(outlines == 1);
  }
  CHECK(has_text(fg, "t =   1.00 s    v  A 50.4  B 33.2 km/h"));  // 14 m/s and |(-9, -2)| m/s
  const auto car = load_car_model(std::string(CRASHSIM_SOURCE_DIR) + "/assets/models/car.obj");
  const Scene3D sc = build_chase_scene(in, car, t);
  const Vertex3& body = car.front();
  long painted[2] = {0, 0}, body_verts = 0;
  for (const Vertex3& p : car) body_verts += p.r == body.r && p.g == body.g && p.b == body.b;
  for (const Vertex3& p : sc.tris)
    for (int k = 0; k < 2; ++k) painted[k] += p.r == in.vehicles[k].colour.r && p.g == in.vehicles[k].colour.g &&
                                              p.b == in.vehicles[k].colour.b;
  CHECK(body_verts > 0);
  CHECK(painted[0] == body_verts);
  CHECK(painted[1] == body_verts);
  const Sample a = interpolate(in.vehicles[0].samples, t);
  CHECK(sc.target.x() == doctest::Approx(a.x_m + 3.0 * std::cos(a.yaw_rad)));
  // The files: top view, charts, momentum diagram, a fixed and a chase video frame (look at them in
  // build/test_render_out/two_vehicles/).
  ImageOptions o;
  std::filesystem::create_directories(out_path("two_vehicles"));
  render_top_view_png(in, o, out_path("two_vehicles/trajectory.png"));
  render_charts({&in}, out_path("two_vehicles/charts"), o);
  render_momentum_png(in, o, out_path("two_vehicles/momentum.png"));
  CHECK(std::filesystem::file_size(out_path("two_vehicles/momentum.svg")) > 1000);
  VideoOptions vo;
  render_video_frame_png(in, vo, 1.6, 150, out_path("two_vehicles/frame.png"));
  vo.perspective = true;
  render_video_frame_png(in, vo, 1.3, 150, out_path("two_vehicles/chase.png"));
  vo.perspective = false, vo.width_px = 320, vo.height_px = 180;
  int calls = 0;
  vo.progress = [&](double) { ++calls; };
  render_video(in, vo, out_path("two_vehicles/animation.mp4"), "");
  CHECK(calls == 106);  // frames k = 0 .. 3.5 s * 30 fps
  CHECK(probe(out_path("two_vehicles/animation.mp4"), 60).codec == "h264");
}
