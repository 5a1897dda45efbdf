// VTK XML files written with plain streams: PolyData (.vtp), a multiblock index (.vtm) and a
// time index (.pvd), as https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html
// describes them. ParaView and VTK's own readers open them; nothing here links VTK.
//
// Arrays are written either as appended raw binary (one <AppendedData encoding="raw"> block at
// the end of the file, each array a UInt64 byte count then its bytes in the host's byte order,
// which the file's byte_order names) or as ASCII inside the XML. Binary is the default: a frame
// of 10 000 grains stays a few MiB and is written without formatting a number; ASCII is for
// reading a small file by eye. Values in ASCII are in the shortest form that reads back as the
// same value (std::to_chars), so both forms round-trip every value exactly.
#pragma once

#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace granular::vtk {

enum class Encoding { Binary, Ascii };

// The VTK scalar types the exporter uses.
enum class ScalarType { Float64, Float32, Int64, Int32, Int8, UInt8 };

const char* to_string(ScalarType type);

// One named array of `components` values per tuple, kept as doubles or integers until it is
// written in its ScalarType (integers up to 2^53 are exact in either store).
struct DataArray {
  std::string name;
  ScalarType type = ScalarType::Float64;
  int components = 1;
  std::vector<double> reals;           // for Float64 and Float32
  std::vector<std::int64_t> integers;  // for the integer types

  std::size_t values() const { return is_real() ? reals.size() : integers.size(); }
  std::size_t tuples() const { return values() / static_cast<std::size_t>(components); }
  bool is_real() const { return type == ScalarType::Float64 || type == ScalarType::Float32; }
};

DataArray real_array(std::string name, int components = 1, ScalarType type = ScalarType::Float64);
DataArray integer_array(std::string name, ScalarType type, int components = 1);

// Cells of one kind (vertices, lines or polygons): the points of cell c are
// connectivity[offsets[c-1] .. offsets[c]) (offsets[-1] = 0), VTK's own form.
struct CellBlock {
  std::vector<std::int64_t> connectivity;
  std::vector<std::int64_t> offsets;
  std::size_t size() const { return offsets.size(); }
  // Appends one cell over the points first .. first + count - 1.
  void add_run(std::int64_t first, std::int64_t count);
};

struct PolyData {
  // x, y, z of every point, one after another.
  std::vector<double> points;
  ScalarType point_type = ScalarType::Float64;
  CellBlock verts, lines, polys;
  std::vector<DataArray> point_data, cell_data;
  // Values of the whole dataset (one tuple each), such as the frame's step and strain.
  std::vector<DataArray> field_data;

  std::size_t point_count() const { return points.size() / 3; }
  std::size_t cell_count() const { return verts.size() + lines.size() + polys.size(); }
  std::int64_t add_point(double x, double y, double z = 0.0);
  // Throws std::invalid_argument naming the first array whose length does not match its
  // points, cells or (field data, one value of the dataset each) one tuple, or a cell that
  // names a point that is not there.
  void validate() const;
};

// Writes `data` as a .vtp file. Throws std::invalid_argument for data validate() refuses.
void write_polydata(std::ostream& out, const PolyData& data, Encoding encoding);
// The same into `path`, replacing it; throws std::runtime_error naming the path when it
// cannot be written. Every file here is written under a temporary name and renamed into
// place, so a reader never finds half of one.
void write_polydata(const std::filesystem::path& path, const PolyData& data, Encoding encoding);

// A multiblock file (.vtm) of named .vtp files, their paths relative to the .vtm's folder.
struct Block {
  std::string name;
  std::string file;
};
void write_multiblock(const std::filesystem::path& path, const std::vector<Block>& blocks);

// A ParaView time index (.pvd): one dataset per time value, paths relative to the .pvd's
// folder. ParaView shows the datasets in the order of `timestep`.
struct TimeStep {
  double timestep = 0.0;
  std::string file;
};
void write_collection(const std::filesystem::path& path, const std::vector<TimeStep>& steps);

}  // namespace granular::vtk
