// The Frame (analysis/frame.hpp) of a live World: the bridge from the engine to everything that
// reads samples (the analysis, the pictures, the archive), which never include the engine.
#pragma once

#include <cstdint>
#include <vector>

#include "analysis/frame.hpp"
#include "engine/world.hpp"

namespace granular {

class SimpleShear;

// The frame of a world with exactly two walls (a bottom one, side +1, and a top one, side -1),
// as the study's samples have; `records` from World::contact_records. Throws
// std::invalid_argument when the world does not have that shape.
Frame capture_frame(const World& world, const std::vector<ContactRecord>& records,
                    std::int64_t step = 0, double strain = 0.0);

// The frame of a run as it stands: its world with the contacts, its step and its strain.
Frame capture_frame(const SimpleShear& run);

}  // namespace granular
