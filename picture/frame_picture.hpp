// SVG pictures of a frame: the sample (grains coloured by activity or by elongation) and the
// force network (bars between the centres of grains in contact, width proportional to the
// normal force), as the paper's figures of samples and force networks. See docs/pictures.md.
//
// The picture is in pixels, y up as in the frame (the writer flips it). What a test or a user
// finds in it:
//  - every grain is one element with class="grain" and data-grain="<index>": a <circle> for a
//    disk, a <rect> with rx = ry = d/2 (a stadium of length lambda d and width d) turned by
//    transform="rotate(-angle in degrees, centre)" for a rounded-cap rectangle (minus: the
//    picture's y axis points down); a grain that crosses the periodic seam is drawn again on the
//    other side with class="grain image"; the sample is clipped to the period;
//  - grains sit in groups <g class="grains floating|active|glued|all"> that carry their style;
//  - one <line class="force"> per force-bearing contact pair (see below), data-contact the
//    index of its first contact in Frame::contacts; a bar that crosses the seam is drawn again
//    from the other side with class="force image";
//  - the wall lines (class="wall") and the period's edges (class="period-edge", dashed).
#pragma once

#include <string>

#include "analysis/frame.hpp"

namespace granular {

enum class GrainColouring {
  Activity,  // floating grains (fewer than 2 active contacts) dark, force-bearing ones light
  Lambda,    // a colour scale by elongation, with its legend
  None,      // outlines only: the backdrop of a force network
};

struct FramePictureOptions {
  GrainColouring colouring = GrainColouring::Activity;
  // Bars between the centres of the two grains of each active contact pair (a grain and the
  // point on the wall for a wall contact), the minimum image across the period. Width
  // F / max F * max_bar_width, F the pair's normal force (the sum over the points of a
  // two-point contact that are active: one bar per pair).
  bool force_network = true;
  double max_bar_width = 0.0;     // in frame length units; 0: 0.4 times the mean diameter
  bool draw_walls = true;         // wall lines and the period's edges (dashed verticals)
  double width_px = 1000.0;       // the picture's width; its height follows the box's aspect
  double active_threshold = 0.0;  // a contact point with fn > threshold is active
  std::string title;              // optional caption, above the sample
};

// The SVG document. Throws std::invalid_argument naming the bad value for a frame that fails
// Frame::validate or bad options.
std::string frame_svg(const Frame& frame, const FramePictureOptions& options = {});

}  // namespace granular
