// libFuzzer target: a run archive, changed, through archive::verify (every frame, the series and
// the results read back), as the server reads a worker's upload before it keeps it. The input
// is a list of edits made through the HDF5 API to a small valid archive made at start: 12 bytes
// each, an operation, an object of the file and a value (delete the object; write the value
// into one element of a dataset; change a dataset's extent; replace a dataset by one of another
// type or shape; rewrite an attribute). The file stays a well-formed HDF5 file whose content is
// anything, which is what the reader must survive. Damaging the bytes themselves reaches faults
// of the HDF5 library (server/archive_verifier.hpp says how the server contains them), which
// would drown the reader's own. Anything may be refused with ArchiveError; nothing may crash.
#include <unistd.h>

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <string>
#include <vector>

#include "archive/verify.hpp"

namespace {

namespace fs = std::filesystem;

granular::Frame small_frame(std::int64_t step) {
  using granular::Vec2;
  granular::Frame f;
  f.step = step;
  f.time = 0.01 * double(step);
  f.strain = 1e-3 * double(step);
  f.period_length = 4.0;
  f.bottom_level = 0.0;
  f.top_level = 3.0;
  f.position = {Vec2(0.5, 0.5), Vec2(1.5, 0.6), Vec2(2.5, 1.5)};
  f.angle = {0.0, 0.3, -1.0};
  f.diameter = {1.0, 0.8, 1.2};
  f.lambda = {1.0, 2.0, 1.5};
  f.velocity = {Vec2(0.1, 0.0), Vec2(0.0, 0.0), Vec2(-0.1, 0.2)};
  f.angular_velocity = {0.0, 0.1, 0.0};
  f.glued = {-1, 0, 1};
  granular::FrameContact c;
  c.a = 0;
  c.b = 1;
  c.point = Vec2(1.0, 0.55);
  c.normal = Vec2(1.0, 0.0);
  c.gap = -1e-4;
  c.fn = 1.0;
  c.ft = 0.2;
  c.branch = Vec2(1.0, 0.1);
  granular::FrameContact w = c;
  w.a = 0;
  w.b = granular::kBottomWall;
  w.point = Vec2(0.5, 0.0);
  w.normal = Vec2(0.0, -1.0);
  w.branch = Vec2(0.0, -0.5);
  f.contacts = {c, w};
  return f;
}

struct Base {
  fs::path dir, valid, file;
};

const Base& base() {
  static const Base b = [] {
    Base out;
    out.dir = fs::temp_directory_path() / ("granular-archive-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(out.dir);
    out.valid = out.dir / "valid.h5";
    const fs::path& valid = out.valid;
    granular::archive::ArchiveHeader h;
    h.software_version = "fuzz";
    h.study_json = "{}";
    h.run_name = "fuzz";
    h.params_hash = std::string(64, 'a');
    h.params_text = "granular-run/1\n";
    h.particles = 3;
    h.shape_case = "A";
    {
      auto w = granular::archive::Writer::create(valid, h);
      w.append_frame(small_frame(10));
      w.append_frame(small_frame(20));
      granular::SeriesRow r;
      r.step = 10;
      w.append_series(r);
      r.step = 20;
      w.append_series(r);
      granular::SteadyState s;
      s.rows = 2;
      w.write_results(s, {}, "{}");
      w.finish();
    }
    out.file = out.dir / "edited.h5";
    std::atexit([] {
      std::error_code ignored;
      fs::remove_all(base().dir, ignored);
    });
    return out;
  }();
  return b;
}

// Every dataset and group of the file, by path; and the attributes of the root and of
// /parameters, where the reader looks for them.
struct Objects {
  std::vector<std::string> datasets, groups;
};

herr_t collect(hid_t, const char* name, const H5O_info_t* info, void* data) {
  auto& o = *static_cast<Objects*>(data);
  const std::string path = std::string("/") + name;
  if (info->type == H5O_TYPE_DATASET) o.datasets.push_back(path);
  if (info->type == H5O_TYPE_GROUP && path != "/.") o.groups.push_back(path);
  return 0;
}

const Objects& objects() {
  static const Objects o = [] {
    Objects out;
    const hid_t f = H5Fopen(base().valid.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, collect, &out, H5O_INFO_BASIC);
    H5Fclose(f);
    return out;
  }();
  return o;
}

constexpr const char* kAttributes[][2] = {
    {"/", "granular_archive_version"}, {"/", "complete"},       {"/parameters", "particles"},
    {"/parameters", "params_hash"},    {"/parameters", "seed"}, {"/parameters", "size_span"},
};

struct Edit {
  std::uint8_t op, pick;
  std::uint16_t index;
  std::uint64_t value;
};

void apply(hid_t f, const Edit& e) {
  const Objects& o = objects();
  const std::string& dataset = o.datasets[e.pick % o.datasets.size()];
  switch (e.op % 6) {
    case 0:  // delete a dataset
      H5Ldelete(f, dataset.c_str(), H5P_DEFAULT);
      break;
    case 1: {  // delete a group
      if (o.groups.empty()) break;
      H5Ldelete(f, o.groups[e.pick % o.groups.size()].c_str(), H5P_DEFAULT);
      break;
    }
    case 2: {  // write the value's bits into one element, in the dataset's own type
      const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
      if (d < 0) break;
      const hid_t space = H5Dget_space(d);
      const hssize_t n = H5Sget_simple_extent_npoints(space);
      const int rank = H5Sget_simple_extent_ndims(space);
      const hid_t type = H5Dget_type(d);
      if (n > 0 && rank >= 1 && rank <= 3 && H5Tget_class(type) != H5T_STRING) {
        hsize_t dims[3] = {0, 0, 0}, at[3] = {0, 0, 0}, one[3] = {1, 1, 1};
        H5Sget_simple_extent_dims(space, dims, nullptr);
        std::uint64_t k = e.index % static_cast<std::uint64_t>(n);
        for (int i = rank - 1; i >= 0; --i) {
          at[i] = k % dims[i];
          k /= dims[i];
        }
        H5Sselect_hyperslab(space, H5S_SELECT_SET, at, nullptr, one, nullptr);
        const hid_t mem = H5Screate_simple(rank, one, nullptr);
        unsigned char bytes[16] = {};
        std::memcpy(bytes, &e.value, sizeof e.value);
        const hid_t native = H5Tget_native_type(type, H5T_DIR_DEFAULT);
        if (H5Tget_size(native) <= sizeof bytes)
          H5Dwrite(d, native, mem, space, H5P_DEFAULT, bytes);
        H5Tclose(native);
        H5Sclose(mem);
      }
      H5Tclose(type);
      H5Sclose(space);
      H5Dclose(d);
      break;
    }
    case 3: {  // change the extent of a dataset's first dimension (chunked ones may change)
      const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
      if (d < 0) break;
      const hid_t space = H5Dget_space(d);
      hsize_t dims[8];
      const int rank = H5Sget_simple_extent_ndims(space);
      if (rank >= 1 && rank <= 8) {
        H5Sget_simple_extent_dims(space, dims, nullptr);
        dims[0] = e.value % 9;
        H5Dset_extent(d, dims);
      }
      H5Sclose(space);
      H5Dclose(d);
      break;
    }
    case 4: {  // replace a dataset by one of another type and shape, filled with the value
      H5Ldelete(f, dataset.c_str(), H5P_DEFAULT);
      const hid_t types[] = {H5T_NATIVE_INT8, H5T_NATIVE_INT32, H5T_NATIVE_INT64, H5T_NATIVE_DOUBLE,
                             H5T_NATIVE_FLOAT};
      const hid_t type = types[e.value % 5];
      const int rank = int(e.index % 4);  // 0: a scalar
      hsize_t dims[3] = {hsize_t(e.index / 4 % 7), 2, 3};
      const hid_t space = rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims, nullptr);
      const hid_t d =
          H5Dcreate2(f, dataset.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (d >= 0) {
        std::vector<std::uint64_t> fill(dims[0] * 6 + 1, e.value);
        H5Dwrite(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, fill.data());
        H5Dclose(d);
      }
      H5Sclose(space);
      break;
    }
    case 5: {  // rewrite an attribute as an integer, a double or a string
      const auto& [object, name] = kAttributes[e.pick % std::size(kAttributes)];
      const hid_t o2 = H5Oopen(f, object, H5P_DEFAULT);
      if (o2 < 0) break;
      H5Adelete(o2, name);
      const hid_t space = H5Screate(H5S_SCALAR);
      if (e.index % 3 == 2) {
        const hid_t str = H5Tcopy(H5T_C_S1);
        H5Tset_size(str, 1 + e.value % 70);
        const hid_t a = H5Acreate2(o2, name, str, space, H5P_DEFAULT, H5P_DEFAULT);
        const std::string text(80, char('0' + e.value % 40));
        if (a >= 0) H5Awrite(a, str, text.data()), H5Aclose(a);
        H5Tclose(str);
      } else {
        const hid_t type = e.index % 3 == 0 ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
        const hid_t a = H5Acreate2(o2, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
        if (a >= 0) H5Awrite(a, type, &e.value), H5Aclose(a);
      }
      H5Sclose(space);
      H5Oclose(o2);
      break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Base& b = base();
  (void)objects();
  fs::copy_file(b.valid, b.file, fs::copy_options::overwrite_existing);
  bool opened = false;
  H5E_BEGIN_TRY {
    const hid_t f = H5Fopen(b.file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    opened = f >= 0;
    for (std::size_t k = 0; opened && k + 12 <= size && k < 12 * 16; k += 12) {
      Edit e;
      e.op = data[k];
      e.pick = data[k + 1];
      std::memcpy(&e.index, data + k + 2, 2);
      std::memcpy(&e.value, data + k + 4, 8);
      apply(f, e);
    }
    if (opened) H5Fclose(f);
  }
  H5E_END_TRY;
  if (!opened) return 0;
  try {
    (void)granular::archive::verify(b.file);
  } catch (const granular::archive::ArchiveError&) {
  }
  return 0;
}
