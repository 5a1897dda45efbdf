#include "analysis/frame_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace granular {

namespace {

constexpr double kPi = std::numbers::pi;

// Scratch of one analysis, kept between calls so a window of frames allocates once.
struct Workspace {
  ContactNetwork network;
  std::vector<Tensor2> moments;
  std::vector<ClassStress> class_stress;
  std::vector<ClassConnectivity> class_connectivity;
};

double largest_lambda(const Frame& frame) {
  double top = 1.0;
  for (double l : frame.lambda)
    top = std::max(top, l);
  return top;
}

ShapeClassBins bins_for(const AnalysisOptions& o, double largest) {
  return shape_class_bins(o.class_width, o.class_top, largest);
}

// The analysis proper, with the classes fixed by the caller and the frame's branches and grain
// orientations also added to the window's pooled sums when given.
FrameAnalysis analyze(const Frame& frame, const AnalysisOptions& o, const ShapeClassBins& bins,
                      Workspace& ws, FabricAccumulator* pooled,
                      OrientationSums* pooled_orientation) {
  frame.validate();
  FrameAnalysis a;
  a.step = frame.step;
  a.time = frame.time;
  a.strain = frame.strain;
  a.grains = static_cast<int>(frame.grains());
  a.solid_fraction = solid_fraction(frame);

  NetworkOptions net;
  net.force_threshold = o.force_threshold;
  ContactNetwork& nw = ws.network;
  build_contact_network(frame, net, nw);
  a.stress = stress_state(contact_sum(frame, nw.virtuals), frame.volume());
  grain_moments(frame, nw.virtuals, ws.moments);
  Tensor2 sum;
  for (const Tensor2& m : ws.moments)
    sum += m;
  a.particle_stress = stress_state(sum, frame.volume());

  a.contact_points = static_cast<int>(frame.contacts.size());
  a.active_points = nw.active_points;
  a.active_branches = nw.active_branches;
  a.active_wall_contacts = nw.active_wall_contacts;
  a.floating = nw.floating_grains;
  a.carrying_pairs = nw.carrying_pairs;
  a.coordination = nw.coordination;
  a.floating_fraction = nw.floating_fraction();

  FabricAccumulator own(o.bins);
  own.add(frame, nw);
  a.distributions = own.distributions();
  a.moments = own.fit(FitMethod::Moments);
  a.least_squares = own.fit(FitMethod::LeastSquares);
  a.fit = o.fit;
  a.q_over_p_sum = a.anisotropies().q_over_p_sum();
  a.q_over_p_root = a.anisotropies().q_over_p_root();
  if (pooled) pooled->add(frame, nw);

  class_stresses(frame, bins, ws.moments, a.stress, ws.class_stress);
  class_connectivity(frame, nw, bins, ws.class_connectivity);
  double total_area = 0.0;
  std::vector<double> area(static_cast<std::size_t>(bins.count), 0.0);
  for (std::size_t i = 0; i < frame.grains(); ++i) {
    const double g = grain_area(frame, i);
    area[bins.of(frame.lambda[i])] += g;
    total_area += g;
  }
  a.classes.resize(static_cast<std::size_t>(bins.count));
  for (int k = 0; k < bins.count; ++k) {
    ClassAnalysis& c = a.classes[k];
    const ClassStress& s = ws.class_stress[k];
    const ClassConnectivity& z = ws.class_connectivity[k];
    c.lambda_low = bins.low(k);
    c.lambda_high = bins.high(k);
    c.grains = z.grains;
    c.floating = z.floating;
    c.area_fraction = total_area > 0.0 ? area[k] / total_area : 0.0;
    c.coordination = z.coordination;
    c.floating_fraction = z.floating_fraction;
    c.p = s.p;
    c.q = s.q;
    c.q_own = s.q_own;
    c.q_over_p = a.stress.p != 0.0 ? s.q / a.stress.p : 0.0;
    // The last class also holds the lambdas above its top edge (ShapeClassBins::of).
    const double high =
        k + 1 == bins.count ? std::numeric_limits<double>::infinity() : bins.high(k);
    const double low = k == 0 ? -std::numeric_limits<double>::infinity() : bins.low(k);
    OrientationSums cs;
    add_orientations(frame, low, high, cs);
    const GrainOrientation go = orientation_from(cs);
    c.orientation = go.mean_angle;
    c.orientation_order = go.order;
  }

  OrientationSums all;
  all.count.assign(static_cast<std::size_t>(o.bins), 0.0);
  add_orientations(frame, -std::numeric_limits<double>::infinity(),
                   std::numeric_limits<double>::infinity(), all);
  a.orientation = orientation_from(all);
  if (pooled_orientation) {
    OrientationSums& p = *pooled_orientation;
    p.n += all.n;
    p.c += all.c;
    p.s += all.s;
    p.abs_inclination += all.abs_inclination;
    for (std::size_t k = 0; k < all.count.size(); ++k)
      p.count[k] += all.count[k];
  }
  return a;
}

}  // namespace

void AnalysisOptions::validate() const {
  if (bins < 1 || bins > 100000)
    throw std::invalid_argument("analysis: bin count " + std::to_string(bins) +
                                " must be in [1, 100000]");
  if (!(class_width > 0.0) || !std::isfinite(class_width))
    throw std::invalid_argument("analysis: class width " + std::to_string(class_width) +
                                " must be finite and > 0");
  if (!(class_top == 0.0 || (class_top >= 1.0 && std::isfinite(class_top))))
    throw std::invalid_argument("analysis: class top " + std::to_string(class_top) +
                                " must be 0 (from the frames) or a finite lambda >= 1");
  if (!(force_threshold >= 0.0) || !std::isfinite(force_threshold))
    throw std::invalid_argument("analysis: force threshold " + std::to_string(force_threshold) +
                                " must be finite and >= 0");
  if (fit != FitMethod::Moments && fit != FitMethod::LeastSquares)
    throw std::invalid_argument("analysis: unknown fit method " + std::to_string(int(fit)));
}

FrameAnalysis analyze_frame(const Frame& frame, const AnalysisOptions& options) {
  options.validate();
  thread_local Workspace ws;
  return analyze(frame, options, bins_for(options, largest_lambda(frame)), ws, nullptr, nullptr);
}

const ScalarStat& WindowAnalysis::scalar(std::string_view name) const {
  for (const ScalarStat& s : scalars)
    if (s.name == name) return s;
  throw std::invalid_argument("window analysis: no scalar named '" + std::string(name) + "'");
}

WindowAnalysis analyze_window(std::span<const Frame> frames, const AnalysisOptions& options) {
  options.validate();
  if (frames.empty()) throw std::invalid_argument("analysis: a window of 0 frames");
  double largest = 1.0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    if (frames[f].grains() != frames[0].grains())
      throw std::invalid_argument("analysis: frame " + std::to_string(f) + " has " +
                                  std::to_string(frames[f].grains()) + " grains, frame 0 has " +
                                  std::to_string(frames[0].grains()));
    largest = std::max(largest, largest_lambda(frames[f]));
  }
  const ShapeClassBins bins = bins_for(options, largest);
  thread_local Workspace ws;
  FabricAccumulator pooled(options.bins);
  OrientationSums orientation;
  orientation.count.assign(static_cast<std::size_t>(options.bins), 0.0);

  WindowAnalysis w;
  w.frames = static_cast<int>(frames.size());
  w.per_frame.reserve(frames.size());
  for (const Frame& f : frames)
    w.per_frame.push_back(analyze(f, options, bins, ws, &pooled, &orientation));
  w.first_step = frames.front().step;
  w.last_step = frames.back().step;
  w.strain_from = frames.front().strain;
  w.strain_to = frames.back().strain;

  // Mean and spread of every scalar, in the order of for_each_scalar.
  for_each_scalar(w.per_frame.front(), [&](const std::string& name, double, ScalarKind kind) {
    w.scalars.push_back({name, kind, 0.0, 0.0});
  });
  const double n = double(frames.size());
  std::vector<double> c(w.scalars.size(), 0.0), s(w.scalars.size(), 0.0);
  for (const FrameAnalysis& a : w.per_frame) {
    std::size_t i = 0;
    for_each_scalar(a, [&](const std::string&, double v, ScalarKind kind) {
      if (kind == ScalarKind::Plain) {
        w.scalars[i].mean += v;
      } else {
        c[i] += std::cos(2.0 * v);
        s[i] += std::sin(2.0 * v);
      }
      ++i;
    });
  }
  for (std::size_t i = 0; i < w.scalars.size(); ++i) {
    ScalarStat& st = w.scalars[i];
    if (st.kind == ScalarKind::Plain) {
      st.mean /= n;
    } else {
      st.mean = std::isfinite(c[i]) && std::isfinite(s[i])
                    ? axial_angle(c[i], s[i])
                    : std::numeric_limits<double>::quiet_NaN();
    }
  }
  for (const FrameAnalysis& a : w.per_frame) {
    std::size_t i = 0;
    for_each_scalar(a, [&](const std::string&, double v, ScalarKind kind) {
      double d = v - w.scalars[i].mean;
      if (kind == ScalarKind::Axial) d -= kPi * std::floor(d / kPi + 0.5);  // into [-pi/2, pi/2)
      w.scalars[i].std += d * d;
      ++i;
    });
  }
  for (ScalarStat& st : w.scalars)
    st.std = std::sqrt(st.std / n);

  w.distributions = pooled.distributions();
  w.moments = pooled.fit(FitMethod::Moments);
  w.least_squares = pooled.fit(FitMethod::LeastSquares);
  w.fit = options.fit;
  const Anisotropies& sel = w.fit == FitMethod::Moments ? w.moments : w.least_squares;
  w.q_over_p_sum = sel.q_over_p_sum();
  w.q_over_p_root = sel.q_over_p_root();
  w.orientation = orientation_from(orientation);
  return w;
}

}  // namespace granular
