#include "client/output_file.hpp"

#include <fstream>
#include <system_error>

#include "client/rpc_error.hpp"

namespace granular::client {

void write_output_file(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    if (!file) throw ClientError(kExitFailure, "cannot write " + tmp.string());
    file.write(content.data(), static_cast<std::streamsize>(content.size()));
    file.flush();
    if (!file) {
      file.close();
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw ClientError(kExitFailure, "cannot write " + tmp.string());
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw ClientError(kExitFailure, "cannot write " + path.string() + ": " + ec.message());
  }
}

}  // namespace granular::client
