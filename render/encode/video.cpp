#include "encode/video.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "encode/files.h"

namespace crashsim::render {
namespace {

[[noreturn]] void fail(const std::string& what, int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(err, buf, sizeof buf);
  throw std::runtime_error(what + ": " + buf);
}

}  // namespace

struct VideoWriter::Av {
  Kind kind;
  std::string path, tmp, tag;  // tag: the provenance line
  int w = 0, h = 0;
  AVFormatContext* fmt = nullptr;
  AVCodecContext* enc = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* pkt = nullptr;
  SwsContext* sws = nullptr;
  std::int64_t next_pts = 0;
  bool header_written = false, finished = false;

  // Encoding runs on a worker one frame behind the caller: the caller draws frame k + 1 while frame k is converted
  // and compressed. The worker takes the frames in the order given, so the file's bytes do not depend on timing.
  std::thread worker;
  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::uint8_t> slot;  // the next frame to encode (valid while `full`)
  bool full = false, busy = false, stop = false;
  std::exception_ptr error;

  void work() {
    std::vector<std::uint8_t> rgba;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return full || stop; });
        if (!full) return;
        rgba.swap(slot);
        full = false, busy = true;
      }
      cv.notify_all();
      try {
        encode(rgba);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mu);
        busy = false;
      }
      cv.notify_all();
    }
  }
  // Waits until the worker has encoded every frame given and stops it; rethrows its error.
  void settle() {
    std::unique_lock<std::mutex> lock(mu);
    cv.wait(lock, [&] { return !full && !busy; });
    if (worker.joinable()) {
      stop = true;
      lock.unlock();
      cv.notify_all();
      worker.join();
      lock.lock();
    }
    if (error) std::rethrow_exception(error);
  }

  void encode(const std::vector<std::uint8_t>& rgba);

  ~Av() {
    if (worker.joinable()) {
      {
        std::lock_guard<std::mutex> lock(mu);
        stop = true, full = false;
      }
      cv.notify_all();
      worker.join();
    }
    sws_freeContext(sws);
    av_packet_free(&pkt);
    av_frame_free(&frame);
    avcodec_free_context(&enc);
    if (fmt) {
      if (fmt->pb) avio_closep(&fmt->pb);
      avformat_free_context(fmt);
    }
    if (!finished && !tmp.empty()) std::remove(tmp.c_str());
  }

  void drain(bool flush) {
    const int sent = avcodec_send_frame(enc, flush ? nullptr : frame);
    if (sent < 0) fail("cannot encode a frame of " + path, sent);
    for (;;) {
      const int r = avcodec_receive_packet(enc, pkt);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) fail("cannot encode a frame of " + path, r);
      av_packet_rescale_ts(pkt, enc->time_base, stream->time_base);
      pkt->stream_index = stream->index;
      const int wr = av_interleaved_write_frame(fmt, pkt);
      if (wr < 0) fail("cannot write " + path, wr);
    }
  }
};

VideoWriter::VideoWriter(Kind kind, const std::string& path, int width, int height, int fps, const Provenance& from)
    : av_(std::make_unique<Av>()) {
  Av& a = *av_;
  a.kind = kind, a.path = path, a.w = width, a.h = height;
  if (kind == Kind::mp4 && (width % 2 || height % 2))
    throw std::runtime_error("video size must be even for H.264 (got " + std::to_string(width) + "x" +
                             std::to_string(height) + ")");
  // GIF delays are whole centiseconds: only rates dividing 100 keep every frame time exact.
  if (kind == Kind::gif && (fps <= 0 || 100 % fps != 0))
    throw std::runtime_error("GIF frame rate must divide 100 (got " + std::to_string(fps) + ")");
  if (fps <= 0 || fps > 240) throw std::runtime_error("video frame rate must be 1..240 (got " + std::to_string(fps) + ")");
  av_log_set_level(AV_LOG_ERROR);  // x264 prints its statistics otherwise; the app has its own progress bar
  a.tmp = temp_name(path);
  int r = avformat_alloc_output_context2(&a.fmt, nullptr, kind == Kind::mp4 ? "mp4" : "gif", a.tmp.c_str());
  if (r < 0 || !a.fmt) fail("cannot create " + path, r);
  a.tag = from.line();
  if (!a.tag.empty()) av_dict_set(&a.fmt->metadata, "comment", a.tag.c_str(), 0);  // the GIF muxer ignores it
  const AVCodec* codec = nullptr;
  if (kind == Kind::mp4) {
    codec = avcodec_find_encoder_by_name("libx264");
    if (!codec) codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
  } else {
    codec = avcodec_find_encoder(AV_CODEC_ID_GIF);
  }
  if (!codec) throw std::runtime_error("no video encoder available for " + path);
  a.stream = avformat_new_stream(a.fmt, nullptr);
  a.enc = avcodec_alloc_context3(codec);
  a.frame = av_frame_alloc();
  a.pkt = av_packet_alloc();
  if (!a.stream || !a.enc || !a.frame || !a.pkt) throw std::runtime_error("out of memory opening " + path);
  a.enc->width = width;
  a.enc->height = height;
  a.enc->time_base = AVRational{1, fps};
  a.enc->framerate = AVRational{fps, 1};
  a.enc->pix_fmt = kind == Kind::mp4 ? AV_PIX_FMT_YUV420P : AV_PIX_FMT_PAL8;
  if (kind == Kind::mp4) {
    a.enc->gop_size = 2 * fps;
    a.enc->color_range = AVCOL_RANGE_MPEG;  // what swscale writes by default
    a.enc->colorspace = AVCOL_SPC_SMPTE170M;
    if (std::string(codec->name) == "libx264") {
      av_opt_set(a.enc->priv_data, "preset", "ultrafast", 0);
      av_opt_set(a.enc->priv_data, "crf", "20", 0);
    } else {
      a.enc->bit_rate = 8'000'000;
    }
  }
  if (a.fmt->oformat->flags & AVFMT_GLOBALHEADER) a.enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  if ((r = avcodec_open2(a.enc, codec, nullptr)) < 0) fail("cannot open the video encoder for " + path, r);
  if ((r = avcodec_parameters_from_context(a.stream->codecpar, a.enc)) < 0) fail("cannot set up " + path, r);
  a.stream->time_base = a.enc->time_base;
  if ((r = avio_open(&a.fmt->pb, a.tmp.c_str(), AVIO_FLAG_WRITE)) < 0) fail("cannot write " + path, r);
  AVDictionary* opts = nullptr;
  if (kind == Kind::mp4) av_dict_set(&opts, "movflags", "+faststart", 0);
  r = avformat_write_header(a.fmt, &opts);
  av_dict_free(&opts);
  if (r < 0) fail("cannot write " + path, r);
  a.header_written = true;

  a.frame->format = a.enc->pix_fmt;
  a.frame->width = width;
  a.frame->height = height;
  if ((r = av_frame_get_buffer(a.frame, 0)) < 0) fail("out of memory for " + path, r);
  if (kind == Kind::mp4) {
    a.sws = sws_getContext(width, height, AV_PIX_FMT_RGBA, width, height, AV_PIX_FMT_YUV420P, SWS_BILINEAR,
                           nullptr, nullptr, nullptr);
    if (!a.sws) throw std::runtime_error("cannot set up colour conversion for " + path);
  }
}

VideoWriter::~VideoWriter() = default;

const char* VideoWriter::codec_name() const { return av_->enc->codec->name; }

void VideoWriter::add_frame(const std::vector<std::uint8_t>& rgba) {
  Av& a = *av_;
  if (rgba.size() != static_cast<std::size_t>(a.w) * a.h * 4) throw std::runtime_error("frame size mismatch");
  std::unique_lock<std::mutex> lock(a.mu);
  a.cv.wait(lock, [&] { return !a.full || a.error; });
  if (a.error) std::rethrow_exception(a.error);
  a.slot.assign(rgba.begin(), rgba.end());
  a.full = true;
  if (!a.worker.joinable()) a.worker = std::thread([&a] { a.work(); });
  lock.unlock();
  a.cv.notify_all();
}

void VideoWriter::Av::encode(const std::vector<std::uint8_t>& rgba) {
  const int r = av_frame_make_writable(frame);
  if (r < 0) fail("cannot encode " + path, r);
  if (kind == Kind::mp4) {
    const std::uint8_t* src[1] = {rgba.data()};
    const int stride[1] = {w * 4};
    sws_scale(sws, src, stride, 0, h, frame->data, frame->linesize);
  } else {
    quantize_pal8(rgba, w, h, frame->data[0], frame->linesize[0], reinterpret_cast<std::uint32_t*>(frame->data[1]));
  }
  frame->pts = next_pts++;
  drain(false);
}

void VideoWriter::finish() {
  Av& a = *av_;
  a.settle();
  a.drain(true);
  const int r = av_write_trailer(a.fmt);
  if (r < 0) fail("cannot finish " + a.path, r);
  avio_closep(&a.fmt->pb);
  if (a.kind == Kind::gif && !a.tag.empty()) {
    std::ifstream f(a.tmp, std::ios::binary);
    if (!f) throw std::runtime_error("cannot read back " + a.tmp);
    const std::string gif((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    write_file_atomic(a.path, insert_gif_comment(gif, a.tag));
    std::remove(a.tmp.c_str());
  } else {
    commit_file(a.tmp, a.path);
  }
  a.finished = true;
}

void quantize_pal8(const std::vector<std::uint8_t>& rgba, int width, int height, std::uint8_t* out, int out_stride,
                   std::uint32_t palette[256]) {
  static constexpr int kBayer[4][4] = {{0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};
  for (int i = 0; i < 216; ++i) {
    const std::uint32_t r = (i / 36) * 51, g = (i / 6 % 6) * 51, b = (i % 6) * 51;
    palette[i] = 0xFF000000u | (r << 16) | (g << 8) | b;
  }
  for (int i = 0; i < 40; ++i) {
    const std::uint32_t v = static_cast<std::uint32_t>((i * 255 + 19) / 39);
    palette[216 + i] = 0xFF000000u | (v << 16) | (v << 8) | v;
  }
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
      const double d = (kBayer[y & 3][x & 3] + 0.5) / 16.0 - 0.5;  // -0.5 .. 0.5 of a palette step
      const int mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
      std::uint8_t idx;
      if (mx - mn < 10) {  // near-grey: the finer grey ramp avoids coloured noise on the road
        const int g = std::clamp(static_cast<int>((p[0] + p[1] + p[2]) / 3.0 * 39 / 255 + d + 0.5), 0, 39);
        idx = static_cast<std::uint8_t>(216 + g);
      } else {
        auto q = [d](int c) { return std::clamp(static_cast<int>(c * 5 / 255.0 + d + 0.5), 0, 5); };
        idx = static_cast<std::uint8_t>(q(p[0]) * 36 + q(p[1]) * 6 + q(p[2]));
      }
      out[static_cast<std::size_t>(y) * out_stride + x] = idx;
    }
}

}  // namespace crashsim::render
