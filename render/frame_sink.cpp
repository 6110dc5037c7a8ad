#include "render/frame_sink.h"

#include <stb/stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace icedem::render {

namespace {

class PngSink final : public FrameSink {
 public:
  PngSink(std::string dir, int w, int h) : dir_(std::move(dir)), w_(w), h_(h) {
    std::filesystem::create_directories(dir_);
  }
  void write(const std::vector<std::uint8_t>& rgb) override {
    char name[64];
    std::snprintf(name, sizeof name, "/frame_%06d.png", n_++);
    const std::string path = dir_ + name;
    if (!stbi_write_png(path.c_str(), w_, h_, 3, rgb.data(), w_ * 3)) throw std::runtime_error("cannot write " + path);
  }
  void write_bottom_up(std::vector<std::uint8_t>& rgba) override {
    rgb_.resize(static_cast<std::size_t>(w_) * h_ * 3);
    rgba_bottom_up_to_rgb(rgba.data(), w_, h_, rgb_.data());
    write(rgb_);
  }
  void finish() override {}

 private:
  std::string dir_;
  int w_, h_, n_ = 0;
  std::vector<std::uint8_t> rgb_;
};

// One frame into one PNG file (a still); a second frame is an error.
class PngFileSink final : public FrameSink {
 public:
  PngFileSink(std::string path, int w, int h) : path_(std::move(path)), w_(w), h_(h) {}
  void write(const std::vector<std::uint8_t>& rgb) override {
    if (written_++) throw std::logic_error("a still takes one frame: " + path_);
    if (!stbi_write_png(path_.c_str(), w_, h_, 3, rgb.data(), w_ * 3))
      throw std::runtime_error("cannot write " + path_);
  }
  void write_bottom_up(std::vector<std::uint8_t>& rgba) override {
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w_) * h_ * 3);
    rgba_bottom_up_to_rgb(rgba.data(), w_, h_, rgb.data());
    write(rgb);
  }
  void finish() override {}

 private:
  std::string path_;
  int w_, h_, written_ = 0;
};

std::string av_err(int e) {
  char b[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(e, b, sizeof b);
  return b;
}

class Mp4Sink final : public FrameSink {
 public:
  Mp4Sink(const std::string& path, int w, int h, double fps, int crf) : path_(path), w_(w), h_(h) {
    av_log_set_level(AV_LOG_ERROR);  // errors reach us as return codes; keep the encoder quiet
    if (w % 2 || h % 2) throw std::invalid_argument("MP4 frames need even width and height");
    int e = avformat_alloc_output_context2(&fmt_, nullptr, "mp4", path.c_str());
    if (e < 0 || !fmt_) throw std::runtime_error("MP4 " + path + ": " + av_err(e));
    const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
    if (!codec) throw std::runtime_error("MP4: libavcodec has no libx264 encoder");
    stream_ = avformat_new_stream(fmt_, nullptr);
    ctx_ = avcodec_alloc_context3(codec);
    ctx_->width = w;
    ctx_->height = h;
    ctx_->pix_fmt = AV_PIX_FMT_YUV420P;
    const int rate = static_cast<int>(std::lround(fps * 1000));
    ctx_->time_base = AVRational{1000, rate};
    ctx_->framerate = AVRational{rate, 1000};
    ctx_->gop_size = std::max(1, static_cast<int>(std::lround(fps)));  // a keyframe (and fragment) a second of film
    av_opt_set(ctx_->priv_data, "crf", std::to_string(crf).c_str(), 0);
    av_opt_set(ctx_->priv_data, "preset", "medium", 0);
    if (fmt_->oformat->flags & AVFMT_GLOBALHEADER) ctx_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if ((e = avcodec_open2(ctx_, codec, nullptr)) < 0) throw std::runtime_error("MP4: open libx264: " + av_err(e));
    avcodec_parameters_from_context(stream_->codecpar, ctx_);
    stream_->time_base = ctx_->time_base;
    if ((e = avio_open(&fmt_->pb, path.c_str(), AVIO_FLAG_WRITE)) < 0)
      throw std::runtime_error("MP4: cannot open " + path + ": " + av_err(e));
    // Fragmented MP4: the header (an empty moov) first, then a fragment (moof + mdat) from each
    // keyframe, every gop_size frames, each flushed to disk, so a run killed while recording
    // leaves a file that plays up to its last complete fragment.
    AVDictionary* opts = nullptr;
    av_dict_set(&opts, "movflags", "+frag_keyframe+empty_moov+default_base_moof", 0);
    fmt_->flags |= AVFMT_FLAG_FLUSH_PACKETS;
    e = avformat_write_header(fmt_, &opts);
    av_dict_free(&opts);
    if (e < 0) throw std::runtime_error("MP4: write header: " + av_err(e));
    frame_ = av_frame_alloc();
    frame_->format = AV_PIX_FMT_YUV420P;
    frame_->width = w;
    frame_->height = h;
    av_frame_get_buffer(frame_, 0);
    sws_ = sws_getContext(w, h, AV_PIX_FMT_RGB24, w, h, AV_PIX_FMT_YUV420P, SWS_BICUBIC, nullptr, nullptr, nullptr);
    // RGB0: four bytes a pixel, the fourth (the GL's alpha) unused.
    sws_rgba_ = sws_getContext(w, h, AV_PIX_FMT_RGB0, w, h, AV_PIX_FMT_YUV420P, SWS_BICUBIC, nullptr, nullptr, nullptr);
    if (!sws_ || !sws_rgba_) throw std::runtime_error("MP4: libswscale has no RGB to yuv420p conversion");
    pkt_ = av_packet_alloc();
  }
  ~Mp4Sink() override {
    if (!finished_) {
      try {
        finish();
      } catch (...) {
      }
    }
    sws_freeContext(sws_);
    sws_freeContext(sws_rgba_);
    av_frame_free(&frame_);
    av_packet_free(&pkt_);
    avcodec_free_context(&ctx_);
    if (fmt_) {
      if (fmt_->pb) avio_closep(&fmt_->pb);
      avformat_free_context(fmt_);
    }
  }
  void write(const std::vector<std::uint8_t>& rgb) override {
    av_frame_make_writable(frame_);
    const std::uint8_t* src[1] = {rgb.data()};
    const int stride[1] = {3 * w_};
    sws_scale(sws_, src, stride, 0, h_, frame_->data, frame_->linesize);
    frame_->pts = n_++;
    send(frame_);
  }
  void write_bottom_up(std::vector<std::uint8_t>& rgba) override {
    av_frame_make_writable(frame_);
    // The top row is the buffer's last; a negative stride walks the rows upwards.
    const std::uint8_t* src[1] = {rgba.data() + static_cast<std::size_t>(h_ - 1) * 4 * w_};
    const int stride[1] = {-4 * w_};
    sws_scale(sws_rgba_, src, stride, 0, h_, frame_->data, frame_->linesize);
    frame_->pts = n_++;
    send(frame_);
  }
  void finish() override {
    if (finished_) return;
    finished_ = true;
    send(nullptr);  // flush the encoder
    const int e = av_write_trailer(fmt_);
    if (e < 0) throw std::runtime_error("MP4: write trailer: " + av_err(e));
  }

 private:
  void send(AVFrame* f) {
    int e = avcodec_send_frame(ctx_, f);
    if (e < 0) throw std::runtime_error("MP4: encode: " + av_err(e));
    while ((e = avcodec_receive_packet(ctx_, pkt_)) == 0) {
      if (pkt_->duration == 0) pkt_->duration = 1;  // one frame, so that the stream lasts n / fps
      av_packet_rescale_ts(pkt_, ctx_->time_base, stream_->time_base);
      pkt_->stream_index = stream_->index;
      if ((e = av_interleaved_write_frame(fmt_, pkt_)) < 0) throw std::runtime_error("MP4: write: " + av_err(e));
    }
    if (e != AVERROR(EAGAIN) && e != AVERROR_EOF) throw std::runtime_error("MP4: encode: " + av_err(e));
  }
  std::string path_;
  int w_, h_;
  std::int64_t n_ = 0;
  bool finished_ = false;
  AVFormatContext* fmt_ = nullptr;
  AVCodecContext* ctx_ = nullptr;
  AVStream* stream_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* pkt_ = nullptr;
  SwsContext* sws_ = nullptr;
  SwsContext* sws_rgba_ = nullptr;
};

}  // namespace

// A plain loop: GCC makes vector code of it, 2.3 times faster than packing four pixels into
// three words by hand (1.0 against 2.4 ms a 1080p frame on one core of an AMD EPYC).
void rgba_bottom_up_to_rgb(const std::uint8_t* rgba, int width, int height, std::uint8_t* rgb) {
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* src = rgba + static_cast<std::size_t>(height - 1 - y) * width * 4;
    std::uint8_t* dst = rgb + static_cast<std::size_t>(y) * width * 3;
    for (int x = 0; x < width; ++x) {
      dst[3 * x] = src[4 * x];
      dst[3 * x + 1] = src[4 * x + 1];
      dst[3 * x + 2] = src[4 * x + 2];
    }
  }
}

std::unique_ptr<FrameSink> make_png_sink(const std::string& dir, int w, int h) {
  return std::make_unique<PngSink>(dir, w, h);
}

std::unique_ptr<FrameSink> make_png_file_sink(const std::string& path, int width, int height) {
  return std::make_unique<PngFileSink>(path, width, height);
}
std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, int w, int h, double fps, int crf) {
  return std::make_unique<Mp4Sink>(path, w, h, fps, crf);
}

AsyncSink::AsyncSink(std::unique_ptr<FrameSink> inner, std::size_t depth)
    : inner_(std::move(inner)), depth_(depth), worker_([this] { loop(); }) {}

AsyncSink::~AsyncSink() {
  {
    std::lock_guard<std::mutex> l(m_);
    done_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void AsyncSink::push(Frame f, std::unique_lock<std::mutex>& l) {
  queue_.push_back(std::move(f));
  l.unlock();
  cv_.notify_all();
}

void AsyncSink::write(const std::vector<std::uint8_t>& rgb) {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return queue_.size() < depth_ || !error_.empty(); });
  if (!error_.empty()) throw std::runtime_error(error_);
  Frame f;
  if (!spare_.empty()) f.pixels = std::move(spare_.back()), spare_.pop_back();
  f.pixels.assign(rgb.begin(), rgb.end());
  push(std::move(f), l);
}

void AsyncSink::write_bottom_up(std::vector<std::uint8_t>& rgba) {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return queue_.size() < depth_ || !error_.empty(); });
  if (!error_.empty()) throw std::runtime_error(error_);
  Frame f{std::move(rgba), true};
  rgba.clear();
  if (!spare_.empty()) rgba = std::move(spare_.back()), spare_.pop_back();
  push(std::move(f), l);
}

void AsyncSink::finish() {
  {
    std::unique_lock<std::mutex> l(m_);
    cv_.wait(l, [&] { return queue_.empty() || !error_.empty(); });
    done_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
  if (!error_.empty()) throw std::runtime_error(error_);
  inner_->finish();
}

void AsyncSink::loop() {
  for (;;) {
    Frame f;
    {
      std::unique_lock<std::mutex> l(m_);
      cv_.wait(l, [&] { return !queue_.empty() || done_; });
      if (queue_.empty()) return;
      f = std::move(queue_.front());
      queue_.pop_front();
    }
    cv_.notify_all();
    try {
      if (f.bottom_up)
        inner_->write_bottom_up(f.pixels);
      else
        inner_->write(f.pixels);
      std::lock_guard<std::mutex> l(m_);
      if (spare_.size() < depth_ + 1) spare_.push_back(std::move(f.pixels));
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> l(m_);
      error_ = e.what();
      queue_.clear();
      cv_.notify_all();
      return;
    }
  }
}

}  // namespace icedem::render
