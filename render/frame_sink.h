#pragma once
// Where rendered frames go: a PNG sequence (stb_image_write) or an H.264 MP4 (libx264 through
// libavcodec/libavformat, yuv420p by libswscale, CRF, faststart). Frames are encoded on a
// worker thread so that the simulation does not wait for the encoder.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace icedem::render {

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void write(const std::vector<std::uint8_t>& rgb) = 0;  // width * height * 3, top row first
  virtual void finish() = 0;                                     // flush; throws on encoder errors
};

std::unique_ptr<FrameSink> make_png_sink(const std::string& dir, int width, int height);
std::unique_ptr<FrameSink> make_png_file_sink(const std::string& path, int width, int height);  // one still
std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, int width, int height, double fps, int crf);

// Runs a sink's writes on a worker thread; at most `depth` frames wait in the queue.
class AsyncSink : public FrameSink {
 public:
  AsyncSink(std::unique_ptr<FrameSink> inner, std::size_t depth = 4);
  ~AsyncSink() override;
  void write(const std::vector<std::uint8_t>& rgb) override;
  void finish() override;

 private:
  void loop();
  std::unique_ptr<FrameSink> inner_;
  std::size_t depth_;
  std::deque<std::vector<std::uint8_t>> queue_;
  std::mutex m_;
  std::condition_variable cv_;
  bool done_ = false;
  std::string error_;
  std::thread worker_;
};

}  // namespace icedem::render
