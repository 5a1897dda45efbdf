#include "archive/common.hpp"

#include <algorithm>
#include <filesystem>
#include <map>

namespace granular::archive {

namespace layout {

const std::vector<SeriesColumn>& series_layout() {
  using K = SeriesColumn::Kind;
  static const std::vector<SeriesColumn> columns = [] {
    // Every member of SeriesRow, by the column name the solver gives it.
    std::map<std::string, SeriesColumn> known;
    auto f64 = [&](const char* name, double SeriesRow::*m) {
      SeriesColumn c;
      c.name = name;
      c.path = series_value(name);
      c.f64 = m;
      known[name] = c;
    };
    {
      SeriesColumn c;
      c.name = "step";
      c.path = kSeriesStep;
      c.kind = K::Int64;
      c.i64 = &SeriesRow::step;
      known[c.name] = c;
    }
    {
      SeriesColumn c;
      c.name = "nlgs_iterations";
      c.path = series_value(c.name);
      c.kind = K::Int32;
      c.i32 = &SeriesRow::nlgs_iterations;
      known[c.name] = c;
    }
    f64("strain", &SeriesRow::strain);
    f64("time", &SeriesRow::time);
    known["time"].path = kSeriesTime;
    f64("solid_fraction", &SeriesRow::solid_fraction);
    f64("sigma_xx", &SeriesRow::sxx);
    f64("sigma_yy", &SeriesRow::syy);
    f64("sigma_xy", &SeriesRow::sxy);
    f64("p", &SeriesRow::p);
    f64("q", &SeriesRow::q);
    f64("q_over_p", &SeriesRow::q_over_p);
    f64("coordination", &SeriesRow::coordination);
    f64("floating_fraction", &SeriesRow::floating_fraction);
    f64("wall_normal", &SeriesRow::wall_normal);
    f64("wall_shear", &SeriesRow::wall_shear);
    f64("nlgs_residual", &SeriesRow::nlgs_residual);
    f64("max_penetration", &SeriesRow::max_penetration);
    f64("kinetic_energy", &SeriesRow::kinetic_energy);
    for (auto [name, member] : {std::pair{"balance_yy", &SeriesRow::balance_yy},
                                {"balance_xy", &SeriesRow::balance_xy},
                                {"unbalanced_mean", &SeriesRow::unbalanced_mean},
                                {"unbalanced_max", &SeriesRow::unbalanced_max},
                                {"capped_fraction", &SeriesRow::capped_fraction}}) {
      f64(name, member);
      known[name].added_later = true;
    }
    std::vector<SeriesColumn> out;
    for (const std::string& name : series_columns()) {
      const auto it = known.find(name);
      if (it == known.end())
        throw ArchiveError("archive: the series column '" + name +
                           "' has no place in the archive layout (archive/common.cpp)");
      out.push_back(it->second);
    }
    if (out.size() != known.size())
      throw ArchiveError("archive: the archive layout knows " + std::to_string(known.size()) +
                         " series columns, the solver names " + std::to_string(out.size()));
    return out;
  }();
  return columns;
}

}  // namespace layout

namespace detail {

h5::File open_archive(const h5::Ctx& ctx, unsigned flags) {
  std::error_code ec;
  if (!std::filesystem::exists(ctx.path(), ec)) ctx.refuse("no such file");
  const htri_t is_hdf5 = H5Fis_hdf5(ctx.path().c_str());
  if (is_hdf5 < 0) ctx.fail("cannot check the file format of", ctx.path());
  if (is_hdf5 == 0) ctx.refuse("not an HDF5 file");
  h5::File file(
      ctx.id(H5Fopen(ctx.path().c_str(), flags, H5P_DEFAULT), "cannot open the file", ""));
  if (!h5::has_attr(ctx, file.get(), layout::kLayoutVersionAttr) ||
      !h5::exists(ctx, file.get(), layout::kH5md))
    ctx.refuse("an HDF5 file but not a granular archive (no /h5md or root attribute " +
               std::string(layout::kLayoutVersionAttr) + ")");
  const auto version = h5::read_attr<std::int32_t>(ctx, file.get(), layout::kLayoutVersionAttr);
  if (version != layout::kLayoutVersion)
    ctx.refuse("archive layout version " + std::to_string(version) + ", this build reads " +
               std::to_string(layout::kLayoutVersion));
  return file;
}

std::vector<std::string> frame_datasets(const h5::Ctx& ctx, hid_t file) {
  std::vector<std::string> paths = {layout::kFrameStep, layout::kFrameTime, layout::kBoxEdges};
  for (const std::string& s : layout::frame_scalars())
    paths.push_back(layout::frame_observable(s));
  if (h5::exists(ctx, file, layout::grain_value("position")))
    for (const std::string& e : layout::grain_elements())
      paths.push_back(layout::grain_value(e));
  return paths;
}

std::vector<std::string> contact_datasets() {
  std::vector<std::string> paths;
  for (const std::string& f : layout::contact_fields())
    paths.push_back(layout::contact_field(f));
  return paths;
}

std::vector<std::string> series_datasets(const h5::Ctx& ctx, hid_t file) {
  std::vector<std::string> paths;
  for (const layout::SeriesColumn& c : layout::series_layout())
    if (!c.added_later || h5::exists(ctx, file, c.path)) paths.push_back(c.path);
  return paths;
}

namespace {

hsize_t shortest(const h5::Ctx& ctx, hid_t file, const std::vector<std::string>& paths) {
  hsize_t n = ~hsize_t(0);
  for (const std::string& p : paths) {
    h5::Dataset d = h5::open_dataset(ctx, file, p);
    n = std::min(n, h5::length(ctx, d.get(), p));
  }
  return n;
}

}  // namespace

Extents consistent_extents(const h5::Ctx& ctx, hid_t file) {
  Extents e;
  const std::vector<std::int64_t> offsets =
      h5::read_all<std::int64_t>(ctx, file, layout::kFrameOffset);
  if (offsets.empty() || offsets[0] != 0)
    ctx.refuse("'" + std::string(layout::kFrameOffset) + "' does not start with 0");
  e.frames = std::min<hsize_t>(shortest(ctx, file, frame_datasets(ctx, file)), offsets.size() - 1);
  for (std::size_t k = 1; k <= e.frames; ++k)
    if (offsets[k] < offsets[k - 1])
      ctx.refuse("'" + std::string(layout::kFrameOffset) + "' decreases at frame " +
                 std::to_string(k - 1));
  e.contacts = static_cast<hsize_t>(offsets[e.frames]);
  const hsize_t table = shortest(ctx, file, contact_datasets());
  if (table < e.contacts)
    ctx.refuse("the contact tables have " + std::to_string(table) + " rows but '" +
               std::string(layout::kFrameOffset) + "' counts " + std::to_string(e.contacts) +
               " for " + std::to_string(e.frames) + " frames: the archive is damaged");
  e.rows = shortest(ctx, file, series_datasets(ctx, file));
  const std::string diameter = std::string(layout::kGrains) + "/diameter";
  if (h5::exists(ctx, file, diameter)) {
    h5::Dataset d = h5::open_dataset(ctx, file, diameter);
    e.grains = h5::length(ctx, d.get(), diameter);
  }
  return e;
}

}  // namespace detail

}  // namespace granular::archive
