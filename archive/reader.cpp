#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "archive/archive.hpp"
#include "archive/common.hpp"

namespace granular::archive {

namespace {

using layout::SeriesColumn;

double* doubles(std::vector<Vec2>& v) {
  return reinterpret_cast<double*>(v.data());
}

template <class T>
void read_row(const h5::Ctx& ctx, hid_t file, const std::string& path, hsize_t first, hsize_t rows,
              hsize_t per_row, T* out) {
  h5::Dataset d = h5::open_dataset(ctx, file, path);
  h5::read_rows(ctx, d.get(), path, h5::TypeOf<T>::mem(), first, rows, per_row, out);
}

// The first `n` values of a table (the consistent part; a killed writer may have left more).
template <class T>
std::vector<T> read_prefix(const h5::Ctx& ctx, hid_t file, const std::string& path, hsize_t n) {
  std::vector<T> out(n);
  read_row(ctx, file, path, 0, n, 1, out.data());
  return out;
}

}  // namespace

struct Reader::Impl {
  explicit Impl(const std::filesystem::path& p) : path(p), ctx(p.string()) {}
  ~Impl() {
    h5::Lock lock;
    file.reset();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void check_index(std::size_t k) const {
    if (k >= frames)
      ctx.refuse("frame " + std::to_string(k) + " requested, the archive has " +
                 std::to_string(frames));
  }

  std::filesystem::path path;
  h5::Ctx ctx;
  h5::File file;
  ArchiveHeader header;
  bool complete = false;
  std::size_t frames = 0, grains = 0, rows = 0;
  // Per-frame metadata, read once: frame() and frame_at_strain() need them constantly.
  std::vector<std::int64_t> step, offset;
  std::vector<double> time, strain, period_origin, period_length, bottom_level, top_level;
  std::vector<double> diameter, lambda;
};

Reader::Reader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Reader::Reader(Reader&& other) noexcept = default;
Reader& Reader::operator=(Reader&& other) noexcept = default;
Reader::~Reader() = default;

Reader::Impl& Reader::impl() const {
  if (!impl_) throw ArchiveError("archive reader: used after it was moved from");
  return *impl_;
}

Reader Reader::open(const std::filesystem::path& path) {
  h5::Lock lock;
  auto impl = std::make_unique<Impl>(path);
  Impl& r = *impl;
  const h5::Ctx& ctx = r.ctx;
  r.file = detail::open_archive(ctx, H5F_ACC_RDONLY);
  const hid_t f = r.file.get();
  r.complete = h5::has_attr(ctx, f, layout::kCompleteAttr) &&
               h5::read_attr<std::int8_t>(ctx, f, layout::kCompleteAttr) == 1;
  {
    h5::Group g = h5::open_group(ctx, f, layout::kParameters);
    ArchiveHeader& h = r.header;
    h.software_version = h5::read_attr_string(ctx, g.get(), "software_version");
    h.run_name = h5::read_attr_string(ctx, g.get(), "run_name");
    h.params_hash = h5::read_attr_string(ctx, g.get(), "params_hash");
    h.shape_case = h5::read_attr_string(ctx, g.get(), "case");
    h.particles = h5::read_attr<std::int32_t>(ctx, g.get(), "particles");
    h.size_span = h5::read_attr<double>(ctx, g.get(), "size_span");
    h.seed = h5::read_attr<std::uint64_t>(ctx, g.get(), "seed");
    const std::string p = layout::kParameters;
    h.study_json = h5::read_string_dataset(ctx, f, p + "/study_json");
    h.params_text = h5::read_string_dataset(ctx, f, p + "/params_text");
  }
  const detail::Extents e = detail::consistent_extents(ctx, f);
  r.frames = e.frames;
  r.grains = e.grains;
  r.rows = e.rows;
  if (r.frames > 0 && r.grains == 0) ctx.refuse("frames without per-grain data");
  r.step = read_prefix<std::int64_t>(ctx, f, layout::kFrameStep, e.frames);
  r.time = read_prefix<double>(ctx, f, layout::kFrameTime, e.frames);
  r.offset = read_prefix<std::int64_t>(ctx, f, layout::kFrameOffset, e.frames + 1);
  std::vector<double>* scalars[] = {&r.strain, &r.period_origin, &r.period_length, &r.bottom_level,
                                    &r.top_level};
  for (std::size_t i = 0; i < layout::frame_scalars().size(); ++i)
    *scalars[i] =
        read_prefix<double>(ctx, f, layout::frame_observable(layout::frame_scalars()[i]), e.frames);
  if (r.grains > 0) {
    const std::string g = layout::kGrains;
    r.diameter = h5::read_all<double>(ctx, f, g + "/diameter");
    r.lambda = h5::read_all<double>(ctx, f, g + "/lambda");
    if (r.lambda.size() != r.grains)
      ctx.refuse("lambda has " + std::to_string(r.lambda.size()) + " values for " +
                 std::to_string(r.grains) + " grains");
  }
  return Reader(std::move(impl));
}

const ArchiveHeader& Reader::header() const {
  return impl().header;
}
bool Reader::complete() const {
  return impl().complete;
}
std::size_t Reader::frame_count() const {
  return impl().frames;
}
std::size_t Reader::grain_count() const {
  return impl().grains;
}
const std::filesystem::path& Reader::path() const {
  return impl().path;
}

std::int64_t Reader::frame_step(std::size_t k) const {
  impl().check_index(k);
  return impl_->step[k];
}

double Reader::frame_time(std::size_t k) const {
  impl().check_index(k);
  return impl_->time[k];
}

double Reader::frame_strain(std::size_t k) const {
  impl().check_index(k);
  return impl_->strain[k];
}

Frame Reader::frame(std::size_t k) const {
  h5::Lock lock;
  const Impl& r = impl();
  r.check_index(k);
  const h5::Ctx& ctx = r.ctx;
  const hid_t f = r.file.get();
  Frame fr;
  fr.step = r.step[k];
  fr.time = r.time[k];
  fr.strain = r.strain[k];
  fr.period_origin = r.period_origin[k];
  fr.period_length = r.period_length[k];
  fr.bottom_level = r.bottom_level[k];
  fr.top_level = r.top_level[k];
  fr.diameter = r.diameter;
  fr.lambda = r.lambda;

  const std::size_t n = r.grains;
  fr.position.resize(n);
  fr.angle.resize(n);
  fr.velocity.resize(n);
  fr.angular_velocity.resize(n);
  fr.glued.resize(n);
  read_row(ctx, f, layout::grain_value("position"), k, 1, 2 * n, doubles(fr.position));
  read_row(ctx, f, layout::grain_value("angle"), k, 1, n, fr.angle.data());
  read_row(ctx, f, layout::grain_value("velocity"), k, 1, 2 * n, doubles(fr.velocity));
  read_row(ctx, f, layout::grain_value("angular_velocity"), k, 1, n, fr.angular_velocity.data());
  read_row(ctx, f, layout::grain_value("glued"), k, 1, n, fr.glued.data());

  const auto first = static_cast<hsize_t>(r.offset[k]);
  const auto m = static_cast<hsize_t>(r.offset[k + 1] - r.offset[k]);
  std::vector<std::int32_t> a(m), b(m);
  std::vector<std::uint8_t> feature(m);
  std::vector<double> gap(m), fn(m), ft(m);
  std::vector<Vec2> point(m), normal(m), branch(m);
  auto field = [](const char* name) { return layout::contact_field(name); };
  read_row(ctx, f, field("a"), first, m, 1, a.data());
  read_row(ctx, f, field("b"), first, m, 1, b.data());
  read_row(ctx, f, field("feature"), first, m, 1, feature.data());
  read_row(ctx, f, field("point"), first, m, 2, doubles(point));
  read_row(ctx, f, field("normal"), first, m, 2, doubles(normal));
  read_row(ctx, f, field("gap"), first, m, 1, gap.data());
  read_row(ctx, f, field("fn"), first, m, 1, fn.data());
  read_row(ctx, f, field("ft"), first, m, 1, ft.data());
  read_row(ctx, f, field("branch"), first, m, 2, doubles(branch));
  fr.contacts.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    FrameContact& c = fr.contacts[i];
    c.a = a[i];
    c.b = b[i];
    c.feature = feature[i];
    c.point = point[i];
    c.normal = normal[i];
    c.gap = gap[i];
    c.fn = fn[i];
    c.ft = ft[i];
    c.branch = branch[i];
  }
  // A damaged or hand-edited file must not reach the analysis as a plausible frame.
  try {
    fr.validate();
  } catch (const std::invalid_argument& e) {
    ctx.refuse("frame " + std::to_string(k) + " (step " + std::to_string(fr.step) +
               ") is not a valid frame: " + e.what());
  }
  return fr;
}

std::size_t Reader::frame_at_strain(double strain) const {
  const Impl& r = impl();
  if (r.frames == 0) r.ctx.refuse("frame at strain requested, the archive has no frames");
  if (!std::isfinite(strain))
    r.ctx.refuse("frame at strain " + std::to_string(strain) + " requested: not a number");
  std::size_t best = 0;
  for (std::size_t k = 1; k < r.frames; ++k)
    if (std::abs(r.strain[k] - strain) < std::abs(r.strain[best] - strain)) best = k;
  return best;
}

Frame Reader::last_frame() const {
  const Impl& r = impl();
  if (r.frames == 0) r.ctx.refuse("last frame requested, the archive has no frames");
  return frame(r.frames - 1);
}

std::vector<SeriesRow> Reader::series() const {
  h5::Lock lock;
  const Impl& r = impl();
  const hid_t f = r.file.get();
  std::vector<SeriesRow> out(r.rows);
  for (const SeriesColumn& c : layout::series_layout()) {
    switch (c.kind) {
      case SeriesColumn::Kind::Int64: {
        const auto v = read_prefix<std::int64_t>(r.ctx, f, c.path, r.rows);
        for (std::size_t k = 0; k < r.rows; ++k)
          out[k].*c.i64 = v[k];
        break;
      }
      case SeriesColumn::Kind::Int32: {
        const auto v = read_prefix<std::int32_t>(r.ctx, f, c.path, r.rows);
        for (std::size_t k = 0; k < r.rows; ++k)
          out[k].*c.i32 = v[k];
        break;
      }
      case SeriesColumn::Kind::Double: {
        if (c.added_later && !h5::exists(r.ctx, f, c.path)) {  // an archive from before it
          for (std::size_t k = 0; k < r.rows; ++k)
            out[k].*c.f64 = std::numeric_limits<double>::quiet_NaN();
          break;
        }
        const auto v = read_prefix<double>(r.ctx, f, c.path, r.rows);
        for (std::size_t k = 0; k < r.rows; ++k)
          out[k].*c.f64 = v[k];
        break;
      }
    }
  }
  return out;
}

std::optional<std::string> Reader::result_json() const {
  h5::Lock lock;
  const Impl& r = impl();
  const std::string path = std::string(layout::kResults) + "/result_json";
  if (!h5::exists(r.ctx, r.file.get(), path)) return std::nullopt;
  return h5::read_string_dataset(r.ctx, r.file.get(), path);
}

std::optional<SteadyState> Reader::steady_state() const {
  h5::Lock lock;
  const Impl& r = impl();
  const std::string path = std::string(layout::kResults) + "/steady_state";
  if (!h5::exists(r.ctx, r.file.get(), path)) return std::nullopt;
  h5::Group g = h5::open_group(r.ctx, r.file.get(), path);
  SteadyState s;
  s.from_strain = h5::read_attr<double>(r.ctx, g.get(), "from_strain");
  s.rows = h5::read_attr<std::int32_t>(r.ctx, g.get(), "rows");
  const std::pair<const char*, MeanStd*> values[] = {{"solid_fraction", &s.solid_fraction},
                                                     {"q_over_p", &s.q_over_p},
                                                     {"p", &s.p},
                                                     {"coordination", &s.coordination},
                                                     {"floating_fraction", &s.floating_fraction}};
  for (const auto& [name, v] : values) {
    v->mean = h5::read_attr<double>(r.ctx, g.get(), std::string(name) + "_mean");
    v->std = h5::read_attr<double>(r.ctx, g.get(), std::string(name) + "_std");
  }
  return s;
}

std::optional<CompressionReport> Reader::compression() const {
  h5::Lock lock;
  const Impl& r = impl();
  const std::string path = std::string(layout::kResults) + "/compression";
  if (!h5::exists(r.ctx, r.file.get(), path)) return std::nullopt;
  h5::Group g = h5::open_group(r.ctx, r.file.get(), path);
  CompressionReport c;
  c.steps = h5::read_attr<std::int64_t>(r.ctx, g.get(), "steps");
  c.reached = h5::read_attr<std::int8_t>(r.ctx, g.get(), "reached") != 0;
  c.solid_fraction = h5::read_attr<double>(r.ctx, g.get(), "solid_fraction");
  c.p = h5::read_attr<double>(r.ctx, g.get(), "p");
  c.sxx_over_syy = h5::read_attr<double>(r.ctx, g.get(), "sxx_over_syy");
  c.period = h5::read_attr<double>(r.ctx, g.get(), "period");
  c.height = h5::read_attr<double>(r.ctx, g.get(), "height");
  return c;
}

}  // namespace granular::archive
