// One Frame (analysis/frame.hpp) as VTK polydata: the grains' outlines, their centres, the
// contacts and the walls (docs/paraview.md lists every array).
//
//  - Grains: one polygon per grain, the outline of its disk or rounded-cap rectangle
//    (geometry/shape.hpp: width d, length lambda d, core axis at `angle`), drawn once at its
//    centre wrapped into the period; a grain across the seam sticks out of the cell, as the
//    periodic sample does. Outline points are Float32 (display geometry; the exact values are
//    the cell data).
//  - Centres: one vertex per grain, the same arrays as point data, plus the axis and length
//    for oriented glyphs.
//  - Contacts: one line per contact point, from centre(a) to centre(a) + branch. The branch is
//    the minimum image (analysis/frame.hpp), so a contact across the periodic boundary is a
//    short line leaving the cell; a wall contact ends at its contact point. The two points of a
//    two-point contact are two lines over the same segment, both `active` when their pair is
//    (the analysis's active contact: the pair's summed normal force above the threshold).
//    Glue bonds (a glued grain's virtual contact with its wall) have no line, though
//    `active_contacts` counts them.
//  - Walls: the bottom and top wall lines over the period, and the period's two vertical
//    edges.
//
// Floating grains and the active contact count are the analysis library's
// (analysis/contact_network.hpp), shape classes its bins (analysis/shape_classes.hpp).
#pragma once

#include "analysis/contact_network.hpp"
#include "analysis/frame.hpp"
#include "analysis/shape_classes.hpp"
#include "vtk_export/vtk_xml.hpp"

namespace granular::vtk {

struct FrameVtkOptions {
  // Straight segments per half turn of an outline: a disk has twice as many, each cap of a
  // rounded-cap rectangle this many (plus its two flat sides).
  int arc_segments = 12;
  ShapeClassBins classes;  // shape_class_bins(...) of the run
  NetworkOptions network;  // the force threshold of an active contact
  // Throws std::invalid_argument naming the bad value.
  void validate() const;
};

inline constexpr int kMinArcSegments = 2;
inline constexpr int kMaxArcSegments = 256;

// The outline of grain i, counter-clockwise, without repeating the first point.
std::vector<Vec2> grain_outline(const Frame& frame, std::size_t i, int arc_segments);

// The frame's scalars (step, time, strain, period, wall levels) as field data, one tuple each.
std::vector<DataArray> frame_field_data(const Frame& frame);

// Each builder validates the frame first (Frame::validate) and throws std::invalid_argument
// for what it refuses. `network` is build_contact_network of the frame with options.network.
PolyData grain_polygons(const Frame& frame, const ContactNetwork& network,
                        const FrameVtkOptions& options);
PolyData grain_centres(const Frame& frame, const ContactNetwork& network,
                       const FrameVtkOptions& options);
PolyData contact_lines(const Frame& frame, const ContactNetwork& network,
                       const FrameVtkOptions& options);
PolyData wall_lines(const Frame& frame);

}  // namespace granular::vtk
