// Video files through libavcodec/libavformat: H.264 MP4 (MPEG-4 Part 2 if libx264 is absent) and GIF.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "files.h"

namespace crashsim::render {

class VideoWriter {
 public:
  enum class Kind { mp4, gif };
  // Writes to a temporary name; finish() completes the file and renames it into place.
  VideoWriter(Kind kind, const std::string& path, int width, int height, int fps, const Provenance& from = {});
  ~VideoWriter();  // without finish(): removes the temporary file
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  void add_frame(const std::vector<std::uint8_t>& rgba);  // rows top to bottom, width*height*4 bytes
  void finish();
  const char* codec_name() const;

 private:
  struct Av;
  std::unique_ptr<Av> av_;
};

// Fixed 256-colour palette (6x6x6 cube plus 40 greys) with 4x4 ordered dithering: deterministic,
// no per-frame palette flicker. Writes indices into `out` (width*height) and the palette as 0xAARRGGBB.
void quantize_pal8(const std::vector<std::uint8_t>& rgba, int width, int height, std::uint8_t* out,
                   int out_stride, std::uint32_t palette[256]);

}  // namespace crashsim::render
