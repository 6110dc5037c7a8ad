#pragma once
#include <string>

namespace icedem::app {

struct RerenderOptions {
  std::string run_dir;
  std::string camera;  // empty: the scene's
  std::string color;   // empty: the scene's
  std::string format;  // empty: the scene's
  int width = 0, height = 0;
  double fps = 0;  // video frame rate; 0: one frame per snapshot, at the snapshots' rate
};

// `icedem render RUN_DIR`: a video (or PNG frames) from the run's stored VTK snapshots, with
// another camera or colour mode, without simulating again.
int rerender(const RerenderOptions& o);

}  // namespace icedem::app
