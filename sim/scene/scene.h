#pragma once
// SceneDesc: everything a run needs, as plain data in SI units, filled from a TOML scene
// file (scene_toml.cpp) with defaults, and turned into a simulation by sim/scene/setup.cpp.
#include <string>
#include <vector>

#include "sim/core/material.h"
#include "sim/core/ridge.h"
#include "sim/core/sheet_builder.h"
#include "sim/core/floe_field.h"
#include "sim/core/iso19906.h"
#include "sim/core/structure.h"

namespace icedem::scene {

struct SheetDesc {
  SheetSpec spec;  // origin.z is placed at the floating draft
  physics::Vec3 initial_velocity{0, 0, 0};
  FloeFieldSpec floes;  // [sheet.floes]: a region of the sheet broken into floes (enabled when present)
};

// [ridge]: a first-year ridge in the sheet, and the keel's strength for the ISO 19906 estimate.
struct RidgeDesc {
  RidgeSpec spec;
  double keel_cohesion = 0.0;             // Pa, c of the keel for ISO 19906 A.8.2.4.5 and icedem calibrate --keel
  double keel_friction_angle_deg = 35.0;  // phi of the keel for ISO 19906 and icedem calibrate --keel
};

struct DriveDesc {
  double speed = 0.0;          // m/s, the far edge pushed at this speed
  double direction_deg = 0.0;  // from +x, counter-clockwise
  double band = 0.0;           // m, width of the driven band at the upstream edge (0: no push)
  double ramp = 1.0;           // s
};

struct BoundaryDesc {
  double edge_band = 0.0;       // m: lateral edges held by far-field springs (0: free)
  double edge_stiffness = 0.0;  // N/m a particle (0: E h D / W, see docs/scenes.md)
  double edge_damping_ratio = 1.0;
};

// A timed change of drive or current (the scene's timeline).
// The ISO 19906 reference loads a run's summary gives beside the DEM's (docs/model.md).
struct Iso19906Desc {
  iso::Edition edition = iso::Edition::k2019;  // crushing form: 2019 (with f_AR) or 2010
  double rubble_height = 0.0;                  // m, ride-up rubble on sloping structures (Croasdale, Ralston)
};

struct TimelineEvent {
  double time = 0;
  bool set_drive = false, set_current = false;
  double drive_speed = 0, drive_direction_deg = 0;
  physics::Vec3 current{0, 0, 0};
};

struct TimeDesc {
  double duration = 10.0;  // s
  double dt = 0.0;         // s, 0: the stable step times dt_safety
  // s: this run's time t stands for t + lead of the rig it is a reference of (a one-leg run
  // whose leg was moved lead x drive speed upstream, so the same ice arrives lead s sooner).
  double lead = 0.0;
};

struct OutputDesc {
  double load_interval = 0.01;       // s between load samples
  double snapshot_interval = 0.0;    // s between VTK snapshots (0: none)
  double checkpoint_interval = 0.0;  // s of simulated time between checkpoints (0: none)
  // s of wall time between checkpoints (0: none); a checkpoint is also written at SIGINT or
  // SIGTERM and at the end of every run, so a SIGKILL loses at most this much work.
  double checkpoint_wall_interval = 600.0;
  double progress_interval = 2.0;  // s of wall time between progress lines
  double jam_interval = 0.1;       // s between jamming counts (rigs of two legs or more; 0: none)
};

// A camera keyframe: the camera path passes through `eye` looking at `target` at `time`.
struct CameraKey {
  double time = 0;
  physics::Vec3 eye{0, 0, 0}, target{0, 0, 0};
};

struct RenderDesc {
  bool enabled = false;
  int width = 1280, height = 720;
  double fps = 30.0;
  std::string camera = "oblique";    // a preset, or "path" for the keyframes
  std::string layout = "single";     // single (the camera) | quad (top, oblique, side, rear legs)
  std::vector<CameraKey> keyframes;  // linear interpolation in time, held before and after
  std::string color = "bond_state";
  std::string format = "mp4";  // mp4 | png
  int crf = 20;
  int samples = 4;               // multisampling (antialiasing), samples a pixel; capped by the GL context
  bool depth_cues = true;        // the sun's shadows, the water's depth tint and sky reflection
  std::string spheres = "auto";  // auto | compute | raster: how the renderer draws the spheres
};

struct SceneDesc {
  std::string name = "scene";
  std::string source;  // the file it came from
  IceMaterial ice;
  NumericsSettings numerics;
  WaterSettings water;
  SheetDesc sheet;
  RidgeDesc ridge;
  DriveDesc drive;
  BoundaryDesc boundaries;
  Iso19906Desc iso19906;
  Structure structure;
  std::vector<TimelineEvent> timeline;
  TimeDesc time;
  OutputDesc output;
  RenderDesc render;
};

}  // namespace icedem::scene
