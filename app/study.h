#pragma once
// A design study: `icedem sweep --members N`, an ensemble for every case. Its tables and load
// charts (study.csv, study.json, study-*.png) give each case's ensemble mean and 95% interval
// of the leg loads, base shear and overturning moment (max, 99th percentile, mean), with the
// ISO 19906 reference loads of each case beside them.
#include <filesystem>
#include <string>
#include <vector>

namespace icedem::app {

struct StudyCase {
  std::string folder;               // the case's ensemble folder
  std::vector<std::string> values;  // the varied keys' values, in the axes' order
};

// Writes study.csv and study.json into `out` and draws the charts (gnuplot; a missing gnuplot
// is reported in `notes`, never fatal). `not_ok` receives the cases without a complete
// ensemble. Returns 0, or 2 when the tables cannot be written.
// `linked[k]` marks a key that moves with the varied key before it (--link): a column of the
// tables, not a dimension of the charts.
int write_study(const std::filesystem::path& out, const std::vector<std::string>& keys, const std::vector<bool>& linked,
                const std::vector<StudyCase>& cases, const std::vector<std::string>& legs,
                std::vector<std::string>& not_ok, std::vector<std::string>& notes);

// A word for a POSIX shell, single-quoted; a CSV cell, in double quotes where it holds a comma
// or a quote (sweep.csv, study.csv).
std::string shell_word(const std::string& w);
std::string csv_cell(const std::string& v);

// The keys whose change moves the bond strengths away from the scene's calibration (the
// factors are calibrated for one particle diameter, thickness, modulus and strengths).
bool changes_calibration(const std::string& key);

// Whether the three bond strength factors (ice.tensile_factor, ice.shear_factor,
// ice.compressive_factor) are all linked keys: the study then carries each case's own factors.
bool factors_follow(const std::vector<std::string>& keys, const std::vector<bool>& linked);

}  // namespace icedem::app
