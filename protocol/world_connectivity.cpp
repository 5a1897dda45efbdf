#include "protocol/world_connectivity.hpp"
#include "protocol/capture_frame.hpp"

#include "analysis/contact_network.hpp"
#include "analysis/frame.hpp"

namespace granular {

Connectivity connectivity(const World& world, const std::vector<ContactRecord>& contacts) {
  // Through a Frame, so the shear protocol's rows and the analysis of stored frames count with
  // one definition. Measured once per row, not per step: the copy costs about a step's
  // contact-record assembly (docs/analysis.md, "Cost").
  const Frame frame = capture_frame(world, contacts);
  thread_local ContactNetwork network;
  build_contact_network(frame, NetworkOptions{}, network);
  Connectivity out;
  out.grains = network.grains;
  out.floating = network.floating_grains;
  out.active_pairs = network.carrying_pairs;
  out.coordination = network.coordination;
  return out;
}

}  // namespace granular
