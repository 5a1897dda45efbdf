// libFuzzer target: a run archive, damaged, through archive::verify (every frame, the series and
// the results read back), as the server reads a worker's upload before it keeps it. The input
// is a list of patches applied to a small valid archive made at start: 4 bytes each, a 24-bit
// offset (modulo the file's size) and the byte to put there; a last partial patch truncates the
// file. Patching a valid file reaches far deeper into the reader than random bytes would, which
// HDF5 refuses at its signature. Anything may be refused with ArchiveError; nothing may crash.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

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
  fs::path dir, file;
  std::string bytes;
};

const Base& base() {
  static const Base b = [] {
    Base out;
    out.dir = fs::temp_directory_path() / ("granular-archive-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(out.dir);
    const fs::path valid = out.dir / "valid.h5";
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
    std::ifstream in(valid, std::ios::binary);
    out.bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    out.file = out.dir / "damaged.h5";
    return out;
  }();
  return b;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Base& b = base();
  std::string bytes = b.bytes;
  std::size_t k = 0;
  for (; k + 4 <= size; k += 4) {
    const std::size_t at = (std::size_t(data[k]) << 16 | std::size_t(data[k + 1]) << 8 |
                            std::size_t(data[k + 2])) %
                           bytes.size();
    bytes[at] = static_cast<char>(data[k + 3]);
  }
  if (k < size) {  // a partial patch: cut the file at a point its bytes choose
    std::size_t at = 0;
    for (; k < size; ++k)
      at = at << 8 | data[k];
    bytes.resize(at % bytes.size());
  }
  {
    std::ofstream out(b.file, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
  }
  try {
    (void)granular::archive::verify(b.file);
  } catch (const granular::archive::ArchiveError&) {
  }
  return 0;
}
