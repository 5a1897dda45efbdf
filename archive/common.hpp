// Internal: what the writer and the reader both do with an open archive: open and check it,
// and find the extent of its consistent part.
#pragma once

#include <string>
#include <vector>

#include "archive/h5.hpp"
#include "archive/layout.hpp"

namespace granular::archive::detail {

// Opens an existing archive (H5F_ACC_RDONLY or H5F_ACC_RDWR) after checking that the file
// exists, is HDF5, and carries our layout version; each refusal names the path.
h5::File open_archive(const h5::Ctx& ctx, unsigned flags);

// The datasets with one row per frame, per contact, per series row. Per-grain datasets are
// listed only once the first frame created them, series columns added later only where the
// archive has them.
std::vector<std::string> frame_datasets(const h5::Ctx& ctx, hid_t file);
std::vector<std::string> contact_datasets();
std::vector<std::string> series_datasets(const h5::Ctx& ctx, hid_t file);

// The consistent part of an archive: each group of datasets grows one by one during an append,
// so a writer killed in the middle of one leaves some longer than others. frames is the
// shortest of the frame datasets (and frame_offset minus one), contacts the offset of that
// frame, rows the shortest series dataset. Throws when the contact tables are shorter than the
// offsets claim (a damage no append order can produce).
struct Extents {
  hsize_t frames = 0, contacts = 0, rows = 0;
  hsize_t grains = 0;  // 0 before the first frame
};
Extents consistent_extents(const h5::Ctx& ctx, hid_t file);

}  // namespace granular::archive::detail
