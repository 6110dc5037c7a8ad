#pragma once
#include <string>
#include <vector>

namespace icedem::app {
// `icedem calibrate SCENE`: virtual three-point bending and uniaxial compression at the
// scene's particle size; solves for tensile_factor and shear_factor that give the scene's
// flexural and compressive strengths within 5%, and prints them as an [ice] table.
int calibrate_scene(const std::string& scene, const std::vector<std::string>& sets, const std::string& backend);
}  // namespace icedem::app
