#pragma once
// Jamming between legs as a time series (jam.csv) and its summary: the plan-view zone
// between the legs, the rows, and the jamming events (intervals with at least one floe
// touching two or more legs).
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/core/structure.h"

namespace icedem::io {

// The zone between the legs in plan, counter-clockwise: the convex hull of the leg axes for
// three legs or more; for two, the rectangle between their axes as wide as the wider leg;
// none for one leg.
std::vector<std::pair<double, double>> jam_zone(const Structure& s);

struct JamEvent {
  double start = 0, end = 0;  // s: first and last sample with a floe on two or more legs
  int max_floes = 0;
  double max_mass = 0;  // kg, largest total mass of such floes in the event
};

struct JamSummary {
  std::vector<JamEvent> events;
  double total_duration = 0, longest = 0, max_jam_mass = 0, max_floe_mass = 0;
  double zone_mass_max = 0, zone_mass_mean = 0, zone_broken_max = 0, zone_broken_mean = 0;
  int samples = 0;
};

// Events from samples taken every `interval` s; an event lasts from its first to its last
// sample plus one interval.
JamSummary summarise_jams(const std::vector<JamStats>& rows, double particle_mass, double interval);

// The rows of a jam.csv with time <= up_to (and, when `lines` is given, the header and those
// rows' text).
std::vector<JamStats> read_jams(const std::string& path, double particle_mass, double up_to = 1e300,
                                std::vector<std::string>* lines = nullptr);

class JamWriter {
 public:
  // append_after >= 0: continue an existing jam.csv, keeping its rows up to that time (and
  // taking `kept`, the checkpoint's rows, as the numbers of those rows).
  JamWriter(const std::string& path, double particle_mass, double append_after = -1,
            const std::vector<JamStats>* kept = nullptr);
  void write(const JamStats& s);
  const std::vector<JamStats>& all() const { return rows_; }

 private:
  std::ofstream f_;
  double mass_;
  std::vector<JamStats> rows_;
};

}  // namespace icedem::io
