#include "analysis/contact_network.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace granular {

void NetworkOptions::validate() const {
  if (!(force_threshold >= 0.0) || !std::isfinite(force_threshold))
    throw std::invalid_argument("contact network: force threshold " +
                                std::to_string(force_threshold) + " must be finite and >= 0");
}

void build_contact_network(const Frame& frame, const NetworkOptions& options, ContactNetwork& out) {
  options.validate();
  const double threshold = options.force_threshold;
  const std::size_t n = frame.grains();
  const std::vector<FrameContact>& cs = frame.contacts;
  out.pairs.clear();
  out.active.assign(n, 0);
  out.z.assign(n, 0);
  out.floating.assign(n, 0);
  out.grains = static_cast<int>(n);
  out.floating_grains = out.active_points = out.active_branches = 0;
  out.active_wall_contacts = out.carrying_pairs = 0;
  out.coordination = 0.0;

  // Pairs: runs of adjacent points with the same (a, b).
  for (std::size_t k = 0; k < cs.size(); ++k) {
    const FrameContact& c = cs[k];
    if (c.fn > threshold) ++out.active_points;
    if (!out.pairs.empty()) {
      ContactPair& last = out.pairs.back();
      if (last.a == c.a && last.b == c.b && std::size_t(last.first + last.points) == k) {
        ++last.points;
        last.fn += c.fn;
        last.force += c.force();
        continue;
      }
    }
    ContactPair p;
    p.a = c.a;
    p.b = c.b;
    p.first = static_cast<std::int32_t>(k);
    p.fn = c.fn;
    p.force = c.force();
    out.pairs.push_back(p);
  }
  for (ContactPair& p : out.pairs) {
    p.active = p.fn > threshold;
    if (!p.active) continue;
    ++out.active[p.a];
    if (p.with_wall()) {
      ++out.active_wall_contacts;
    } else {
      ++out.active[p.b];
      ++out.active_branches;
    }
  }
  virtual_contacts(frame, out.scratch, out.virtuals);
  for (const VirtualContact& v : out.virtuals) {
    if (!(v.fn() > threshold)) continue;
    ++out.active[v.grain];
    ++out.active_wall_contacts;
  }
  for (std::size_t i = 0; i < n; ++i) {
    out.floating[i] = out.active[i] < 2 ? 1 : 0;
    out.floating_grains += out.floating[i];
  }
  for (const ContactPair& p : out.pairs) {
    if (!p.active || p.with_wall() || out.floating[p.a] || out.floating[p.b]) continue;
    ++out.carrying_pairs;
    ++out.z[p.a];
    ++out.z[p.b];
  }
  const int carrying = out.grains - out.floating_grains;
  out.coordination = carrying > 0 ? 2.0 * out.carrying_pairs / carrying : 0.0;
}

void class_connectivity(const Frame& frame, const ContactNetwork& network,
                        const ShapeClassBins& bins, std::vector<ClassConnectivity>& out) {
  out.assign(static_cast<std::size_t>(bins.count), ClassConnectivity{});
  // Sums of z_i over the non-floating grains of each class, kept in coordination until the end.
  for (std::size_t i = 0; i < frame.grains(); ++i) {
    ClassConnectivity& c = out[bins.of(frame.lambda[i])];
    ++c.grains;
    if (network.floating[i])
      ++c.floating;
    else
      c.coordination += network.z[i];
  }
  for (ClassConnectivity& c : out) {
    const int carrying = c.grains - c.floating;
    c.coordination = carrying > 0 ? c.coordination / carrying : 0.0;
    c.floating_fraction = c.grains > 0 ? double(c.floating) / c.grains : 0.0;
  }
}

}  // namespace granular
