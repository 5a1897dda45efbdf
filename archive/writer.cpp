#include <spdlog/spdlog.h>

#include <algorithm>
#include <iterator>
#include <limits>
#include <optional>

#include "archive/archive.hpp"
#include "archive/common.hpp"

namespace granular::archive {

namespace {

static_assert(sizeof(Vec2) == 2 * sizeof(double), "Vec2 must be two packed doubles");

using layout::SeriesColumn;

// Rows of `row_bytes` in a chunk of about `target` bytes.
hsize_t chunk_rows(std::size_t row_bytes, std::size_t target) {
  return std::max<hsize_t>(1, target / row_bytes);
}

h5::Dataset create_table(const h5::Ctx& ctx, hid_t file, const std::string& path, hid_t type,
                         std::size_t element_bytes, hsize_t components = 1,
                         std::size_t chunk_bytes = layout::kSmallTableChunkBytes) {
  const hsize_t rows = chunk_rows(element_bytes * components, chunk_bytes);
  if (components == 1) return h5::create_extendable(ctx, file, path, type, {}, {rows});
  return h5::create_extendable(ctx, file, path, type, {components}, {rows, components});
}

// Links the frames' shared step and time into the time-dependent group that holds `value`.
void link_frame_clock(const h5::Ctx& ctx, hid_t file, const std::string& value) {
  const std::string group = value.substr(0, value.rfind('/'));
  h5::hard_link(ctx, file, layout::kFrameStep, group + "/step");
  h5::hard_link(ctx, file, layout::kFrameTime, group + "/time");
}

template <class T>
void append(const h5::Ctx& ctx, hid_t file, const std::string& path, hsize_t rows, const T* data) {
  h5::Dataset d = h5::open_dataset(ctx, file, path);
  h5::append_rows(ctx, d.get(), path, h5::TypeOf<T>::mem(), rows, data);
}

void resize_all(const h5::Ctx& ctx, hid_t file, const std::vector<std::string>& paths,
                hsize_t rows) {
  for (const std::string& p : paths) {
    h5::Dataset d = h5::open_dataset(ctx, file, p);
    h5::resize(ctx, d.get(), p, rows);
  }
}

// The coordinates of consecutive Vec2 as one array of doubles (Vec2 is two packed doubles);
// valid for an empty vector too, where data() may be null.
const double* doubles(const std::vector<Vec2>& v) {
  return reinterpret_cast<const double*>(v.data());
}

std::string at_step(std::int64_t step) {
  return "the frame at step " + std::to_string(step);
}

}  // namespace

struct Writer::Impl {
  explicit Impl(const std::filesystem::path& p) : path(p), ctx(p.string()) {}
  ~Impl() {
    h5::Lock lock;
    if (file.valid() && file.close() < 0)
      spdlog::error("archive '{}': closing the file failed; its last writes may be lost",
                    ctx.path());
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void require_open() const {
    if (!file.valid()) ctx.refuse("the writer is finished; reopen with open_append to write");
  }
  void flush() const {
    // After every append, so that a worker killed between appends leaves a readable archive
    // with everything up to its last append.
    ctx.ok(H5Fflush(file.get(), H5F_SCOPE_LOCAL), "cannot flush the file", "");
  }

  void create_layout(const ArchiveHeader& h);
  void create_grain_datasets(const Frame& f);
  void load_state();
  void check_static(const Frame& f) const;
  void write_frame(const Frame& f);
  void truncate(hsize_t frames, hsize_t contacts, hsize_t rows);
  // After a failed append: cuts the datasets that grew back to the last complete append, so
  // the next append starts from a consistent archive. Logs (does not throw) when that fails
  // too: the caller is already handling the first error.
  void roll_back() noexcept {
    try {
      truncate(frames, contacts, rows);
    } catch (const std::exception& e) {
      spdlog::error("archive '{}': rolling back a failed append failed too: {}", ctx.path(),
                    e.what());
    }
  }

  std::filesystem::path path;
  h5::Ctx ctx;
  h5::File file;

  // Fixed by the first frame.
  std::size_t grains = 0;
  std::vector<double> diameter, lambda;

  hsize_t frames = 0, contacts = 0, rows = 0;
  std::optional<std::int64_t> last_frame_step, last_row_step;

  // Scratch for one frame's contact columns, reused.
  std::vector<std::int32_t> ca, cb;
  std::vector<std::uint8_t> cfeature;
  std::vector<double> cgap, cfn, cft;
  std::vector<Vec2> cpoint, cnormal, cbranch;
};

void Writer::Impl::create_layout(const ArchiveHeader& h) {
  const hid_t f = file.get();
  h5::write_attr<std::int32_t>(ctx, f, layout::kLayoutVersionAttr, layout::kLayoutVersion);
  {
    h5::Group g = h5::create_group(ctx, f, layout::kH5md);
    h5::write_attr_array<std::int32_t>(ctx, g.get(), "version", {1, 1});
    h5::Group author = h5::create_group(ctx, f, std::string(layout::kH5md) + "/author");
    h5::write_attr_string(ctx, author.get(), "name", "granular");
    h5::Group creator = h5::create_group(ctx, f, std::string(layout::kH5md) + "/creator");
    h5::write_attr_string(ctx, creator.get(), "name", "granular");
    h5::write_attr_string(ctx, creator.get(), "version", h.software_version);
  }
  {
    h5::Group g = h5::create_group(ctx, f, layout::kParameters);
    h5::write_attr_string(ctx, g.get(), "software_version", h.software_version);
    h5::write_attr_string(ctx, g.get(), "run_name", h.run_name);
    h5::write_attr_string(ctx, g.get(), "params_hash", h.params_hash);
    h5::write_attr_string(ctx, g.get(), "case", h.shape_case);
    h5::write_attr<std::int32_t>(ctx, g.get(), "particles", h.particles);
    h5::write_attr<double>(ctx, g.get(), "size_span", h.size_span);
    h5::write_attr<std::uint64_t>(ctx, g.get(), "seed", h.seed);
    // Texts of any length: datasets, which have no size limit (attributes do, in old readers).
    h5::write_string_dataset(ctx, f, std::string(layout::kParameters) + "/study_json",
                             h.study_json);
    h5::write_string_dataset(ctx, f, std::string(layout::kParameters) + "/params_text",
                             h.params_text);
  }
  {
    // H5MD's simulation box: periodic in x, walls (no boundary condition) in y.
    h5::Group box = h5::create_group(ctx, f, layout::kBox);
    h5::write_attr<std::int32_t>(ctx, box.get(), "dimension", 2);
    h5::write_attr_strings(ctx, box.get(), "boundary", {"periodic", "none"});
    create_table(ctx, f, layout::kFrameStep, h5::TypeOf<std::int64_t>::file(), 8);
    create_table(ctx, f, layout::kFrameTime, h5::TypeOf<double>::file(), 8);
    create_table(ctx, f, layout::kBoxEdges, h5::TypeOf<double>::file(), 8, 2);
    for (const std::string& s : layout::frame_scalars()) {
      const std::string value = layout::frame_observable(s);
      create_table(ctx, f, value, h5::TypeOf<double>::file(), 8);
      link_frame_clock(ctx, f, value);
    }
  }
  {
    h5::Group g = h5::create_group(ctx, f, layout::kContacts);
    h5::write_attr<std::int32_t>(ctx, g.get(), "bottom_wall", kBottomWall);
    h5::write_attr<std::int32_t>(ctx, g.get(), "top_wall", kTopWall);
    auto field = [](const char* n) { return layout::contact_field(n); };
    const std::size_t chunk = layout::kContactChunkBytes;
    create_table(ctx, f, field("a"), h5::TypeOf<std::int32_t>::file(), 4, 1, chunk);
    create_table(ctx, f, field("b"), h5::TypeOf<std::int32_t>::file(), 4, 1, chunk);
    create_table(ctx, f, field("feature"), h5::TypeOf<std::uint8_t>::file(), 1, 1, chunk);
    for (const char* v : {"point", "normal", "branch"})
      create_table(ctx, f, field(v), h5::TypeOf<double>::file(), 8, 2, chunk);
    for (const char* s : {"gap", "fn", "ft"})
      create_table(ctx, f, field(s), h5::TypeOf<double>::file(), 8, 1, chunk);
    h5::Dataset off =
        create_table(ctx, f, layout::kFrameOffset, h5::TypeOf<std::int64_t>::file(), 8);
    const std::int64_t zero = 0;
    h5::append_rows(ctx, off.get(), layout::kFrameOffset, H5T_NATIVE_INT64, 1, &zero);
  }
  // The series: step and time shared by every column's group (see layout.hpp).
  create_table(ctx, f, layout::kSeriesStep, h5::TypeOf<std::int64_t>::file(), 8);
  create_table(ctx, f, layout::kSeriesTime, h5::TypeOf<double>::file(), 8);
  for (const SeriesColumn& c : layout::series_layout()) {
    if (c.path == layout::kSeriesStep || c.path == layout::kSeriesTime) continue;
    const bool i32 = c.kind == SeriesColumn::Kind::Int32;
    create_table(ctx, f, c.path,
                 i32 ? h5::TypeOf<std::int32_t>::file() : h5::TypeOf<double>::file(), i32 ? 4 : 8);
    const std::string group = c.path.substr(0, c.path.rfind('/'));
    if (group + "/step" == layout::kSeriesStep) continue;  // the group that owns them
    h5::hard_link(ctx, f, layout::kSeriesStep, group + "/step");
    h5::hard_link(ctx, f, layout::kSeriesTime, group + "/time");
  }
}

void Writer::Impl::create_grain_datasets(const Frame& fr) {
  const hid_t f = file.get();
  const hsize_t n = fr.grains();
  const std::string grains_path = layout::kGrains;
  h5::write_fixed(ctx, f, grains_path + "/diameter", h5::TypeOf<double>::file(), H5T_NATIVE_DOUBLE,
                  {n}, fr.diameter.data());
  h5::write_fixed(ctx, f, grains_path + "/lambda", h5::TypeOf<double>::file(), H5T_NATIVE_DOUBLE,
                  {n}, fr.lambda.data());
  for (const std::string& e : layout::grain_elements()) {
    const bool vector = e == "position" || e == "velocity";
    const bool glued = e == "glued";
    const std::size_t element = glued ? 1 : 8;
    const hsize_t components = vector ? 2 : 1;
    // One frame a chunk (a frame is read whole), split along the grains only past 1 MiB.
    const hsize_t per_chunk =
        std::min<hsize_t>(n, chunk_rows(element * components, layout::kMaxFrameChunkBytes));
    const hid_t type = glued ? h5::TypeOf<std::int8_t>::file() : h5::TypeOf<double>::file();
    const std::string value = layout::grain_value(e);
    if (vector)
      h5::create_extendable(ctx, f, value, type, {n, 2}, {1, per_chunk, 2});
    else
      h5::create_extendable(ctx, f, value, type, {n}, {1, per_chunk});
    link_frame_clock(ctx, f, value);
  }
}

void Writer::Impl::check_static(const Frame& fr) const {
  if (fr.grains() != grains)
    ctx.refuse(at_step(fr.step) + " has " + std::to_string(fr.grains()) +
               " grains, the archive's frames have " + std::to_string(grains));
  auto compare = [&](const std::vector<double>& frame, const std::vector<double>& archive,
                     const char* name) {
    for (std::size_t i = 0; i < grains; ++i)
      if (frame[i] != archive[i])
        ctx.refuse(std::string(name) + " of grain " + std::to_string(i) + " is " +
                   fmt::format("{:.17g}", frame[i]) + " in " + at_step(fr.step) + " but " +
                   fmt::format("{:.17g}", archive[i]) +
                   " in the archive (static per-grain data cannot change)");
  };
  compare(fr.diameter, diameter, "diameter");
  compare(fr.lambda, lambda, "lambda");
}

void Writer::Impl::write_frame(const Frame& fr) {
  const hid_t f = file.get();
  const hsize_t m = fr.contacts.size();
  ca.resize(m);
  cb.resize(m);
  cfeature.resize(m);
  cgap.resize(m);
  cfn.resize(m);
  cft.resize(m);
  cpoint.resize(m);
  cnormal.resize(m);
  cbranch.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    const FrameContact& c = fr.contacts[k];
    ca[k] = c.a;
    cb[k] = c.b;
    cfeature[k] = c.feature;
    cpoint[k] = c.point;
    cnormal[k] = c.normal;
    cgap[k] = c.gap;
    cfn[k] = c.fn;
    cft[k] = c.ft;
    cbranch[k] = c.branch;
  }
  // Order matters for a writer killed midway: the contacts first, frame_offset last, so that
  // consistent_extents() finds every frame up to the last complete one.
  auto field = [](const char* n) { return layout::contact_field(n); };
  append(ctx, f, field("a"), m, ca.data());
  append(ctx, f, field("b"), m, cb.data());
  append(ctx, f, field("feature"), m, cfeature.data());
  append(ctx, f, field("point"), m, doubles(cpoint));
  append(ctx, f, field("normal"), m, doubles(cnormal));
  append(ctx, f, field("gap"), m, cgap.data());
  append(ctx, f, field("fn"), m, cfn.data());
  append(ctx, f, field("ft"), m, cft.data());
  append(ctx, f, field("branch"), m, doubles(cbranch));

  append(ctx, f, layout::grain_value("position"), 1, doubles(fr.position));
  append(ctx, f, layout::grain_value("angle"), 1, fr.angle.data());
  append(ctx, f, layout::grain_value("velocity"), 1, doubles(fr.velocity));
  append(ctx, f, layout::grain_value("angular_velocity"), 1, fr.angular_velocity.data());
  append(ctx, f, layout::grain_value("glued"), 1, fr.glued.data());

  const double scalars[] = {fr.strain, fr.period_origin, fr.period_length, fr.bottom_level,
                            fr.top_level};
  static_assert(std::size(scalars) == 5);
  for (std::size_t i = 0; i < layout::frame_scalars().size(); ++i)
    append(ctx, f, layout::frame_observable(layout::frame_scalars()[i]), 1, &scalars[i]);
  const double edges[2] = {fr.period_length, fr.height()};
  append(ctx, f, layout::kBoxEdges, 1, edges);
  append(ctx, f, layout::kFrameStep, 1, &fr.step);
  append(ctx, f, layout::kFrameTime, 1, &fr.time);
  const auto end = static_cast<std::int64_t>(contacts + m);
  append(ctx, f, layout::kFrameOffset, 1, &end);
  contacts += m;
  ++frames;
  last_frame_step = fr.step;
}

void Writer::Impl::truncate(hsize_t new_frames, hsize_t new_contacts, hsize_t new_rows) {
  const hid_t f = file.get();
  resize_all(ctx, f, detail::frame_datasets(ctx, f), new_frames);
  resize_all(ctx, f, {layout::kFrameOffset}, new_frames + 1);
  resize_all(ctx, f, detail::contact_datasets(), new_contacts);
  resize_all(ctx, f, detail::series_datasets(ctx, f), new_rows);
  frames = new_frames;
  contacts = new_contacts;
  rows = new_rows;
  load_state();
}

// The last steps, from the file.
void Writer::Impl::load_state() {
  const hid_t f = file.get();
  last_frame_step.reset();
  last_row_step.reset();
  std::int64_t s = 0;
  if (frames > 0) {
    h5::Dataset d = h5::open_dataset(ctx, f, layout::kFrameStep);
    h5::read_rows(ctx, d.get(), layout::kFrameStep, H5T_NATIVE_INT64, frames - 1, 1, 1, &s);
    last_frame_step = s;
  }
  if (rows > 0) {
    h5::Dataset d = h5::open_dataset(ctx, f, layout::kSeriesStep);
    h5::read_rows(ctx, d.get(), layout::kSeriesStep, H5T_NATIVE_INT64, rows - 1, 1, 1, &s);
    last_row_step = s;
  }
}

Writer::Writer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Writer::Writer(Writer&& other) noexcept = default;
Writer& Writer::operator=(Writer&& other) noexcept = default;
Writer::~Writer() = default;

Writer::Impl& Writer::impl() const {
  if (!impl_) throw ArchiveError("archive writer: used after it was moved from");
  return *impl_;
}

Writer Writer::create(const std::filesystem::path& path, const ArchiveHeader& header) {
  h5::Lock lock;
  auto impl = std::make_unique<Impl>(path);
  impl->file =
      h5::File(impl->ctx.id(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                            "cannot create the file", ""));
  impl->create_layout(header);
  impl->flush();
  spdlog::debug("archive '{}': created for run '{}'", impl->ctx.path(), header.run_name);
  return Writer(std::move(impl));
}

Writer Writer::open_append(const std::filesystem::path& path) {
  h5::Lock lock;
  auto impl = std::make_unique<Impl>(path);
  const h5::Ctx& ctx = impl->ctx;
  impl->file = detail::open_archive(ctx, H5F_ACC_RDWR);
  const hid_t f = impl->file.get();
  if (h5::has_attr(ctx, f, layout::kCompleteAttr)) h5::delete_attr(ctx, f, layout::kCompleteAttr);
  if (h5::exists(ctx, f, layout::kResults)) h5::unlink(ctx, f, layout::kResults);

  const detail::Extents e = detail::consistent_extents(ctx, f);
  impl->grains = e.grains;
  if (e.grains > 0) {
    const std::string g = layout::kGrains;
    impl->diameter = h5::read_all<double>(ctx, f, g + "/diameter");
    impl->lambda = h5::read_all<double>(ctx, f, g + "/lambda");
  }
  // Cut what a killed writer left half-appended back to the consistent part.
  impl->truncate(e.frames, e.contacts, e.rows);
  // Series columns this archive predates: created, NaN for the rows it has.
  for (const SeriesColumn& c : layout::series_layout()) {
    if (!c.added_later || h5::exists(ctx, f, c.path)) continue;
    {
      h5::Dataset d = create_table(ctx, f, c.path, h5::TypeOf<double>::file(), 8);
      const std::vector<double> nan(e.rows, std::numeric_limits<double>::quiet_NaN());
      try {
        if (e.rows > 0)
          h5::append_rows(ctx, d.get(), c.path, H5T_NATIVE_DOUBLE, e.rows, nan.data());
      } catch (...) {
        // A column shorter than the others would cut every column to its length at the next
        // open (consistent_extents): without it, the next open creates it again.
        d.reset();
        h5::unlink(ctx, f, c.path);
        throw;
      }
    }
    const std::string group = c.path.substr(0, c.path.rfind('/'));
    h5::hard_link(ctx, f, layout::kSeriesStep, group + "/step");
    h5::hard_link(ctx, f, layout::kSeriesTime, group + "/time");
  }
  impl->flush();
  spdlog::debug("archive '{}': reopened with {} frames and {} series rows", ctx.path(), e.frames,
                e.rows);
  return Writer(std::move(impl));
}

void Writer::truncate_after(std::int64_t step) {
  h5::Lock lock;
  Impl& w = impl();
  w.require_open();
  const hid_t f = w.file.get();
  const std::vector<std::int64_t> frame_steps =
      h5::read_all<std::int64_t>(w.ctx, f, layout::kFrameStep);
  const std::vector<std::int64_t> row_steps =
      h5::read_all<std::int64_t>(w.ctx, f, layout::kSeriesStep);
  // Steps never decrease (append_* refuses it), so what is dropped is a suffix.
  const auto frames = static_cast<hsize_t>(
      std::upper_bound(frame_steps.begin(), frame_steps.end(), step) - frame_steps.begin());
  const auto rows = static_cast<hsize_t>(
      std::upper_bound(row_steps.begin(), row_steps.end(), step) - row_steps.begin());
  std::int64_t contacts = 0;
  h5::Dataset off = h5::open_dataset(w.ctx, f, layout::kFrameOffset);
  h5::read_rows(w.ctx, off.get(), layout::kFrameOffset, H5T_NATIVE_INT64, frames, 1, 1, &contacts);
  if (frames != w.frames || rows != w.rows)
    spdlog::info("archive '{}': dropping {} frames and {} series rows after step {}", w.ctx.path(),
                 w.frames - frames, w.rows - rows, step);
  w.truncate(frames, static_cast<hsize_t>(contacts), rows);
  w.flush();
}

void Writer::append_frame(const Frame& frame) {
  h5::Lock lock;
  Impl& w = impl();
  w.require_open();
  try {
    frame.validate();
  } catch (const std::invalid_argument& e) {
    w.ctx.refuse(at_step(frame.step) + " is refused: " + e.what());
  }
  if (frame.grains() == 0) w.ctx.refuse(at_step(frame.step) + " has no grains");
  if (w.last_frame_step && frame.step < *w.last_frame_step)
    w.ctx.refuse(at_step(frame.step) + " comes after a frame at step " +
                 std::to_string(*w.last_frame_step) + " (steps must not decrease)");
  if (w.grains > 0) {
    w.check_static(frame);
  } else {
    w.create_grain_datasets(frame);
    w.grains = frame.grains();
    w.diameter = frame.diameter;
    w.lambda = frame.lambda;
  }
  try {
    w.write_frame(frame);
  } catch (const ArchiveError&) {
    w.roll_back();
    throw;
  }
  w.flush();
}

void Writer::append_series(const SeriesRow& row) {
  append_series(std::span(&row, 1));
}

void Writer::append_series(std::span<const SeriesRow> rows) {
  h5::Lock lock;
  Impl& w = impl();
  w.require_open();
  if (rows.empty()) return;
  std::optional<std::int64_t> last = w.last_row_step;
  for (const SeriesRow& r : rows) {
    if (last && r.step < *last)
      w.ctx.refuse("a series row at step " + std::to_string(r.step) + " comes after one at step " +
                   std::to_string(*last) + " (steps must not decrease)");
    last = r.step;
  }
  const hsize_t n = rows.size();
  std::vector<std::int64_t> i64(n);
  std::vector<std::int32_t> i32(n);
  std::vector<double> f64(n);
  // "step" is the series' clock: it goes last, as frame_offset does for the frames.
  const SeriesColumn* step_column = nullptr;
  try {
    for (const SeriesColumn& c : layout::series_layout()) {
      switch (c.kind) {
        case SeriesColumn::Kind::Int64:
          if (c.path == layout::kSeriesStep) {
            step_column = &c;
            continue;
          }
          for (std::size_t k = 0; k < n; ++k)
            i64[k] = rows[k].*c.i64;
          append(w.ctx, w.file.get(), c.path, n, i64.data());
          break;
        case SeriesColumn::Kind::Int32:
          for (std::size_t k = 0; k < n; ++k)
            i32[k] = rows[k].*c.i32;
          append(w.ctx, w.file.get(), c.path, n, i32.data());
          break;
        case SeriesColumn::Kind::Double:
          for (std::size_t k = 0; k < n; ++k)
            f64[k] = rows[k].*c.f64;
          append(w.ctx, w.file.get(), c.path, n, f64.data());
          break;
      }
    }
    if (!step_column) w.ctx.refuse("the series layout has no step column");
    for (std::size_t k = 0; k < n; ++k)
      i64[k] = rows[k].*(step_column->i64);
    append(w.ctx, w.file.get(), step_column->path, n, i64.data());
  } catch (const ArchiveError&) {
    w.roll_back();
    throw;
  }
  w.rows += n;
  w.last_row_step = last;
  w.flush();
}

void Writer::write_results(const SteadyState& s, const CompressionReport& c,
                           const std::string& result_json) {
  h5::Lock lock;
  Impl& w = impl();
  w.require_open();
  const hid_t f = w.file.get();
  const h5::Ctx& ctx = w.ctx;
  if (h5::exists(ctx, f, layout::kResults)) h5::unlink(ctx, f, layout::kResults);
  const std::string results = layout::kResults;
  {
    h5::Group g = h5::create_group(ctx, f, results + "/steady_state");
    h5::write_attr<double>(ctx, g.get(), "from_strain", s.from_strain);
    h5::write_attr<std::int32_t>(ctx, g.get(), "rows", s.rows);
    const std::pair<const char*, const MeanStd*> values[] = {
        {"solid_fraction", &s.solid_fraction},
        {"q_over_p", &s.q_over_p},
        {"p", &s.p},
        {"coordination", &s.coordination},
        {"floating_fraction", &s.floating_fraction}};
    for (const auto& [name, v] : values) {
      h5::write_attr<double>(ctx, g.get(), std::string(name) + "_mean", v->mean);
      h5::write_attr<double>(ctx, g.get(), std::string(name) + "_std", v->std);
    }
  }
  {
    h5::Group g = h5::create_group(ctx, f, results + "/compression");
    h5::write_attr<std::int64_t>(ctx, g.get(), "steps", c.steps);
    h5::write_attr<std::int8_t>(ctx, g.get(), "reached", c.reached ? 1 : 0);
    h5::write_attr<double>(ctx, g.get(), "solid_fraction", c.solid_fraction);
    h5::write_attr<double>(ctx, g.get(), "p", c.p);
    h5::write_attr<double>(ctx, g.get(), "sxx_over_syy", c.sxx_over_syy);
    h5::write_attr<double>(ctx, g.get(), "period", c.period);
    h5::write_attr<double>(ctx, g.get(), "height", c.height);
  }
  h5::write_string_dataset(ctx, f, results + "/result_json", result_json);
  w.flush();
}

void Writer::finish() {
  h5::Lock lock;
  Impl& w = impl();
  w.require_open();
  h5::write_attr<std::int8_t>(w.ctx, w.file.get(), layout::kCompleteAttr, 1);
  w.flush();
  if (w.file.close() < 0) w.ctx.fail("cannot close the file", "");
  spdlog::debug("archive '{}': finished with {} frames and {} series rows", w.ctx.path(), w.frames,
                w.rows);
}

std::size_t Writer::frame_count() const {
  return impl().frames;
}
std::size_t Writer::series_count() const {
  return impl().rows;
}
const std::filesystem::path& Writer::path() const {
  return impl().path;
}

}  // namespace granular::archive
