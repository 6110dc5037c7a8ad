#pragma once
#include <string>
#include <vector>

namespace icedem::app {
// `icedem calibrate SCENE [--json FILE]`: virtual three-point bending on simple supports and
// unconfined uniaxial compression at the scene's particle size; solves for the bond strength
// factors that give the scene's flexural and compressive strengths within 5%, prints them as
// an [ice] table and, with `json`, writes the whole calibration there (a new file: an existing
// one is refused unless `force` and it is an icedem calibration).
int calibrate_scene(const std::string& scene, const std::vector<std::string>& sets, const std::string& backend,
                    const std::string& json = "", bool force = false);
}  // namespace icedem::app
