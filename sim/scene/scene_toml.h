#pragma once
// Reading and writing scene files (TOML, toml++). Every error names the file, line and
// column, the key, and the reason.
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/scene/scene.h"

namespace icedem::scene {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads `path` (following `extends = "base.toml"` chains), applies `overrides` of the form
// "section.key=value" (value in TOML syntax; bare words are taken as strings), validates
// every key and value, and returns the scene. Throws SceneError.
SceneDesc load_scene(const std::string& path, const std::vector<std::string>& overrides = {});

// The complete scene, defaults included, as TOML: loading it again gives the same scene.
std::string scene_to_toml(const SceneDesc& s);

}  // namespace icedem::scene
