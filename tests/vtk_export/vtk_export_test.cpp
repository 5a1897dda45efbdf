// The VTK export (vtk_export/): files read back here with an XML parser and a decoder of the
// appended binary block written from VTK's format description, so a mistake in the offsets or
// byte counts fails here; tests/vtk_export/read_back_test.py reads the same files with VTK's
// own readers.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "analysis/contact_network.hpp"
#include "archive/archive.hpp"
#include "tests/support/archive_fixtures.hpp"
#include "vtk_export/frame_vtk.hpp"
#include "vtk_export/run_export.hpp"
#include "vtk_export/vtk_xml.hpp"

namespace granular::vtk {
namespace {

namespace fs = std::filesystem;
using archive::testing::bits;
using archive::testing::contains;
using archive::testing::hand_frame;
using archive::testing::hand_header;
using archive::testing::TempDir;

// A .vtp file read back: the Piece's counts and every array by "Section/name" (Points,
// Polys/connectivity, CellData/fn, FieldData/step, ...), as doubles (every integer written
// is exact in a double).
struct Vtp {
  std::map<std::string, long long> counts;  // NumberOfPoints, NumberOfPolys, ...
  std::map<std::string, std::vector<double>> arrays;
  std::map<std::string, int> components;
  const std::vector<double>& at(const std::string& key) const {
    const auto it = arrays.find(key);
    if (it == arrays.end()) throw std::runtime_error("no array " + key);
    return it->second;
  }
};

std::string file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <class T>
std::vector<double> decode(const char* p, std::uint64_t bytes) {
  std::vector<double> out;
  for (std::uint64_t k = 0; k + sizeof(T) <= bytes; k += sizeof(T)) {
    T v;
    std::memcpy(&v, p + k, sizeof(T));
    out.push_back(static_cast<double>(v));
  }
  return out;
}

std::vector<double> decode_raw(const std::string& type, const char* p, std::uint64_t bytes) {
  if (type == "Float64") return decode<double>(p, bytes);
  if (type == "Float32") return decode<float>(p, bytes);
  if (type == "Int64") return decode<std::int64_t>(p, bytes);
  if (type == "Int32") return decode<std::int32_t>(p, bytes);
  if (type == "Int8") return decode<std::int8_t>(p, bytes);
  if (type == "UInt8") return decode<std::uint8_t>(p, bytes);
  throw std::runtime_error("unknown type " + type);
}

Vtp read_vtp(const fs::path& path) {
  const std::string text = file_text(path);
  // The XML before the appended block, closed, is a document of its own; the block's bytes
  // start after its '_'.
  const std::size_t appended = text.find("<AppendedData");
  std::string xml = text;
  std::string raw;
  if (appended != std::string::npos) {
    xml = text.substr(0, appended) + "</VTKFile>\n";
    const std::size_t underscore = text.find('_', appended);
    raw = text.substr(underscore + 1);
  }
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str()) != tinyxml2::XML_SUCCESS)
    throw std::runtime_error(path.string() + ": not XML: " + doc.ErrorStr());
  const tinyxml2::XMLElement* root = doc.FirstChildElement("VTKFile");
  if (!root || std::string(root->Attribute("type")) != "PolyData" ||
      std::string(root->Attribute("header_type")) != "UInt64")
    throw std::runtime_error(path.string() + ": not a PolyData file with UInt64 headers");
  const tinyxml2::XMLElement* poly = root->FirstChildElement("PolyData");
  Vtp out;
  const auto read_arrays = [&](const tinyxml2::XMLElement* section, const std::string& prefix) {
    for (const auto* a = section->FirstChildElement("DataArray"); a;
         a = a->NextSiblingElement("DataArray")) {
      const std::string name = a->Attribute("Name") ? a->Attribute("Name") : "";
      const std::string type = a->Attribute("type");
      const std::string format = a->Attribute("format");
      std::vector<double> values;
      if (format == "appended") {
        const std::uint64_t offset = a->Unsigned64Attribute("offset");
        std::uint64_t bytes = 0;
        std::memcpy(&bytes, raw.data() + offset, sizeof bytes);
        if (offset + 8 + bytes > raw.size()) throw std::runtime_error(name + ": past the block");
        values = decode_raw(type, raw.data() + offset + 8, bytes);
      } else {
        std::istringstream in(a->GetText() ? a->GetText() : "");
        std::string word;
        while (in >> word)
          values.push_back(std::strtod(word.c_str(), nullptr));  // subnormals too
      }
      const std::string key = prefix.empty() ? name : prefix + "/" + name;
      out.arrays[key] = values;
      out.components[key] = a->IntAttribute("NumberOfComponents", 1);
    }
  };
  if (const auto* field = poly->FirstChildElement("FieldData")) read_arrays(field, "FieldData");
  const tinyxml2::XMLElement* piece = poly->FirstChildElement("Piece");
  for (const char* c :
       {"NumberOfPoints", "NumberOfVerts", "NumberOfLines", "NumberOfStrips", "NumberOfPolys"})
    out.counts[c] = piece->Int64Attribute(c);
  for (const char* s : {"PointData", "CellData", "Verts", "Lines", "Polys"})
    if (const auto* e = piece->FirstChildElement(s)) read_arrays(e, s);
  read_arrays(piece->FirstChildElement("Points"), "");
  return out;
}

// An archive of three hand-made frames (4 grains, 5 contacts; docs of hand_frame).
fs::path hand_archive(const TempDir& dir) {
  const fs::path path = dir / "run.h5";
  archive::Writer w = archive::Writer::create(path, hand_header());
  for (std::int64_t step : {10, 20, 30})
    w.append_frame(hand_frame(step, 5));
  w.finish();
  return path;
}

ExportReport export_to(const fs::path& archive, const fs::path& out, ExportOptions o = {}) {
  return export_run(archive, out, o);
}

void expect_same_bits(const std::vector<double>& got, const std::vector<double>& want,
                      const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t k = 0; k < got.size(); ++k)
    EXPECT_EQ(bits(got[k]), bits(want[k]))
        << what << " [" << k << "]: " << got[k] << " vs " << want[k];
}

TEST(VtkExport, CountsAreTheArchives) {
  TempDir dir;
  const fs::path archive = hand_archive(dir);
  const ExportReport r = export_to(archive, dir / "vtk");
  ASSERT_EQ(r.frames.size(), 3u);
  const archive::Reader reader = archive::Reader::open(archive);
  for (std::size_t k = 0; k < 3; ++k) {
    const Frame f = reader.frame(k);
    char stem[16];
    std::snprintf(stem, sizeof stem, "%06zu", k);
    const fs::path frames = dir / "vtk" / "frames";
    const Vtp grains = read_vtp(frames / (std::string(stem) + "_grains.vtp"));
    const Vtp centres = read_vtp(frames / (std::string(stem) + "_centres.vtp"));
    const Vtp contacts = read_vtp(frames / (std::string(stem) + "_contacts.vtp"));
    const Vtp walls = read_vtp(frames / (std::string(stem) + "_walls.vtp"));
    EXPECT_EQ(grains.counts.at("NumberOfPolys"), static_cast<long long>(f.grains()));
    EXPECT_EQ(centres.counts.at("NumberOfVerts"), static_cast<long long>(f.grains()));
    EXPECT_EQ(centres.counts.at("NumberOfPoints"), static_cast<long long>(f.grains()));
    EXPECT_EQ(contacts.counts.at("NumberOfLines"), static_cast<long long>(f.contacts.size()));
    EXPECT_EQ(contacts.counts.at("NumberOfPoints"), 2 * static_cast<long long>(f.contacts.size()));
    EXPECT_EQ(walls.counts.at("NumberOfLines"), 4);  // two walls, two period edges
    EXPECT_EQ(grains.at("FieldData/step")[0], double(f.step));
    EXPECT_EQ(bits(contacts.at("FieldData/strain")[0]), bits(f.strain));
    EXPECT_EQ(r.frames[k].grains, f.grains());
    EXPECT_EQ(r.frames[k].contacts, f.contacts.size());
  }
  // The time index: one entry per frame, its time value the frame's strain.
  tinyxml2::XMLDocument pvd;
  ASSERT_EQ(pvd.LoadFile((dir / "vtk" / "run.pvd").c_str()), tinyxml2::XML_SUCCESS);
  int entries = 0;
  for (const auto* d = pvd.FirstChildElement("VTKFile")
                           ->FirstChildElement("Collection")
                           ->FirstChildElement("DataSet");
       d; d = d->NextSiblingElement("DataSet"), ++entries) {
    EXPECT_EQ(bits(d->DoubleAttribute("timestep")), bits(reader.frame_strain(entries)));
    EXPECT_TRUE(fs::exists(dir / "vtk" / d->Attribute("file"))) << d->Attribute("file");
  }
  EXPECT_EQ(entries, 3);
  for (const char* kind : {"grains.pvd", "centres.pvd", "contacts.pvd", "walls.pvd"})
    EXPECT_TRUE(fs::exists(dir / "vtk" / kind)) << kind;
}

TEST(VtkExport, ValuesRoundTripInBinaryAndAscii) {
  TempDir dir;
  const fs::path archive = hand_archive(dir);
  ExportOptions ascii;
  ascii.encoding = Encoding::Ascii;
  ascii.frames = "1";
  export_to(archive, dir / "bin", {.frames = "1"});
  export_to(archive, dir / "txt", ascii);
  const Frame f = archive::Reader::open(archive).frame(1);
  ContactNetwork net;
  build_contact_network(f, {}, net);
  for (const char* out : {"bin", "txt"}) {
    SCOPED_TRACE(out);
    const fs::path frames = dir / out / "frames";
    const Vtp centres = read_vtp(frames / "000001_centres.vtp");
    const Vtp grains = read_vtp(frames / "000001_grains.vtp");
    const Vtp contacts = read_vtp(frames / "000001_contacts.vtp");
    std::vector<double> x, diameter, lambda, angle, velocity, omega, glued, floating, grain;
    for (std::size_t i = 0; i < f.grains(); ++i) {
      x.insert(x.end(), {f.period().wrap(f.position[i].x()), f.position[i].y(), 0.0});
      diameter.push_back(f.diameter[i]);
      lambda.push_back(f.lambda[i]);
      angle.push_back(f.angle[i]);
      velocity.insert(velocity.end(), {f.velocity[i].x(), f.velocity[i].y(), 0.0});
      omega.push_back(f.angular_velocity[i]);
      glued.push_back(f.glued[i]);
      floating.push_back(net.floating[i]);
      grain.push_back(double(i));
    }
    expect_same_bits(centres.at("Points"), x, "centres");
    for (const char* section : {"PointData", "CellData"}) {
      const Vtp& v = std::string(section) == "PointData" ? centres : grains;
      const std::string s = std::string(section) + "/";
      expect_same_bits(v.at(s + "diameter"), diameter, s + "diameter");
      expect_same_bits(v.at(s + "lambda"), lambda, s + "lambda");
      expect_same_bits(v.at(s + "angle"), angle, s + "angle");
      expect_same_bits(v.at(s + "velocity"), velocity, s + "velocity");
      expect_same_bits(v.at(s + "angular_velocity"), omega, s + "angular_velocity");
      EXPECT_EQ(v.at(s + "glued"), glued);
      EXPECT_EQ(v.at(s + "floating"), floating);
      EXPECT_EQ(v.at(s + "grain"), grain);
      EXPECT_EQ(v.components.at(s + "velocity"), 3);
    }
    std::vector<double> fn, ft, gap, normal, force, a, b;
    for (const FrameContact& c : f.contacts) {
      fn.push_back(c.fn);
      ft.push_back(c.ft);
      gap.push_back(c.gap);
      normal.insert(normal.end(), {c.normal.x(), c.normal.y(), 0.0});
      force.insert(force.end(), {c.force().x(), c.force().y(), 0.0});
      a.push_back(c.a);
      b.push_back(c.b);
    }
    expect_same_bits(contacts.at("CellData/fn"), fn, "fn");
    expect_same_bits(contacts.at("CellData/ft"), ft, "ft");
    expect_same_bits(contacts.at("CellData/gap"), gap, "gap");
    expect_same_bits(contacts.at("CellData/normal"), normal, "normal");
    expect_same_bits(contacts.at("CellData/force"), force, "force");
    EXPECT_EQ(contacts.at("CellData/a"), a);
    EXPECT_EQ(contacts.at("CellData/b"), b);  // walls keep their codes -1, -2
    ASSERT_EQ(contacts.at("PointData/fn").size(), 2 * fn.size());
    for (std::size_t k = 0; k < fn.size(); ++k)
      EXPECT_EQ(contacts.at("PointData/fn")[2 * k + 1], fn[k]);
  }
}

// Two disks of diameter 1 on either side of the seam of a period of 10, touching across it.
Frame seam_frame() {
  Frame f;
  f.step = 5;
  f.strain = 0.125;
  f.period_origin = 0.0;
  f.period_length = 10.0;
  f.bottom_level = 0.0;
  f.top_level = 4.0;
  f.position = {Vec2(0.4, 1.0), Vec2(9.6, 1.0)};
  f.angle = {0.0, 0.0};
  f.diameter = {1.0, 1.0};
  f.lambda = {1.0, 1.0};
  f.velocity = {Vec2::Zero(), Vec2::Zero()};
  f.angular_velocity = {0.0, 0.0};
  f.glued = {0, 0};
  FrameContact c;
  c.a = 0;
  c.b = 1;
  c.point = Vec2(0.0, 1.0);
  c.normal = Vec2(-1.0, 0.0);
  c.gap = -0.2;
  c.fn = 2.0;
  c.branch = Vec2(-0.8, 0.0);  // the minimum image, not 9.2 across the cell
  FrameContact w;
  w.a = 0;
  w.b = kBottomWall;
  w.point = Vec2(0.4, 0.5);
  w.normal = Vec2(0.0, -1.0);
  w.fn = 1.0;
  w.branch = Vec2(0.0, -0.5);
  f.contacts = {c, w};
  return f;
}

FrameVtkOptions options_for(const Frame& f) {
  FrameVtkOptions o;
  o.classes = shape_class_bins(1.0, 0.0, 3.0);
  (void)f;
  return o;
}

TEST(VtkExport, AContactAcrossThePeriodIsShort) {
  const Frame f = seam_frame();
  ContactNetwork net;
  build_contact_network(f, {}, net);
  const PolyData d = contact_lines(f, net, options_for(f));
  ASSERT_EQ(d.lines.size(), 2u);
  const auto point = [&](std::size_t p) { return Vec2(d.points[3 * p], d.points[3 * p + 1]); };
  // From centre(a) out of the cell to the image of b, 0.8 long, not 9.2.
  EXPECT_NEAR((point(1) - point(0)).norm(), 0.8, 1e-12);
  EXPECT_DOUBLE_EQ(point(0).x(), 0.4);
  EXPECT_LT(point(1).x(), f.period_origin);
  // The wall contact ends at its contact point.
  EXPECT_DOUBLE_EQ(point(3).x(), 0.4);
  EXPECT_DOUBLE_EQ(point(3).y(), 0.5);
}

TEST(VtkExport, OutlinesFollowTheShapes) {
  Frame f = hand_frame(10, 5);
  for (std::size_t i = 0; i < f.grains(); ++i) {
    const std::vector<Vec2> outline = grain_outline(f, i, 12);
    const Vec2 c(f.period().wrap(f.position[i].x()), f.position[i].y());
    const double r = f.radius(i), h = f.half_length(i);
    const Vec2 u(std::cos(f.angle[i]), std::sin(f.angle[i]));
    EXPECT_EQ(outline.size(), f.lambda[i] == 1.0 ? 24u : 26u) << "grain " << i;
    double reach = 0.0;
    for (const Vec2& p : outline) {
      // Every point lies at distance r from the core segment [c - h u, c + h u].
      const double s = std::clamp((p - c).dot(u), -h, h);
      EXPECT_NEAR((p - (c + s * u)).norm(), r, 1e-12) << "grain " << i;
      reach = std::max(reach, std::abs((p - c).dot(u)));
    }
    // The tips of the caps: half the length lambda d.
    EXPECT_NEAR(reach, 0.5 * f.lambda[i] * f.diameter[i], 1e-12) << "grain " << i;
  }
}

TEST(VtkExport, ShapeClassesAndFloatingAreTheAnalysis) {
  const Frame f = hand_frame(10, 5);
  ContactNetwork net;
  build_contact_network(f, {}, net);
  FrameVtkOptions o;
  o.classes = shape_class_bins(1.0, 0.0, 4.0);
  const PolyData d = grain_centres(f, net, o);
  const auto array = [&](const std::string& name) -> const DataArray& {
    for (const DataArray& a : d.point_data)
      if (a.name == name) return a;
    throw std::runtime_error("no " + name);
  };
  for (std::size_t i = 0; i < f.grains(); ++i) {
    EXPECT_EQ(array("shape_class").integers[i], o.classes.of(f.lambda[i]));
    EXPECT_EQ(array("floating").integers[i], net.floating[i]);
    EXPECT_EQ(array("active_contacts").integers[i], net.active[i]);
  }
}

TEST(VtkExport, FrameSelection) {
  EXPECT_EQ(parse_frame_selection("all", 3), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(parse_frame_selection("0, 2-4,last", 8), (std::vector<std::size_t>{0, 2, 3, 4, 7}));
  EXPECT_EQ(parse_frame_selection("every:3", 8), (std::vector<std::size_t>{0, 3, 6, 7}));
  EXPECT_EQ(parse_frame_selection("every:2", 5), (std::vector<std::size_t>{0, 2, 4}));
  // A frame named twice is exported once, where it was first named.
  EXPECT_EQ(parse_frame_selection("every:2,last", 5), (std::vector<std::size_t>{0, 2, 4}));
  EXPECT_EQ(parse_frame_selection("3,0-3,1", 5), (std::vector<std::size_t>{3, 0, 1, 2}));
  const auto message = [](const std::string& spec) {
    try {
      parse_frame_selection(spec, 3);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_TRUE(contains(message("7"), "7 is past the last frame (the archive has 3 frames, 0 to 2)"))
      << message("7");
  EXPECT_TRUE(contains(message("x1"), "x1 is not a frame index")) << message("x1");
  EXPECT_TRUE(contains(message("2-1"), "2-1 runs backwards")) << message("2-1");
  EXPECT_TRUE(contains(message("1,,2"), "empty item")) << message("1,,2");
  EXPECT_TRUE(contains(message("every:0"), "every:0")) << message("every:0");
  EXPECT_TRUE(contains(message("-1"), "-1 is not a frame index")) << message("-1");
}

TEST(VtkExport, ErrorsNameTheBadValue) {
  TempDir dir;
  const auto message = [&](const fs::path& archive, ExportOptions o = {}) {
    try {
      export_run(archive, dir / "vtk", o);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_TRUE(
      contains(message(dir / "missing.h5"), "no archive at " + (dir / "missing.h5").string()));
  std::ofstream(dir / "not.h5") << "not HDF5";
  EXPECT_TRUE(contains(message(dir / "not.h5"), (dir / "not.h5").string()))
      << message(dir / "not.h5");
  {
    archive::Writer w = archive::Writer::create(dir / "empty.h5", hand_header());
    w.finish();
  }
  EXPECT_TRUE(contains(message(dir / "empty.h5"), "holds no frame")) << message(dir / "empty.h5");
  const fs::path archive = hand_archive(dir);
  EXPECT_TRUE(contains(message(archive, {.frames = "3"}), "3 is past the last frame"))
      << message(archive, {.frames = "3"});
  EXPECT_TRUE(contains(message(archive, {.arc_segments = 1}), "arc segments 1"))
      << message(archive, {.arc_segments = 1});
  EXPECT_TRUE(contains(message(archive, {.class_width = -1.0}), "class width"))
      << message(archive, {.class_width = -1.0});
  EXPECT_TRUE(contains(message(archive, {.force_threshold = -1.0}), "threshold"))
      << message(archive, {.force_threshold = -1.0});
  EXPECT_FALSE(fs::exists(dir / "vtk" / "run.pvd"));  // nothing indexed after an error
}

// The message write_polydata refuses d with, or "" when it writes it.
std::string polydata_refusal(const PolyData& d) {
  std::ostringstream out;
  try {
    write_polydata(out, d, Encoding::Binary);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(VtkExport, PolyDataRefusesInconsistentArrays) {
  PolyData d;
  d.add_point(0, 0);
  d.add_point(1, 0);
  d.lines.add_run(0, 2);
  DataArray fn = real_array("fn");
  fn.reals = {1.0, 2.0};
  d.cell_data = {fn};
  EXPECT_TRUE(contains(polydata_refusal(d), "cell data array fn has 2 values, not 1 tuples"))
      << polydata_refusal(d);
  d.cell_data.clear();
  // Field data are values of the whole dataset: one tuple each.
  DataArray step = integer_array("step", ScalarType::Int64);
  step.integers = {1, 2};
  d.field_data = {step};
  EXPECT_TRUE(contains(polydata_refusal(d), "field data array step has 2 values, not 1 tuples"))
      << polydata_refusal(d);
  d.field_data.clear();
  EXPECT_EQ(polydata_refusal(d), "");  // consistent again: written
  d.lines.connectivity[1] = 5;
  EXPECT_TRUE(contains(polydata_refusal(d), "point 5 does not exist (2 points)"))
      << polydata_refusal(d);
  // Refused on its way to a file: neither the file nor its temporary is left.
  TempDir dir;
  const fs::path file = dir / "bad.vtp";
  EXPECT_THROW(write_polydata(file, d, Encoding::Binary), std::invalid_argument);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
}

TEST(VtkExport, TimeAxisTime) {
  TempDir dir;
  const fs::path archive = hand_archive(dir);
  export_to(archive, dir / "vtk", {.time = TimeAxis::Time});
  tinyxml2::XMLDocument pvd;
  ASSERT_EQ(pvd.LoadFile((dir / "vtk" / "contacts.pvd").c_str()), tinyxml2::XML_SUCCESS);
  const auto* d = pvd.FirstChildElement("VTKFile")
                      ->FirstChildElement("Collection")
                      ->FirstChildElement("DataSet");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(bits(d->DoubleAttribute("timestep")),
            bits(archive::Reader::open(archive).frame_time(0)));
  EXPECT_EQ(std::string(d->Attribute("file")), "frames/000000_contacts.vtp");
}

// The time values of a .pvd, in file order.
std::vector<double> pvd_times(const fs::path& pvd, std::vector<std::string>* files = nullptr) {
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(pvd.c_str()) != tinyxml2::XML_SUCCESS)
    throw std::runtime_error("cannot read " + pvd.string());
  std::vector<double> out;
  for (const auto* d = doc.FirstChildElement("VTKFile")
                           ->FirstChildElement("Collection")
                           ->FirstChildElement("DataSet");
       d; d = d->NextSiblingElement("DataSet")) {
    out.push_back(d->DoubleAttribute("timestep"));
    if (files) files->push_back(d->Attribute("file"));
  }
  return out;
}

// An archive written before the writers kept one frame per step holds the compressed sample
// twice: the second is left out, so the index never has two entries at one time.
TEST(VtkExport, AFrameAtTheStepOfThePreviousOneIsLeftOut) {
  TempDir dir;
  const fs::path path = dir / "twice.h5";
  {
    archive::Writer w = archive::Writer::create(path, hand_header());
    for (std::int64_t step : {10, 10, 20, 30})
      w.append_frame(hand_frame(step, 5));
    w.finish();
  }
  const ExportReport r = export_to(path, dir / "vtk");
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[0].index, 0u);
  EXPECT_EQ(r.frames[1].index, 2u);
  EXPECT_EQ(r.frames[2].index, 3u);
  EXPECT_EQ(r.skipped, (std::vector<std::size_t>{1}));
  for (const char* pvd : {"run.pvd", "grains.pvd", "centres.pvd", "contacts.pvd", "walls.pvd"}) {
    SCOPED_TRACE(pvd);
    const std::vector<double> times = pvd_times(dir / "vtk" / pvd);
    ASSERT_EQ(times.size(), 3u);
    for (std::size_t k = 1; k < times.size(); ++k)
      EXPECT_LT(times[k - 1], times[k]);
  }
  EXPECT_FALSE(fs::exists(dir / "vtk" / "frames" / "000001.vtm"));
  // Named by the selection, the repeated frame is left out too.
  const ExportReport picked = export_to(path, dir / "picked", {.frames = "1,0,2"});
  ASSERT_EQ(picked.frames.size(), 2u);
  EXPECT_EQ(picked.frames[0].index, 1u);
  EXPECT_EQ(picked.frames[1].index, 2u);
  EXPECT_EQ(picked.skipped, (std::vector<std::size_t>{0}));
  // Out of order, the repeat does not follow its twin: it is still left out.
  const ExportReport shuffled = export_to(path, dir / "shuffled", {.frames = "0,2,1"});
  ASSERT_EQ(shuffled.frames.size(), 2u);
  EXPECT_EQ(shuffled.frames[0].index, 0u);
  EXPECT_EQ(shuffled.frames[1].index, 2u);
  EXPECT_EQ(shuffled.skipped, (std::vector<std::size_t>{1}));
}

// The contacts' `active` is the analysis's: a pair whose summed normal force is above the
// threshold, so both points of a two-point contact share it.
TEST(VtkExport, ContactActivityIsThePairs) {
  const Frame f = hand_frame(10, 5);
  FrameVtkOptions o = options_for(f);
  // The pair (1, 2) has points of fn 0.25 and 0.2: neither above 0.3, their sum is.
  o.network.force_threshold = 0.3;
  ContactNetwork net;
  build_contact_network(f, o.network, net);
  const PolyData d = contact_lines(f, net, o);
  const DataArray* active = nullptr;
  for (const DataArray& a : d.cell_data)
    if (a.name == "active") active = &a;
  ASSERT_NE(active, nullptr);
  ASSERT_EQ(active->integers.size(), f.contacts.size());
  std::vector<std::int64_t> want(f.contacts.size(), 0);
  for (const ContactPair& p : net.pairs)
    for (std::int32_t k = 0; k < p.points; ++k)
      want[static_cast<std::size_t>(p.first + k)] = p.active ? 1 : 0;
  EXPECT_EQ(active->integers, want);
  EXPECT_EQ(active->integers, (std::vector<std::int64_t>{1, 1, 1, 0, 0}));
}

// An export that fails midway leaves no index: neither its own (written last) nor an earlier
// export's, which would name files this one had overwritten.
TEST(VtkExport, AnExportFailingMidwayLeavesNoIndex) {
  TempDir dir;
  const fs::path archive = hand_archive(dir);
  export_to(archive, dir / "vtk");
  ASSERT_TRUE(fs::exists(dir / "vtk" / "run.pvd"));
  // The second frame's grains cannot be written: a folder stands where the file goes.
  const fs::path blocked = dir / "vtk" / "frames" / "000001_grains.vtp";
  fs::remove(blocked);
  fs::create_directories(blocked / "x");
  EXPECT_THROW(export_to(archive, dir / "vtk"), std::runtime_error);
  for (const char* pvd : {"run.pvd", "grains.pvd", "centres.pvd", "contacts.pvd", "walls.pvd"})
    EXPECT_FALSE(fs::exists(dir / "vtk" / pvd)) << pvd;
  // Exported again with fewer frames, the index names this export's files only.
  fs::remove_all(blocked);
  export_to(archive, dir / "vtk", {.frames = "0"});
  std::vector<std::string> files;
  EXPECT_EQ(pvd_times(dir / "vtk" / "run.pvd", &files).size(), 1u);
  EXPECT_EQ(files, (std::vector<std::string>{"frames/000000.vtm"}));
  for (const auto& entry : fs::directory_iterator(dir / "vtk"))
    EXPECT_EQ(entry.path().extension() == ".tmp", false) << entry.path();
}

}  // namespace
}  // namespace granular::vtk
