#include "vtk_export/vtk_xml.hpp"

#include "picture/svg_writer.hpp"

#include <bit>
#include <charconv>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace granular::vtk {

namespace {

std::size_t size_of(ScalarType type) {
  switch (type) {
    case ScalarType::Float64:
    case ScalarType::Int64:
      return 8;
    case ScalarType::Float32:
    case ScalarType::Int32:
      return 4;
    case ScalarType::Int8:
    case ScalarType::UInt8:
      return 1;
  }
  return 8;
}

template <class T>
void put(std::vector<char>& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.insert(bytes.end(), raw, raw + sizeof(T));
}

// The values of `a` in its type, in the host's byte order (the file says which).
std::vector<char> raw_bytes(const DataArray& a) {
  std::vector<char> bytes;
  bytes.reserve(a.values() * size_of(a.type));
  switch (a.type) {
    case ScalarType::Float64:
      for (double v : a.reals)
        put(bytes, v);
      break;
    case ScalarType::Float32:
      for (double v : a.reals)
        put(bytes, static_cast<float>(v));
      break;
    case ScalarType::Int64:
      for (std::int64_t v : a.integers)
        put(bytes, v);
      break;
    case ScalarType::Int32:
      for (std::int64_t v : a.integers)
        put(bytes, static_cast<std::int32_t>(v));
      break;
    case ScalarType::Int8:
      for (std::int64_t v : a.integers)
        put(bytes, static_cast<std::int8_t>(v));
      break;
    case ScalarType::UInt8:
      for (std::int64_t v : a.integers)
        put(bytes, static_cast<std::uint8_t>(v));
      break;
  }
  return bytes;
}

// The shortest text that reads back as the same value (std::to_chars), so ASCII files
// round-trip exactly too.
void ascii_values(std::ostream& out, const DataArray& a) {
  char buf[64];
  const std::size_t n = a.values();
  for (std::size_t k = 0; k < n; ++k) {
    std::to_chars_result r{};
    if (a.type == ScalarType::Float64)
      r = std::to_chars(buf, buf + sizeof buf, a.reals[k]);
    else if (a.type == ScalarType::Float32)
      r = std::to_chars(buf, buf + sizeof buf, static_cast<float>(a.reals[k]));
    else
      r = std::to_chars(buf, buf + sizeof buf, a.integers[k]);
    out << ((k % 12 == 0) ? "\n          " : " ");
    out.write(buf, r.ptr - buf);
  }
  out << "\n        ";
}

class Emitter {
 public:
  Emitter(std::ostream& out, Encoding encoding) : out_(out), encoding_(encoding) {}

  void array(const DataArray& a, const char* indent, bool field = false) {
    out_ << indent << "<DataArray type=\"" << to_string(a.type) << "\" Name=\""
         << svg::escape_attribute(a.name) << '"';
    if (a.components != 1) out_ << " NumberOfComponents=\"" << a.components << '"';
    if (field) out_ << " NumberOfTuples=\"" << a.tuples() << '"';
    if (encoding_ == Encoding::Ascii) {
      out_ << " format=\"ascii\">";
      ascii_values(out_, a);
      out_ << "</DataArray>\n";
      return;
    }
    out_ << " format=\"appended\" offset=\"" << offset_ << "\"/>\n";
    blocks_.push_back(raw_bytes(a));
    offset_ += sizeof(std::uint64_t) + blocks_.back().size();
  }

  // The appended block: `_`, then each array's byte count (UInt64, the header_type) and bytes.
  void appended() {
    if (encoding_ == Encoding::Ascii) return;
    out_ << "  <AppendedData encoding=\"raw\">\n   _";
    for (const std::vector<char>& b : blocks_) {
      const std::uint64_t n = b.size();
      out_.write(reinterpret_cast<const char*>(&n), sizeof n);
      out_.write(b.data(), static_cast<std::streamsize>(b.size()));
    }
    out_ << "\n  </AppendedData>\n";
  }

 private:
  std::ostream& out_;
  Encoding encoding_;
  std::uint64_t offset_ = 0;
  std::vector<std::vector<char>> blocks_;
};

// Int32 while the indices fit (every sample this engine runs): cells cost half the bytes.
DataArray cells_array(const char* name, const std::vector<std::int64_t>& values,
                      std::size_t points) {
  const bool small = points < (std::size_t{1} << 31) && values.size() < (std::size_t{1} << 31);
  DataArray a = integer_array(name, small ? ScalarType::Int32 : ScalarType::Int64);
  a.integers = values;
  return a;
}

void check_array(const DataArray& a, std::size_t tuples, const std::string& where) {
  if (a.components < 1)
    throw std::invalid_argument(where + " array " + a.name + " has " +
                                std::to_string(a.components) + " components");
  if (a.is_real() ? !a.integers.empty() : !a.reals.empty())
    throw std::invalid_argument(where + " array " + a.name +
                                " holds values of the wrong kind for " + to_string(a.type));
  if (a.values() != tuples * static_cast<std::size_t>(a.components))
    throw std::invalid_argument(where + " array " + a.name + " has " + std::to_string(a.values()) +
                                " values, not " + std::to_string(tuples) + " tuples of " +
                                std::to_string(a.components));
}

// Through a temporary name and a rename: an index is never seen half written, and a file
// that could not be written (a stream error, or `write` throwing) leaves nothing behind.
template <class F>
void write_file(const std::filesystem::path& path, F&& write) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + path.string());
    try {
      write(out);
    } catch (...) {
      out.close();
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw;
    }
    out.flush();
    if (!out) {
      out.close();
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw std::runtime_error("write failed: " + path.string());
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error("cannot write " + path.string() + ": " + ec.message());
  }
}

constexpr const char* kByteOrder =
    std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";

}  // namespace

const char* to_string(ScalarType type) {
  switch (type) {
    case ScalarType::Float64:
      return "Float64";
    case ScalarType::Float32:
      return "Float32";
    case ScalarType::Int64:
      return "Int64";
    case ScalarType::Int32:
      return "Int32";
    case ScalarType::Int8:
      return "Int8";
    case ScalarType::UInt8:
      return "UInt8";
  }
  return "Float64";
}

DataArray real_array(std::string name, int components, ScalarType type) {
  DataArray a;
  a.name = std::move(name);
  a.type = type;
  a.components = components;
  return a;
}

DataArray integer_array(std::string name, ScalarType type, int components) {
  DataArray a;
  a.name = std::move(name);
  a.type = type;
  a.components = components;
  return a;
}

void CellBlock::add_run(std::int64_t first, std::int64_t count) {
  for (std::int64_t k = 0; k < count; ++k)
    connectivity.push_back(first + k);
  offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
}

std::int64_t PolyData::add_point(double x, double y, double z) {
  points.push_back(x);
  points.push_back(y);
  points.push_back(z);
  return static_cast<std::int64_t>(point_count() - 1);
}

void PolyData::validate() const {
  if (points.size() % 3 != 0)
    throw std::invalid_argument("points: " + std::to_string(points.size()) +
                                " coordinates, not a multiple of 3");
  if (point_type != ScalarType::Float64 && point_type != ScalarType::Float32)
    throw std::invalid_argument(std::string("points: type ") + to_string(point_type) +
                                " is not a real type");
  const std::int64_t n = static_cast<std::int64_t>(point_count());
  const std::pair<const char*, const CellBlock*> blocks[] = {
      {"verts", &verts}, {"lines", &lines}, {"polys", &polys}};
  for (const auto& [name, b] : blocks) {
    std::int64_t last = 0;
    for (std::int64_t o : b->offsets) {
      if (o < last || o > static_cast<std::int64_t>(b->connectivity.size()))
        throw std::invalid_argument(std::string(name) + ": offset " + std::to_string(o) +
                                    " is out of order or past the connectivity");
      last = o;
    }
    if (last != static_cast<std::int64_t>(b->connectivity.size()))
      throw std::invalid_argument(std::string(name) + ": the last offset " + std::to_string(last) +
                                  " leaves connectivity unused");
    for (std::int64_t p : b->connectivity)
      if (p < 0 || p >= n)
        throw std::invalid_argument(std::string(name) + ": point " + std::to_string(p) +
                                    " does not exist (" + std::to_string(n) + " points)");
  }
  for (const DataArray& a : point_data)
    check_array(a, point_count(), "point data");
  for (const DataArray& a : cell_data)
    check_array(a, cell_count(), "cell data");
  for (const DataArray& a : field_data)
    check_array(a, 1, "field data");
}

void write_polydata(std::ostream& out, const PolyData& data, Encoding encoding) {
  data.validate();
  Emitter e(out, encoding);
  out << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"" << kByteOrder
      << "\" header_type=\"UInt64\">\n"
      << "  <PolyData>\n";
  if (!data.field_data.empty()) {
    out << "    <FieldData>\n";
    for (const DataArray& a : data.field_data)
      e.array(a, "      ", true);
    out << "    </FieldData>\n";
  }
  out << "    <Piece NumberOfPoints=\"" << data.point_count() << "\" NumberOfVerts=\""
      << data.verts.size() << "\" NumberOfLines=\"" << data.lines.size()
      << "\" NumberOfStrips=\"0\" NumberOfPolys=\"" << data.polys.size() << "\">\n";
  const auto section = [&](const char* tag, const std::vector<DataArray>& arrays) {
    if (arrays.empty()) return;
    out << "      <" << tag << ">\n";
    for (const DataArray& a : arrays)
      e.array(a, "        ");
    out << "      </" << tag << ">\n";
  };
  section("PointData", data.point_data);
  section("CellData", data.cell_data);
  DataArray points = real_array("Points", 3, data.point_type);
  points.reals = data.points;
  out << "      <Points>\n";
  e.array(points, "        ");
  out << "      </Points>\n";
  const std::pair<const char*, const CellBlock*> blocks[] = {
      {"Verts", &data.verts}, {"Lines", &data.lines}, {"Polys", &data.polys}};
  for (const auto& [tag, b] : blocks) {
    if (b->size() == 0) continue;
    out << "      <" << tag << ">\n";
    e.array(cells_array("connectivity", b->connectivity, data.point_count()), "        ");
    e.array(cells_array("offsets", b->offsets, data.point_count()), "        ");
    out << "      </" << tag << ">\n";
  }
  out << "    </Piece>\n  </PolyData>\n";
  e.appended();
  out << "</VTKFile>\n";
}

void write_polydata(const std::filesystem::path& path, const PolyData& data, Encoding encoding) {
  // Straight to the file: write_file removes what a refused dataset had begun.
  write_file(path, [&](std::ostream& out) { write_polydata(out, data, encoding); });
}

void write_multiblock(const std::filesystem::path& path, const std::vector<Block>& blocks) {
  write_file(path, [&](std::ostream& out) {
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"vtkMultiBlockDataSet\" version=\"1.0\" byte_order=\"" << kByteOrder
        << "\" header_type=\"UInt64\">\n"
        << "  <vtkMultiBlockDataSet>\n";
    for (std::size_t k = 0; k < blocks.size(); ++k)
      out << "    <DataSet index=\"" << k << "\" name=\"" << svg::escape_attribute(blocks[k].name)
          << "\" file=\"" << svg::escape_attribute(blocks[k].file) << "\"/>\n";
    out << "  </vtkMultiBlockDataSet>\n</VTKFile>\n";
  });
}

void write_collection(const std::filesystem::path& path, const std::vector<TimeStep>& steps) {
  write_file(path, [&](std::ostream& out) {
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"" << kByteOrder
        << "\">\n  <Collection>\n";
    char buf[64];
    for (const TimeStep& s : steps) {
      const auto r = std::to_chars(buf, buf + sizeof buf, s.timestep);
      out << "    <DataSet timestep=\"" << std::string_view(buf, r.ptr - buf)
          << "\" part=\"0\" file=\"" << svg::escape_attribute(s.file) << "\"/>\n";
    }
    out << "  </Collection>\n</VTKFile>\n";
  });
}

}  // namespace granular::vtk
