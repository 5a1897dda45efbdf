// Files the client writes (a picture, a report): through a temporary beside the file and a
// rename, so a failed write never leaves half a file under the final name.
#pragma once

#include <filesystem>
#include <string_view>

namespace granular::client {

// Throws ClientError (exit 1) naming the path when the file cannot be written.
void write_output_file(const std::filesystem::path& path, std::string_view content);

}  // namespace granular::client
