#include "vtk_export/run_export.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <system_error>

#include <spdlog/spdlog.h>

#include "analysis/contact_network.hpp"
#include "archive/archive.hpp"

namespace granular::vtk {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void bad_selection(const std::string& item, const std::string& why,
                                std::size_t count) {
  throw std::invalid_argument("frame selection: " + item + " " + why + " (the archive has " +
                              std::to_string(count) + " frames, 0 to " + std::to_string(count - 1) +
                              ")");
}

std::size_t parse_index(const std::string& text, const std::string& item, std::size_t count) {
  if (text == "last") return count - 1;
  std::size_t v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end)
    bad_selection(item, "is not a frame index", count);
  if (v >= count) bad_selection(item, "is past the last frame", count);
  return v;
}

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::string frame_stem(std::size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", index);
  return buf;
}

}  // namespace

std::vector<std::size_t> parse_frame_selection(const std::string& spec, std::size_t count) {
  if (count == 0) throw std::invalid_argument("frame selection: the archive has no frame");
  std::vector<std::size_t> out;
  if (trimmed(spec) == "all") {
    for (std::size_t k = 0; k < count; ++k)
      out.push_back(k);
    return out;
  }
  std::size_t start = 0;
  while (start <= spec.size()) {
    const std::size_t comma = std::min(spec.find(',', start), spec.size());
    const std::string item = trimmed(spec.substr(start, comma - start));
    start = comma + 1;
    if (item.empty()) bad_selection("'" + spec + "'", "has an empty item", count);
    if (item.rfind("every:", 0) == 0) {
      const std::string k = item.substr(6);
      std::size_t every = 0;
      const auto r = std::from_chars(k.data(), k.data() + k.size(), every);
      if (k.empty() || r.ec != std::errc() || r.ptr != k.data() + k.size() || every == 0)
        bad_selection(item, "is not every:K with K >= 1", count);
      for (std::size_t f = 0; f < count; f += every)
        out.push_back(f);
      if ((count - 1) % every != 0) out.push_back(count - 1);
      continue;
    }
    // A range A-B (no index is negative, so '-' only separates).
    const std::size_t dash = item.find('-');
    if (dash == std::string::npos) {
      out.push_back(parse_index(item, item, count));
      continue;
    }
    const std::size_t a = parse_index(trimmed(item.substr(0, dash)), item, count);
    const std::size_t b = parse_index(trimmed(item.substr(dash + 1)), item, count);
    if (b < a) bad_selection(item, "runs backwards", count);
    for (std::size_t f = a; f <= b; ++f)
      out.push_back(f);
  }
  // A frame named twice ("every:2,last" when the last is even) would be two entries at one time.
  std::vector<bool> seen(count, false);
  std::vector<std::size_t> once;
  for (std::size_t f : out) {
    if (seen[f]) continue;
    seen[f] = true;
    once.push_back(f);
  }
  return once;
}

ExportReport export_run(const fs::path& archive_path, const fs::path& out_dir,
                        const ExportOptions& options, const ExportProgress& progress) {
  if (!fs::exists(archive_path)) throw std::runtime_error("no archive at " + archive_path.string());
  const archive::Reader reader = archive::Reader::open(archive_path);
  const std::size_t count = reader.frame_count();
  if (count == 0) throw std::runtime_error(archive_path.string() + " holds no frame");
  const std::vector<std::size_t> selected = parse_frame_selection(options.frames, count);
  ExportReport report;
  std::vector<std::size_t> picked;
  std::set<std::int64_t> steps;  // a selection may name frames out of order ("0,2,1")
  for (std::size_t k : selected) {
    if (!steps.insert(reader.frame_step(k)).second) {
      report.skipped.push_back(k);
      continue;
    }
    picked.push_back(k);
  }
  if (!report.skipped.empty()) {
    std::string which;
    for (std::size_t k : report.skipped)
      which += (which.empty() ? "" : ", ") + std::to_string(k);
    spdlog::warn("export: {} frame(s) left out ({}): each at the step of a frame already exported",
                 report.skipped.size(), which);
  }

  FrameVtkOptions fo;
  fo.arc_segments = options.arc_segments;
  fo.network.force_threshold = options.force_threshold;
  // Checked before the first frame is read; the classes themselves need the run's lambdas.
  fo.classes = shape_class_bins(options.class_width, options.class_top, 1.0);
  fo.validate();

  std::error_code ec;
  fs::create_directories(out_dir / "frames", ec);
  if (ec)
    throw std::runtime_error("cannot create " + (out_dir / "frames").string() + ": " +
                             ec.message());

  report.run_pvd = out_dir / "run.pvd";
  const char* kinds[] = {"grains", "centres", "contacts", "walls"};
  // An earlier export's indexes would name files this one overwrites or never writes: gone
  // before the first frame, so a failure midway leaves no index at all.
  std::vector<fs::path> indexes = {report.run_pvd};
  for (const char* kind : kinds)
    indexes.push_back(out_dir / (std::string(kind) + ".pvd"));
  for (const fs::path& index : indexes) {
    fs::remove(index, ec);
    if (ec) throw std::runtime_error("cannot remove " + index.string() + ": " + ec.message());
  }
  std::vector<TimeStep> run_steps, kind_steps[4];
  ContactNetwork network;
  bool classes_set = false;
  for (std::size_t done = 0; done < picked.size(); ++done) {
    const std::size_t k = picked[done];
    const Frame frame = reader.frame(k);
    if (!classes_set) {
      // lambda is static: the first frame read gives the run's largest.
      double largest = 1.0;
      for (double l : frame.lambda)
        largest = std::max(largest, l);
      fo.classes = shape_class_bins(options.class_width, options.class_top, largest);
      classes_set = true;
    }
    build_contact_network(frame, fo.network, network);
    const PolyData data[] = {grain_polygons(frame, network, fo), grain_centres(frame, network, fo),
                             contact_lines(frame, network, fo), wall_lines(frame)};
    ExportedFrame e;
    e.index = k;
    e.step = frame.step;
    e.strain = frame.strain;
    e.time = frame.time;
    e.grains = frame.grains();
    e.contacts = frame.contacts.size();
    const double t = options.time == TimeAxis::Strain ? frame.strain : frame.time;
    const std::string stem = frame_stem(k);
    std::vector<Block> blocks;
    for (int b = 0; b < 4; ++b) {
      const std::string file = stem + "_" + kinds[b] + ".vtp";
      const fs::path path = out_dir / "frames" / file;
      write_polydata(path, data[b], options.encoding);
      e.bytes += fs::file_size(path);
      blocks.push_back({kinds[b], file});
      kind_steps[b].push_back({t, "frames/" + file});
    }
    const fs::path vtm = out_dir / "frames" / (stem + ".vtm");
    write_multiblock(vtm, blocks);
    e.bytes += fs::file_size(vtm);
    run_steps.push_back({t, "frames/" + stem + ".vtm"});
    report.bytes += e.bytes;
    report.frames.push_back(e);
    if (progress) progress(e, done + 1, picked.size());
  }
  // The indexes last: they name only files that are all there.
  write_collection(report.run_pvd, run_steps);
  report.bytes += fs::file_size(report.run_pvd);
  for (int b = 0; b < 4; ++b) {
    const fs::path pvd = out_dir / (std::string(kinds[b]) + ".pvd");
    write_collection(pvd, kind_steps[b]);
    report.bytes += fs::file_size(pvd);
  }
  return report;
}

}  // namespace granular::vtk
