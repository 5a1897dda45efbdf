// JSON form of the analysis results (docs/analysis.md, "JSON, CSV, command"): what QueryFrame
// returns and what `granular-worker analyze` prints.
//
// Angles are radians; a value that is not determined (NaN: a least-squares fit with fewer
// than 3 filled bins, a bin without branches) is written as null.
#pragma once

#include <nlohmann/json.hpp>

#include "analysis/frame_analysis.hpp"

namespace granular {

// Sections of a frame's JSON (the analyze command's --what).
enum class AnalysisSection : unsigned {
  Stress = 1,       // solid fraction, stress, particle-based stress, connectivity (Z, c0)
  Fabric = 2,       // distributions, fits of both methods, q/p predictions
  Classes = 4,      // per shape class: Z, c0, p_i, q_i, orientation
  Orientation = 8,  // orientation of the elongated grains
  All = 15,
};
// "all", "stress", "fabric", "classes", "orientation"; throws std::invalid_argument naming
// the text.
AnalysisSection analysis_section_from_string(std::string_view text);

nlohmann::json to_json(const FourierFit& fit);
nlohmann::json to_json(const Anisotropies& a);
nlohmann::json to_json(const AngularDistributions& d);
nlohmann::json to_json(const GrainOrientation& o);
nlohmann::json to_json(const ClassAnalysis& c);
nlohmann::json to_json(const AnalysisOptions& o);
nlohmann::json to_json(const FrameAnalysis& a, AnalysisSection sections = AnalysisSection::All);
// Every scalar of for_each_scalar as {name: value}.
nlohmann::json scalars_json(const FrameAnalysis& a);
// The window: its range, {name: {mean, std}} of every scalar, the pooled distributions with
// their fits and the pooled orientation; with per_frame, each frame's own JSON as well.
nlohmann::json to_json(const WindowAnalysis& w, AnalysisSection sections = AnalysisSection::All,
                       bool per_frame = false);

}  // namespace granular
