#pragma once
#include <string>

namespace icedem::app {

struct RerenderOptions {
  std::string run_dir;
  std::string camera;  // empty: the scene's
  std::string color;   // empty: the scene's
  std::string format;  // empty: the scene's
  std::string layout;  // empty: the scene's
  int width = 0, height = 0;
  double fps = 0;   // video frame rate; 0: one frame per snapshot, at the snapshots' rate
  int samples = 0;  // multisampling; 0: the scene's
  // One still (PNG) instead of a film: "T" (seconds: the snapshot nearest to T) or
  // "peak:LEG" (the snapshot nearest to the largest horizontal load on leg LEG, a name or a
  // 1-based number, from loads.csv).
  std::string at;
  bool force = false;  // replace an earlier render of the same name (else a new name is taken)
};

// `icedem render RUN_DIR`: a video (or PNG frames) from the run's stored VTK snapshots, with
// another camera or colour mode, without simulating again.
int rerender(const RerenderOptions& o);

}  // namespace icedem::app
