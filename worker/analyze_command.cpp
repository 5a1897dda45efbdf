#include "worker/analyze_command.hpp"
#include "protocol/capture_frame.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/analysis_json.hpp"
#include "analysis/frame_analysis.hpp"
#include "archive/archive.hpp"
#include "picture/frame_picture.hpp"
#include "picture/polar_plot.hpp"
#include "protocol/simple_shear.hpp"
#include "study/study_error.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"

namespace granular {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
constexpr double kPi = std::numbers::pi;

struct AnalyzeArgs {
  std::vector<std::string> runs;
  std::string study;
  std::string what = "all";
  int bins = 36;
  double class_width = 1.0;
  double class_top = 0.0;
  double threshold = 0.0;
  std::string fit = "moments";
  std::string csv, svg;
  bool frame_last = false;
  // Archives (RUN.h5): which of their frames.
  double strain = -1.0;       // the frame nearest this strain; < 0: the last frame
  double from_strain = -1.0;  // every frame from this strain on, as a window; < 0: off
};

struct Input {
  std::string name;  // the run's name (study/study_runs.hpp run_name)
  fs::path file;
  Frame frame;
};

// The state file of RUN: RUN itself, or RUN.final (the end of a finished run), or
// RUN.checkpoint (the last checkpoint of a run still going or stopped).
fs::path state_file(const std::string& run) {
  for (const std::string& candidate : {run, run + ".final", run + ".checkpoint"})
    if (fs::is_regular_file(candidate)) return candidate;
  throw std::runtime_error("no run state at " + run + " (tried it, " + run + ".final and " + run +
                           ".checkpoint)");
}

std::vector<StudyRun> study_runs(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read study file " + path);
  std::stringstream text;
  text << in.rdbuf();
  try {
    return expand_study(parse_study_json(text.str()));
  } catch (const StudyError& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

bool is_archive(const std::string& run) {
  return fs::path(run).extension() == ".h5";
}

// Frames of a run's HDF5 archive (docs/archive.md): the one nearest --strain (the last by
// default), or every frame from --from-strain on.
std::vector<Input> load_archive(const std::string& path, const AnalyzeArgs& a) {
  const archive::Reader reader = archive::Reader::open(path);
  const std::size_t count = reader.frame_count();
  if (count == 0) throw std::runtime_error(path + " holds no frame");
  std::vector<std::size_t> picked;
  if (a.from_strain >= 0.0) {
    for (std::size_t k = 0; k < count; ++k)
      if (reader.frame_strain(k) + 1e-12 >= a.from_strain) picked.push_back(k);
    if (picked.empty())
      throw std::runtime_error(path +
                               " has no frame at strain >= " + std::to_string(a.from_strain));
  } else {
    picked.push_back(a.strain >= 0.0 ? reader.frame_at_strain(a.strain) : count - 1);
  }
  std::vector<Input> out;
  for (std::size_t k : picked) {
    Input in;
    in.frame = reader.frame(k);
    char strain[32];
    std::snprintf(strain, sizeof strain, "%.4f", in.frame.strain);
    in.name = reader.header().run_name + "-strain" + strain;
    in.file = path;
    out.push_back(std::move(in));
  }
  return out;
}

// The frame of a stored run state, the run's parameters found in the study by its name.
Input load(const std::string& run, const std::vector<StudyRun>& runs) {
  Input in;
  in.file = state_file(run);
  in.name = in.file.stem().string();  // <name>.final or <name>.checkpoint
  const RunParams* params = nullptr;
  std::string names;
  for (const StudyRun& r : runs) {
    names += (names.empty() ? "" : ", ") + r.name;
    if (r.name == in.name) params = &r.params;
  }
  if (!params)
    throw std::runtime_error("the study has no run named " + in.name + " (it has " + names + ")");
  std::ifstream f(in.file, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + in.file.string());
  const SimpleShear s = SimpleShear::load_checkpoint(f, *params);
  in.frame = capture_frame(s);
  return in;
}

std::string cell(double v) {
  if (!std::isfinite(v)) return "";  // not determined
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

template <class F>
void write_file(const fs::path& path, F&& write) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  write(out);
  if (!out) throw std::runtime_error("write failed: " + path.string());
  spdlog::info("wrote {}", path.string());
}

// Bin values, the selected fit at the bin centres, and the grain orientation density.
void write_distributions_csv(const fs::path& path, const AngularDistributions& d,
                             const Anisotropies& fit, const GrainOrientation& orientation) {
  write_file(path, [&](std::ostream& o) {
    o << "bin,theta,theta_deg,count,probability,radial_force,orthoradial_force,length,"
         "probability_fit,radial_force_fit,orthoradial_force_fit,length_fit,orientation\n";
    for (int k = 0; k < d.bins; ++k) {
      const double t = d.centre(k);
      o << k << ',' << cell(t) << ',' << cell(t * 180.0 / kPi) << ',' << cell(d.count[k]) << ','
        << cell(d.probability[k]) << ',' << cell(d.radial_force[k]) << ','
        << cell(d.orthoradial_force[k]) << ',' << cell(d.length[k]) << ','
        << cell(fit.branch.cosine_form(t)) << ',' << cell(fit.radial_force.cosine_form(t)) << ','
        << cell(fit.orthoradial_force.sine_form(t)) << ',' << cell(fit.length.cosine_form(t)) << ','
        << cell(orientation.distribution[k]) << '\n';
    }
  });
}

void write_classes_csv(const fs::path& path, const std::vector<ClassAnalysis>& classes) {
  write_file(path, [&](std::ostream& o) {
    o << "class,lambda_low,lambda_high,grains,floating,area_fraction,coordination,"
         "floating_fraction,p,q,q_own,q_over_p,orientation,orientation_order\n";
    for (std::size_t k = 0; k < classes.size(); ++k) {
      const ClassAnalysis& c = classes[k];
      o << k << ',' << cell(c.lambda_low) << ',' << cell(c.lambda_high) << ',' << c.grains << ','
        << c.floating << ',' << cell(c.area_fraction) << ',' << cell(c.coordination) << ','
        << cell(c.floating_fraction) << ',' << cell(c.p) << ',' << cell(c.q) << ',' << cell(c.q_own)
        << ',' << cell(c.q_over_p) << ',' << cell(c.orientation) << ',' << cell(c.orientation_order)
        << '\n';
    }
  });
}

void write_scalars_csv(const fs::path& path, const FrameAnalysis& a) {
  write_file(path, [&](std::ostream& o) {
    o << "name,value\n";
    for_each_scalar(a, [&](const std::string& name, double v, ScalarKind) {
      o << name << ',' << cell(v) << '\n';
    });
  });
}

void write_window_scalars_csv(const fs::path& path, const WindowAnalysis& w) {
  write_file(path, [&](std::ostream& o) {
    o << "name,mean,std\n";
    for (const ScalarStat& s : w.scalars)
      o << s.name << ',' << cell(s.mean) << ',' << cell(s.std) << '\n';
  });
}

// A polar plot of one distribution with its fit. Bins without branches have no conditional
// mean; the picture draws them at 0 (the JSON and CSV leave them empty).
PolarSeries series(std::string label, const std::vector<double>& values, const FourierFit& fit,
                   bool sine_form) {
  PolarSeries s;
  s.label = std::move(label);
  s.values = values;
  for (double& v : s.values)
    if (!std::isfinite(v)) v = 0.0;
  const bool fitted = std::isfinite(fit.mean) && std::isfinite(fit.a) && std::isfinite(fit.theta);
  s.mean = fitted ? fit.mean : 0.0;
  s.a = fitted ? fit.a : 0.0;
  s.theta = fitted ? fit.theta : 0.0;
  s.sine_form = sine_form;
  return s;
}

void write_pictures(const fs::path& dir, const std::string& stem, const Frame* frame,
                    const AngularDistributions& d, const Anisotropies& fit,
                    const GrainOrientation& orientation, AnalysisSection sections,
                    double threshold) {
  auto has = [&](AnalysisSection s) {
    return (static_cast<unsigned>(sections) & static_cast<unsigned>(s)) != 0;
  };
  char strain[32] = "";
  if (frame) std::snprintf(strain, sizeof strain, ", strain %.3f", frame->strain);
  if (frame) {
    FramePictureOptions o;
    o.title = stem + strain + ": floating grains dark, force network";
    o.active_threshold = threshold;
    write_file(dir / (stem + "-frame.svg"),
               [&](std::ostream& out) { out << frame_svg(*frame, o); });
  }
  if (has(AnalysisSection::Fabric)) {
    struct Plot {
      const char* file;
      const char* title;
      PolarSeries s;
    };
    const Plot plots[] = {
        {"-branches.svg", "P_B(theta)", series("P_B", d.probability, fit.branch, false)},
        {"-radial-force.svg", "<f'_n>(theta)",
         series("<f'_n>", d.radial_force, fit.radial_force, false)},
        {"-orthoradial-force.svg", "<f'_t>(theta)",
         series("<f'_t>", d.orthoradial_force, fit.orthoradial_force, true)},
        {"-length.svg", "<l>(theta)", series("<l>", d.length, fit.length, false)},
    };
    for (const Plot& p : plots) {
      PolarPlotOptions o;
      o.title = stem + strain + ": " + p.title;
      write_file(dir / (stem + p.file),
                 [&](std::ostream& out) { out << polar_plot_svg({p.s}, o); });
    }
  }
  if (has(AnalysisSection::Orientation) && orientation.grains > 0) {
    // The density of axes with its second-order form (1/pi)(1 + 2 S cos 2(phi - phi_u)),
    // whose doubled-angle moment is the order S along phi_u.
    FourierFit f;
    f.mean = 1.0 / kPi;
    f.a = 2.0 * orientation.order;
    f.theta = orientation.mean_angle;
    PolarPlotOptions o;
    o.title = stem + strain + ": orientation of the elongated grains";
    write_file(dir / (stem + "-orientation.svg"), [&](std::ostream& out) {
      out << polar_plot_svg({series("P(phi)", orientation.distribution, f, false)}, o);
    });
  }
}

int analyze(const AnalyzeArgs& a) {
  AnalysisOptions options;
  options.bins = a.bins;
  options.class_width = a.class_width;
  options.class_top = a.class_top;
  options.force_threshold = a.threshold;
  options.fit = fit_method_from_string(a.fit);
  options.validate();
  const AnalysisSection sections = analysis_section_from_string(a.what);

  std::vector<StudyRun> runs;
  for (const std::string& run : a.runs)
    if (!is_archive(run) && a.study.empty())
      throw std::runtime_error("--study is needed for the run state " + run +
                               " (an archive, RUN.h5, carries its own study)");
  if (!a.study.empty()) runs = study_runs(a.study);
  std::vector<Input> inputs;
  const std::size_t first = a.frame_last ? a.runs.size() - 1 : 0;
  for (std::size_t i = first; i < a.runs.size(); ++i) {
    if (is_archive(a.runs[i])) {
      for (Input& in : load_archive(a.runs[i], a))
        inputs.push_back(std::move(in));
    } else {
      inputs.push_back(load(a.runs[i], runs));
    }
  }
  std::vector<Frame> frames;
  for (const Input& in : inputs)
    frames.push_back(in.frame);
  // One call for all: the frames then share their shape classes.
  const WindowAnalysis w = analyze_window(frames, options);

  json out = {{"study", a.study}, {"what", a.what}, {"options", to_json(options)}};
  json list = json::array();
  for (std::size_t i = 0; i < inputs.size(); ++i)
    list.push_back({{"run", inputs[i].name},
                    {"file", inputs[i].file.string()},
                    {"analysis", to_json(w.per_frame[i], sections)}});
  out["frames"] = list;
  if (inputs.size() > 1) out["window"] = to_json(w, sections);

  if (!a.csv.empty()) {
    const fs::path dir(a.csv);
    fs::create_directories(dir);
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      const FrameAnalysis& f = w.per_frame[i];
      const std::string& stem = inputs[i].name;
      write_scalars_csv(dir / (stem + "-scalars.csv"), f);
      write_distributions_csv(dir / (stem + "-distributions.csv"), f.distributions,
                              f.anisotropies(), f.orientation);
      write_classes_csv(dir / (stem + "-classes.csv"), f.classes);
    }
    if (inputs.size() > 1) {
      write_window_scalars_csv(dir / "window-scalars.csv", w);
      write_distributions_csv(dir / "window-distributions.csv", w.distributions,
                              w.fit == FitMethod::Moments ? w.moments : w.least_squares,
                              w.orientation);
    }
  }
  if (!a.svg.empty()) {
    const fs::path dir(a.svg);
    fs::create_directories(dir);
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      const FrameAnalysis& f = w.per_frame[i];
      write_pictures(dir, inputs[i].name, &inputs[i].frame, f.distributions, f.anisotropies(),
                     f.orientation, sections, a.threshold);
    }
    if (inputs.size() > 1)
      write_pictures(dir, "window", nullptr, w.distributions,
                     w.fit == FitMethod::Moments ? w.moments : w.least_squares, w.orientation,
                     sections, a.threshold);
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace

void register_analyze_command(CLI::App& app) {
  auto args = std::make_shared<AnalyzeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "analyze", "Microstructure of stored runs: stress, fabric, shape classes, orientation");
  cmd->add_option("run", args->runs,
                  "Run state files (<out>/<name>.final or .checkpoint, or <out>/<name>) or run "
                  "archives (RUN.h5, e.g. from the server's data folder); several make a window")
      ->required();
  cmd->add_option("--study", args->study,
                  "The study file the runs were made from (not needed for archives)");
  cmd->add_option("--strain", args->strain,
                  "Archives: the frame nearest this strain (default: the last)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--from-strain", args->from_strain,
                  "Archives: every frame from this strain on, analysed as a window")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--what", args->what, "all, stress, fabric, classes or orientation")
      ->check(CLI::IsMember({"all", "stress", "fabric", "classes", "orientation"}));
  cmd->add_option("--bins", args->bins, "Angular bins on [0, pi) (default 36)");
  cmd->add_option("--class-width", args->class_width, "Width of the lambda classes (default 1)");
  cmd->add_option("--class-top", args->class_top,
                  "Top of the last lambda class (default: the largest lambda)");
  cmd->add_option("--threshold", args->threshold,
                  "Normal force above which a contact is active (default 0)");
  cmd->add_option("--fit", args->fit, "moments (default) or least_squares")
      ->check(CLI::IsMember({"moments", "least_squares"}));
  cmd->add_option("--csv", args->csv, "Folder for CSV of the distributions, classes, scalars");
  cmd->add_option("--svg", args->svg, "Folder for pictures: sample, force network, polar plots");
  cmd->add_flag("--frame-last", args->frame_last, "Only the last RUN given");
  cmd->callback([args] {
    try {
      std::exit(analyze(*args));
    } catch (const std::exception& e) {
      std::cerr << "error: analyze: " << e.what() << "\n";
      std::exit(2);
    }
  });
}

}  // namespace granular
