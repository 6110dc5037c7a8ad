#pragma once
// Where rendered frames go: a PNG sequence (stb_image_write) or an H.264 MP4 (libx264 through
// libavcodec/libavformat, yuv420p by libswscale, CRF, faststart). Frames are encoded on a
// worker thread so that the simulation does not wait for the encoder. A frame comes either as
// RGB, top row first, or as the GL's readback leaves it (RGBA, bottom row first): the MP4
// sink's colour conversion then reads the rows bottom-up itself (libswscale with a negative
// stride), and the PNG sinks flip on their own (worker) thread, so a film's frame costs the
// simulation's thread no row flip.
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
  // width * height * 4, RGBA, bottom row first (alpha ignored). The sink may take the buffer,
  // leaving the caller another one of any size and content to fill for the next frame.
  virtual void write_bottom_up(std::vector<std::uint8_t>& rgba) = 0;
  virtual void finish() = 0;  // flush; throws on encoder errors
};

// A frame as glReadPixels leaves it (RGBA, bottom row first) into RGB, top row first.
void rgba_bottom_up_to_rgb(const std::uint8_t* rgba, int width, int height, std::uint8_t* rgb);

std::unique_ptr<FrameSink> make_png_sink(const std::string& dir, int width, int height);
std::unique_ptr<FrameSink> make_png_file_sink(const std::string& path, int width, int height);  // one still
std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, int width, int height, double fps, int crf);

// Runs a sink's writes on a worker thread; at most `depth` frames wait in the queue. A frame
// written bottom-up is queued without a copy (the caller gets a used buffer back), and the
// written frames' buffers are kept for reuse, so a film allocates no frame after its first few.
class AsyncSink : public FrameSink {
 public:
  AsyncSink(std::unique_ptr<FrameSink> inner, std::size_t depth = 4);
  ~AsyncSink() override;
  void write(const std::vector<std::uint8_t>& rgb) override;
  void write_bottom_up(std::vector<std::uint8_t>& rgba) override;
  void finish() override;

 private:
  struct Frame {
    std::vector<std::uint8_t> pixels;
    bool bottom_up = false;
  };
  void push(Frame f, std::unique_lock<std::mutex>& l);
  void loop();
  std::unique_ptr<FrameSink> inner_;
  std::size_t depth_;
  std::deque<Frame> queue_;
  std::vector<std::vector<std::uint8_t>> spare_;  // written frames' buffers
  std::mutex m_;
  std::condition_variable cv_;
  bool done_ = false;
  std::string error_;
  std::thread worker_;
};

}  // namespace icedem::render
