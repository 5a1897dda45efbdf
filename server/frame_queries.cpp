#include "server/frame_queries.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "analysis/analysis_json.hpp"
#include "analysis/frame_analysis.hpp"
#include "archive/archive.hpp"
#include "db/errors.hpp"
#include "picture/frame_picture.hpp"
#include "study/study_error.hpp"

namespace granular::server {

namespace {

constexpr std::size_t kMaxWindowFrames = 200;
// Grains summed over a window's frames, all held at once (about 200 bytes each with contacts).
constexpr std::size_t kMaxWindowGrains = 4'000'000;

// A number as the request gave it, to the last digit.
std::string shown(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

struct Selected {
  Frame frame;
  std::size_t index = 0, count = 0;
};

// Errors name the request field (StudyError carries a field path; the server maps it).
Selected select(const std::filesystem::path& path, const v1::FrameSelector& sel,
                bool has_selector) {
  const archive::Reader reader = archive::Reader::open(path);
  Selected out;
  out.count = reader.frame_count();
  if (out.count == 0) throw db::NotFound("the archive " + path.string() + " holds no frame yet");
  if (!has_selector || sel.which_case() == v1::FrameSelector::WHICH_NOT_SET || sel.has_last()) {
    out.index = out.count - 1;
  } else if (sel.which_case() == v1::FrameSelector::kStrain) {
    if (!std::isfinite(sel.strain()))
      throw StudyError("frame.strain", "frame.strain must be a finite number");
    out.index = reader.frame_at_strain(sel.strain());
  } else {
    if (sel.index() < 0 || std::size_t(sel.index()) >= out.count)
      throw StudyError("frame.index", "frame.index " + std::to_string(sel.index()) +
                                          " is outside the archive's " + std::to_string(out.count) +
                                          " frames");
    out.index = std::size_t(sel.index());
  }
  out.frame = reader.frame(out.index);
  return out;
}

// Every frame from req.from_strain() on, as one window. The strain is compared with a margin
// of 1e-9, so a window from 0.8 holds the frame written at strain 0.8 however it rounded.
v1::QueryFrameResponse query_window(const std::filesystem::path& path,
                                    const v1::QueryFrameRequest& req,
                                    const AnalysisOptions& options, AnalysisSection sections) {
  if (req.has_frame())
    throw StudyError("frame", "frame and from_strain select differently: give one of them");
  const double from = req.from_strain();
  if (!std::isfinite(from))
    throw StudyError("from_strain", "from_strain " + shown(from) + " is not a finite number");
  if (req.max_frames() < 0 || std::size_t(req.max_frames()) > kMaxWindowFrames)
    throw StudyError("max_frames", "max_frames " + std::to_string(req.max_frames()) +
                                       " is outside [0, " + std::to_string(kMaxWindowFrames) + "]");
  const archive::Reader reader = archive::Reader::open(path);
  const std::size_t count = reader.frame_count();
  std::size_t first = count;
  for (std::size_t k = count; k-- > 0;)
    if (reader.frame_strain(k) >= from - 1e-9) first = k;
  // The frames taken: all, or max_frames of them evenly spaced with the first and the last.
  std::vector<std::size_t> taken;
  const std::size_t in_window = count - first;
  const std::size_t cap = req.max_frames() > 0 ? std::size_t(req.max_frames()) : 0;
  if (cap > 0 && in_window > cap) {
    for (std::size_t j = 0; j < cap; ++j)
      taken.push_back(first + (cap == 1 ? in_window - 1 : j * (in_window - 1) / (cap - 1)));
  } else {
    for (std::size_t k = first; k < count; ++k)
      taken.push_back(k);
  }
  // Every frame is held in memory at once: bounds keep one request from taking the server's.
  if (taken.size() > kMaxWindowFrames)
    throw StudyError("from_strain", "from_strain " + shown(from) + " takes " +
                                        std::to_string(taken.size()) + " frames, more than " +
                                        std::to_string(kMaxWindowFrames) +
                                        ": choose a later strain or set max_frames");
  if (taken.size() * reader.grain_count() > kMaxWindowGrains)
    throw StudyError("max_frames", std::to_string(taken.size()) + " frames of " +
                                       std::to_string(reader.grain_count()) + " grains exceed " +
                                       std::to_string(kMaxWindowGrains) +
                                       " grains in one window: set a smaller max_frames");
  std::vector<Frame> frames;
  for (const std::size_t k : taken)
    frames.push_back(reader.frame(k));
  if (frames.empty())
    throw db::NotFound(
        "the archive " + path.filename().string() + " holds no frame at strain " + shown(from) +
        " or later (" + std::to_string(count) + " frames, the last at strain " +
        (count > 0 ? shown(reader.frame_strain(count - 1)) : std::string("-")) + ")");
  const WindowAnalysis w = analyze_window(frames, options);
  v1::QueryFrameResponse out;
  out.set_frame_index(int(first));
  out.set_frame_count(int(count));
  out.set_strain(frames.front().strain);
  out.set_step(frames.front().step);
  out.set_window_frames(int(frames.size()));
  nlohmann::json json = to_json(w, sections);
  json["options"] = to_json(options);
  out.set_analysis_json(json.dump());
  return out;
}

}  // namespace

std::filesystem::path archive_of(db::Store& store, const ArtifactStore&, const db::RunRecord& run) {
  std::string id = run.id;
  // A reused result points at the run that computed it (one hop: that run computed its own).
  if (run.state == db::RunState::Succeeded && run.reused_from) id = *run.reused_from;
  const auto artifact = store.get_artifact(id, "archive");
  if (!artifact || !std::filesystem::exists(artifact->path))
    throw db::NotFound("run " + run.id + " has no archive yet (state " + db::to_string(run.state) +
                       ")");
  return artifact->path;
}

v1::QueryFrameResponse query_frame(const std::filesystem::path& archive,
                                   const v1::QueryFrameRequest& req) {
  AnalysisOptions options;
  if (req.bins() != 0) {
    if (req.bins() < 3 || req.bins() > 3600)
      throw StudyError("bins", "bins " + std::to_string(req.bins()) + " is outside [3, 3600]");
    options.bins = req.bins();
  }
  if (req.class_width() != 0.0) {
    // At least 0.01: at most 1 000 classes over the elongations 1 to 10.
    if (!(req.class_width() >= 0.01 && req.class_width() <= 100.0))
      throw StudyError("class_width",
                       "class_width " + shown(req.class_width()) + " is outside [0.01, 100]");
    options.class_width = req.class_width();
  }
  AnalysisSection sections = AnalysisSection::All;
  if (!req.what().empty()) {
    try {
      sections = analysis_section_from_string(req.what());
    } catch (const std::invalid_argument& e) {
      throw StudyError("what", e.what());
    }
  }
  if (req.has_from_strain()) return query_window(archive, req, options, sections);
  const Selected s = select(archive, req.frame(), req.has_frame());
  const FrameAnalysis analysis = analyze_frame(s.frame, options);
  v1::QueryFrameResponse out;
  out.set_frame_index(int(s.index));
  out.set_frame_count(int(s.count));
  out.set_strain(s.frame.strain);
  out.set_step(s.frame.step);
  nlohmann::json json = to_json(analysis, sections);
  json["options"] = to_json(options);
  out.set_analysis_json(json.dump());
  return out;
}

v1::GetPictureResponse picture(const std::filesystem::path& archive,
                               const v1::GetPictureRequest& req) {
  FramePictureOptions options;
  const std::string& c = req.colouring();
  if (c.empty() || c == "activity")
    options.colouring = GrainColouring::Activity;
  else if (c == "lambda")
    options.colouring = GrainColouring::Lambda;
  else if (c == "none")
    options.colouring = GrainColouring::None;
  else
    throw StudyError("colouring", "colouring \"" + c + "\" is not activity, lambda or none");
  options.force_network = !req.hide_forces();
  if (req.width_px() != 0.0) {
    if (!(req.width_px() >= 50.0 && req.width_px() <= 20000.0))
      throw StudyError("width_px", "width_px must be in [50, 20000]");
    options.width_px = req.width_px();
  }
  const Selected s = select(archive, req.frame(), req.has_frame());
  v1::GetPictureResponse out;
  options.title = "strain " + std::to_string(s.frame.strain);
  out.set_svg(frame_svg(s.frame, options));
  out.set_frame_index(int(s.index));
  out.set_strain(s.frame.strain);
  return out;
}

}  // namespace granular::server
