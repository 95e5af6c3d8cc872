#include "encode/files.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "crashsim/render.h"

namespace crashsim::render {

namespace {
void put32(std::string& s, std::uint32_t v) {
  for (int sh = 24; sh >= 0; sh -= 8) s.push_back(static_cast<char>((v >> sh) & 0xFF));
}
// One PNG chunk: length, type and data, CRC over type and data.
std::string png_chunk(const std::string& type_and_data) {
  std::string out;
  put32(out, static_cast<std::uint32_t>(type_and_data.size() - 4));
  out += type_and_data;
  put32(out, static_cast<std::uint32_t>(::crc32(0L, reinterpret_cast<const Bytef*>(type_and_data.data()),
                                                 static_cast<uInt>(type_and_data.size()))));  // ISO 3309, as PNG
  return out;
}
}  // namespace

Provenance provenance(const SceneInput& in) { return {in.tool_version, "case sha256 " + in.case_sha256}; }

std::string Provenance::line() const {
  return software.empty() || comment.empty() ? software + comment : software + "; " + comment;
}

// The image data of an RGBA8 PNG: every row filtered "Up" (the difference to the row above: zero over the flat
// areas pictures are made of), then zlib at level 1: on a 1080p top view 14 ms against level 6's 27 ms, for a
// file 1.4x larger (level 1's run-length strategy is no faster and 1.7x larger still).
std::string png_idat(const std::vector<std::uint8_t>& rgba, int width, int height) {
  const std::size_t row = static_cast<std::size_t>(width) * 4, n = (row + 1) * static_cast<std::size_t>(height);
  // Uninitialised buffer: every byte is written before it is read (zero-filling 8 MB per picture showed in the
  // profile).
  const std::unique_ptr<std::uint8_t[]> filtered(new std::uint8_t[n]);
  for (int y = 0; y < height; ++y) {
    std::uint8_t* out = &filtered[(row + 1) * static_cast<std::size_t>(y)];
    const std::uint8_t* cur = &rgba[row * static_cast<std::size_t>(y)];
    out[0] = y == 0 ? 0 : 2;
    if (y == 0) std::copy(cur, cur + row, out + 1);
    else
      for (std::size_t i = 0; i < row; ++i) out[1 + i] = static_cast<std::uint8_t>(cur[i] - cur[i - row]);
  }
  uLongf size = compressBound(static_cast<uLong>(n));
  std::string out(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &size, filtered.get(), static_cast<uLong>(n), 1) != Z_OK)
    throw std::runtime_error("PNG encoding failed");
  out.resize(size);
  return out;
}

std::string encode_png(const std::vector<std::uint8_t>& rgba, int width, int height, int dpi, const Provenance& from) {
  if (width <= 0 || height <= 0 || rgba.size() != static_cast<std::size_t>(width) * height * 4)
    throw std::runtime_error("PNG encoding failed: the pixels are not width x height RGBA");
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr = "IHDR";
  put32(ihdr, static_cast<std::uint32_t>(width));
  put32(ihdr, static_cast<std::uint32_t>(height));
  ihdr += std::string("\x08\x06\x00\x00\x00", 5);  // 8 bits, RGBA, deflate, adaptive filtering, no interlace
  png += png_chunk(ihdr);
  png += png_chunk("IDAT" + png_idat(rgba, width, height));
  png += png_chunk("IEND");
  // Right after IHDR (8 signature + 25 IHDR bytes): pHYs (pixels per metre, unit metre), then tEXt.
  std::string phys = "pHYs";
  const auto ppm = static_cast<std::uint32_t>(std::lround(dpi / 0.0254));
  put32(phys, ppm);
  put32(phys, ppm);
  phys.push_back(1);
  std::string extra = png_chunk(phys);
  if (!from.software.empty()) extra += png_chunk("tEXtSoftware" + std::string(1, '\0') + from.software);
  if (!from.comment.empty()) extra += png_chunk("tEXtComment" + std::string(1, '\0') + from.comment);
  png.insert(33, extra);
  return png;
}

std::string insert_gif_comment(const std::string& gif, const std::string& text) {
  // GIF89a: 6 signature bytes, 7 of logical screen descriptor, then the global colour table when flag 0x80
  // says so (3 * 2^(n + 1) bytes, n in the low 3 bits).
  if (gif.size() < 13 || gif.compare(0, 6, "GIF89a") != 0) throw std::runtime_error("not a GIF89a stream");
  const auto flags = static_cast<unsigned char>(gif[10]);
  const std::size_t at = 13 + ((flags & 0x80) ? 3u << ((flags & 7) + 1) : 0u);
  if (at > gif.size()) throw std::runtime_error("truncated GIF stream");
  std::string ext = "\x21\xFE";  // comment extension: data sub-blocks of at most 255 bytes, then a 0 block
  for (std::size_t i = 0; i < text.size(); i += 255) {
    const std::size_t n = std::min<std::size_t>(255, text.size() - i);
    ext += static_cast<char>(n);
    ext += text.substr(i, n);
  }
  ext += '\0';
  return gif.substr(0, at) + ext + gif.substr(at);
}

void write_png(const std::string& path, const std::vector<std::uint8_t>& rgba, int width, int height, int dpi,
               const Provenance& from) {
  write_file_atomic(path, encode_png(rgba, width, height, dpi, from));
}

}  // namespace crashsim::render
