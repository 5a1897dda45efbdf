#include "archive/h5.hpp"

#include <algorithm>
#include <limits>

namespace granular::archive::h5 {

namespace {

std::recursive_mutex& library_mutex() {
  static std::recursive_mutex m;
  return m;
}

// Collects "function(): description" of each entry of the HDF5 error stack, outermost first.
herr_t collect(unsigned n, const H5E_error2_t* e, void* data) {
  auto& out = *static_cast<std::vector<std::string>*>(data);
  if (n >= 8) return 0;  // the innermost entries rarely add more than the first few
  std::string line = std::string(e->func_name ? e->func_name : "?") + "(): ";
  line += e->desc ? e->desc : "";
  char minor[128] = {0};
  if (H5Eget_msg(e->min_num, nullptr, minor, sizeof minor) > 0) {
    line += " [";
    line += minor;
    line += "]";
  }
  // Some descriptions span lines (the file-open ones carry a time stamp): one line per entry.
  std::replace(line.begin(), line.end(), '\n', ' ');
  out.push_back(std::move(line));
  return 0;
}

std::string error_stack() {
  std::vector<std::string> lines;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect, &lines);
  H5Eclear2(H5E_DEFAULT);
  if (lines.empty()) return "no HDF5 error reported";
  std::string s;
  for (const std::string& l : lines) {
    if (!s.empty()) s += "; ";
    s += l;
  }
  return s;
}

Type vl_string_type(const Ctx& ctx) {
  Type t(ctx.id(H5Tcopy(H5T_C_S1), "cannot copy the string type for", "(string)"));
  ctx.ok(H5Tset_size(t.get(), H5T_VARIABLE), "cannot size the string type for", "(string)");
  ctx.ok(H5Tset_cset(t.get(), H5T_CSET_UTF8), "cannot set UTF-8 on the string type for",
         "(string)");
  return t;
}

// Link creation that also creates missing intermediate groups.
Plist intermediate_groups(const Ctx& ctx) {
  Plist lcpl(ctx.id(H5Pcreate(H5P_LINK_CREATE), "cannot create a property list for", "(link)"));
  ctx.ok(H5Pset_create_intermediate_group(lcpl.get(), 1), "cannot ask for intermediate groups for",
         "(link)");
  return lcpl;
}

std::string read_vl_string(const Ctx& ctx, hid_t obj, bool attribute, const std::string& name) {
  Type t = vl_string_type(ctx);
  Space space(
      ctx.id(attribute ? H5Aget_space(obj) : H5Dget_space(obj), "cannot get the space of", name));
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    ctx.refuse("'" + name + "' is not a single string");
  char* s = nullptr;
  ctx.ok(attribute ? H5Aread(obj, t.get(), &s)
                   : H5Dread(obj, t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &s),
         "cannot read the string", name);
  std::string value = s ? s : "";
  // The library allocated the string: hand it back to the library.
  H5Dvlen_reclaim(t.get(), space.get(), H5P_DEFAULT, &s);
  return value;
}

}  // namespace

Lock::Lock() : guard_(library_mutex()) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

void Ctx::fail(const std::string& what, const std::string& object) const {
  const std::string about = object.empty() ? what : what + " '" + object + "'";
  throw ArchiveError("archive '" + path_ + "': " + about + ": " + error_stack());
}

void Ctx::refuse(const std::string& message) const {
  throw ArchiveError("archive '" + path_ + "': " + message);
}

bool exists(const Ctx& ctx, hid_t loc, const std::string& path) {
  // H5Lexists fails (rather than saying no) when an intermediate group is missing, so each
  // prefix is checked in turn.
  std::string prefix = path.starts_with('/') ? "/" : "";
  std::size_t at = prefix.size();
  while (at < path.size()) {
    const std::size_t slash = path.find('/', at);
    const std::string part = path.substr(at, slash == std::string::npos ? slash : slash - at);
    prefix += part;
    const htri_t e = H5Lexists(loc, prefix.c_str(), H5P_DEFAULT);
    if (e < 0) ctx.fail("cannot look up", prefix);
    if (e == 0) return false;
    if (slash == std::string::npos) break;
    prefix += '/';
    at = slash + 1;
  }
  return true;
}

Group create_group(const Ctx& ctx, hid_t loc, const std::string& path) {
  Plist lcpl = intermediate_groups(ctx);
  return Group(ctx.id(H5Gcreate2(loc, path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                      "cannot create group", path));
}

Group open_group(const Ctx& ctx, hid_t loc, const std::string& path) {
  return Group(ctx.id(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), "cannot open group", path));
}

Dataset open_dataset(const Ctx& ctx, hid_t loc, const std::string& path) {
  return Dataset(ctx.id(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "cannot open dataset", path));
}

void hard_link(const Ctx& ctx, hid_t file, const std::string& target, const std::string& link) {
  Plist lcpl = intermediate_groups(ctx);
  ctx.ok(H5Lcreate_hard(file, target.c_str(), file, link.c_str(), lcpl.get(), H5P_DEFAULT),
         ("cannot link to " + target + " from").c_str(), link);
}

void unlink(const Ctx& ctx, hid_t loc, const std::string& path) {
  ctx.ok(H5Ldelete(loc, path.c_str(), H5P_DEFAULT), "cannot delete", path);
}

bool has_attr(const Ctx& ctx, hid_t obj, const std::string& name) {
  const htri_t e = H5Aexists(obj, name.c_str());
  if (e < 0) ctx.fail("cannot look up attribute", name);
  return e > 0;
}

void delete_attr(const Ctx& ctx, hid_t obj, const std::string& name) {
  ctx.ok(H5Adelete(obj, name.c_str()), "cannot delete attribute", name);
}

void write_attr_string(const Ctx& ctx, hid_t obj, const std::string& name,
                       const std::string& value) {
  Type t = vl_string_type(ctx);
  Space space(ctx.id(H5Screate(H5S_SCALAR), "cannot create the space of attribute", name));
  if (has_attr(ctx, obj, name)) delete_attr(ctx, obj, name);
  Attr a(ctx.id(H5Acreate2(obj, name.c_str(), t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                "cannot create attribute", name));
  const char* s = value.c_str();
  ctx.ok(H5Awrite(a.get(), t.get(), &s), "cannot write attribute", name);
}

std::string read_attr_string(const Ctx& ctx, hid_t obj, const std::string& name) {
  Attr a(ctx.id(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "cannot open attribute", name));
  return read_vl_string(ctx, a.get(), true, name);
}

void write_attr_strings(const Ctx& ctx, hid_t obj, const std::string& name,
                        const std::vector<std::string>& values) {
  std::size_t width = 1;
  for (const std::string& v : values)
    width = std::max(width, v.size() + 1);
  std::vector<char> buffer(width * values.size(), '\0');
  for (std::size_t i = 0; i < values.size(); ++i)
    values[i].copy(buffer.data() + i * width, values[i].size());
  Type t(ctx.id(H5Tcopy(H5T_C_S1), "cannot copy the string type for attribute", name));
  ctx.ok(H5Tset_size(t.get(), width), "cannot size the string type for attribute", name);
  ctx.ok(H5Tset_strpad(t.get(), H5T_STR_NULLTERM), "cannot pad the string type for attribute",
         name);
  const hsize_t n = values.size();
  Space space(
      ctx.id(H5Screate_simple(1, &n, nullptr), "cannot create the space of attribute", name));
  Attr a(ctx.id(H5Acreate2(obj, name.c_str(), t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                "cannot create attribute", name));
  ctx.ok(H5Awrite(a.get(), t.get(), buffer.data()), "cannot write attribute", name);
}

void write_attr_raw(const Ctx& ctx, hid_t obj, const std::string& name, hid_t file_type,
                    hid_t mem_type, const void* data, hsize_t count, bool scalar) {
  Space space(ctx.id(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr),
                     "cannot create the space of attribute", name));
  if (has_attr(ctx, obj, name)) delete_attr(ctx, obj, name);
  Attr a(ctx.id(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                "cannot create attribute", name));
  ctx.ok(H5Awrite(a.get(), mem_type, data), "cannot write attribute", name);
}

void read_attr_raw(const Ctx& ctx, hid_t obj, const std::string& name, hid_t mem_type, void* data,
                   hsize_t count) {
  Attr a(ctx.id(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "cannot open attribute", name));
  Space space(ctx.id(H5Aget_space(a.get()), "cannot get the space of attribute", name));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n != static_cast<hssize_t>(count))
    ctx.refuse("attribute '" + name + "' has " + std::to_string(n) + " values, expected " +
               std::to_string(count));
  ctx.ok(H5Aread(a.get(), mem_type, data), "cannot read attribute", name);
}

void write_string_dataset(const Ctx& ctx, hid_t loc, const std::string& path,
                          const std::string& value) {
  Type t = vl_string_type(ctx);
  Space space(ctx.id(H5Screate(H5S_SCALAR), "cannot create the space of dataset", path));
  Plist lcpl = intermediate_groups(ctx);
  Dataset d(ctx.id(
      H5Dcreate2(loc, path.c_str(), t.get(), space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
      "cannot create dataset", path));
  const char* s = value.c_str();
  ctx.ok(H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &s), "cannot write dataset",
         path);
}

std::string read_string_dataset(const Ctx& ctx, hid_t loc, const std::string& path) {
  Dataset d = open_dataset(ctx, loc, path);
  return read_vl_string(ctx, d.get(), false, path);
}

void write_fixed(const Ctx& ctx, hid_t loc, const std::string& path, hid_t file_type,
                 hid_t mem_type, const std::vector<hsize_t>& dims, const void* data) {
  Space space(ctx.id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                     "cannot create the space of dataset", path));
  Plist lcpl = intermediate_groups(ctx);
  Dataset d(ctx.id(
      H5Dcreate2(loc, path.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
      "cannot create dataset", path));
  ctx.ok(H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "cannot write dataset",
         path);
}

Dataset create_extendable(const Ctx& ctx, hid_t loc, const std::string& path, hid_t file_type,
                          const std::vector<hsize_t>& row, const std::vector<hsize_t>& chunk) {
  std::vector<hsize_t> dims{0}, max{H5S_UNLIMITED};
  dims.insert(dims.end(), row.begin(), row.end());
  max.insert(max.end(), row.begin(), row.end());
  if (chunk.size() != dims.size()) ctx.refuse("chunk of the wrong rank for '" + path + "'");
  const int rank = static_cast<int>(dims.size());
  Space space(ctx.id(H5Screate_simple(rank, dims.data(), max.data()),
                     "cannot create the space of dataset", path));
  Plist dcpl(ctx.id(H5Pcreate(H5P_DATASET_CREATE), "cannot create the properties of", path));
  ctx.ok(H5Pset_chunk(dcpl.get(), rank, chunk.data()), "cannot set the chunks of", path);
  // Shuffle first: grouping the bytes of each significance makes the doubles' exponents and
  // the small integers' zero bytes into long runs that deflate compresses well.
  ctx.ok(H5Pset_shuffle(dcpl.get()), "cannot set the shuffle filter on", path);
  ctx.ok(H5Pset_deflate(dcpl.get(), 4), "cannot set the deflate filter on", path);
  Plist lcpl = intermediate_groups(ctx);
  return Dataset(ctx.id(
      H5Dcreate2(loc, path.c_str(), file_type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
      "cannot create dataset", path));
}

std::vector<hsize_t> shape(const Ctx& ctx, hid_t dset, const std::string& path) {
  Space space(ctx.id(H5Dget_space(dset), "cannot get the space of dataset", path));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) ctx.fail("cannot get the rank of dataset", path);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0)
    ctx.ok(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr),
           "cannot get the shape of dataset", path);
  return dims;
}

void resize(const Ctx& ctx, hid_t dset, const std::string& path, hsize_t rows) {
  std::vector<hsize_t> dims = shape(ctx, dset, path);
  if (dims.empty()) ctx.refuse("dataset '" + path + "' is scalar, not a table");
  dims[0] = rows;
  ctx.ok(H5Dset_extent(dset, dims.data()), "cannot resize dataset", path);
}

namespace {

// The file space of `dset` with rows [first, first + rows) selected, and the matching memory
// space.
std::pair<Space, Space> row_spaces(const Ctx& ctx, hid_t dset, const std::string& path,
                                   hsize_t first, hsize_t rows) {
  Space file(ctx.id(H5Dget_space(dset), "cannot get the space of dataset", path));
  const int rank = H5Sget_simple_extent_ndims(file.get());
  if (rank < 1) ctx.refuse("dataset '" + path + "' is scalar, not a table");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  ctx.ok(H5Sget_simple_extent_dims(file.get(), dims.data(), nullptr),
         "cannot get the shape of dataset", path);
  if (first + rows > dims[0])
    ctx.refuse("rows " + std::to_string(first) + ".." + std::to_string(first + rows) +
               " are beyond the " + std::to_string(dims[0]) + " rows of '" + path + "'");
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = first;
  count[0] = rows;
  ctx.ok(
      H5Sselect_hyperslab(file.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
      "cannot select rows of dataset", path);
  Space mem(ctx.id(H5Screate_simple(rank, count.data(), nullptr),
                   "cannot create the memory space for dataset", path));
  return {std::move(file), std::move(mem)};
}

}  // namespace

void append_rows(const Ctx& ctx, hid_t dset, const std::string& path, hid_t mem_type, hsize_t rows,
                 const void* data) {
  if (rows == 0) return;
  const hsize_t old = length(ctx, dset, path);
  resize(ctx, dset, path, old + rows);
  auto [file, mem] = row_spaces(ctx, dset, path, old, rows);
  ctx.ok(H5Dwrite(dset, mem_type, mem.get(), file.get(), H5P_DEFAULT, data),
         "cannot write rows of dataset", path);
}

void read_rows(const Ctx& ctx, hid_t dset, const std::string& path, hid_t mem_type, hsize_t first,
               hsize_t rows, hsize_t values_per_row, void* data) {
  if (rows == 0) return;
  // The caller's buffer holds rows x values_per_row: a dataset of another shape (a damaged or
  // hand-made file) would be read past its end.
  const std::vector<hsize_t> dims = shape(ctx, dset, path);
  hsize_t per_row = 1;
  bool overflow = false;
  for (std::size_t i = 1; i < dims.size(); ++i) {
    overflow =
        overflow || (dims[i] != 0 && per_row > std::numeric_limits<hsize_t>::max() / dims[i]);
    per_row *= dims[i];
  }
  if (dims.empty() || overflow || per_row != values_per_row)
    ctx.refuse("dataset '" + path + "' has " +
               (overflow ? std::string("more than 2^64") : std::to_string(per_row)) +
               " values per row where " + std::to_string(values_per_row) + " are expected");
  auto [file, mem] = row_spaces(ctx, dset, path, first, rows);
  ctx.ok(H5Dread(dset, mem_type, mem.get(), file.get(), H5P_DEFAULT, data),
         "cannot read rows of dataset", path);
}

}  // namespace granular::archive::h5
