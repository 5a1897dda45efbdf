// The architecture's arrows (docs/architecture.md), checked on the sources: every
// `#include "DIR/..."` of a file in a library's folder names that folder or one the library
// may depend on. A new include that goes up a layer (the engine reaching into the protocol,
// the analysis into the engine, service code into the engine or the protocol) fails here, naming
// the file, the line and the include.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Folder -> the folders its sources may include from (itself included). "granular" and
// "google" are the headers generated from proto/.
const std::map<std::string, std::set<std::string>>& allowed() {
  static const std::map<std::string, std::set<std::string>> table = {
      {"geometry", {"geometry"}},
      {"engine", {"engine", "geometry"}},
      {"analysis", {"analysis", "geometry"}},
      {"picture", {"picture", "analysis", "geometry"}},
      {"protocol", {"protocol", "engine", "analysis", "geometry"}},
      {"study", {"study", "protocol", "granular"}},
      {"db", {"db"}},
      {"archive", {"archive", "protocol", "analysis", "geometry"}},
      {"vtk_export", {"vtk_export", "archive", "picture", "analysis", "geometry"}},
      {"access", {"access"}},
      {"http", {"http"}},
      {"server",
       {"server", "access", "http", "db", "archive", "study", "protocol", "analysis", "picture",
        "geometry", "granular", "google"}},
      {"worker",
       {"worker", "access", "study", "archive", "vtk_export", "protocol", "engine", "analysis",
        "picture", "geometry", "granular", "google"}},
      {"report", {"report", "picture", "protocol", "analysis", "geometry"}},
      {"client", {"client", "access", "study", "report", "granular", "google"}},
      {"dashboard", {"dashboard", "access", "http", "granular", "google"}},
      {"bench", {"bench", "protocol", "engine", "analysis", "picture", "geometry"}},
      {"fuzz", {"fuzz", "study", "db", "archive", "granular"}},
  };
  return table;
}

struct Violation {
  std::string file;
  int line;
  std::string include;
};

std::vector<Violation> violations(const fs::path& root) {
  const std::regex include_re(R"re(^\s*#\s*include\s+"([a-z_]+)/)re");
  std::vector<Violation> out;
  for (const auto& [folder, ok] : allowed()) {
    const fs::path dir = root / folder;
    if (!fs::is_directory(dir)) {
      out.push_back({dir.string(), 0, "(the folder is missing)"});
      continue;
    }
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      const std::string ext = entry.path().extension().string();
      if (ext != ".hpp" && ext != ".cpp" && ext != ".h") continue;
      std::ifstream in(entry.path());
      std::string text;
      int n = 0;
      while (std::getline(in, text)) {
        ++n;
        std::smatch m;
        if (std::regex_search(text, m, include_re) && !ok.count(m[1].str()))
          out.push_back({fs::relative(entry.path(), root).string(), n, text});
      }
    }
  }
  return out;
}

TEST(Layering, EveryIncludeFollowsTheArrows) {
  const fs::path root = GRANULAR_SOURCE_DIR;
  const auto found = violations(root);
  for (const Violation& v : found)
    ADD_FAILURE() << v.file << ":" << v.line << ": " << v.include;
  EXPECT_TRUE(found.empty());
}

TEST(Layering, CheckFindsAnIncludeGoingUp) {
  // The check itself: an engine header that includes the protocol is caught.
  const fs::path root = fs::temp_directory_path() / "granular-layering-check";
  fs::remove_all(root);
  for (const auto& [folder, ok] : allowed())
    fs::create_directories(root / folder);
  std::ofstream(root / "engine" / "bad.hpp") << "#pragma once\n#include \"protocol/sample.hpp\"\n";
  std::ofstream(root / "analysis" / "good.hpp") << "#include \"geometry/vec2.hpp\"\n";
  const auto found = violations(root);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].file, "engine/bad.hpp");
  EXPECT_EQ(found[0].line, 2);
  fs::remove_all(root);
}

TEST(Layering, NoSourceOutsideTheKnownFolders) {
  // A new top-level folder with sources must get a row in the table above.
  const std::set<std::string> other = {"tests", "build", "docs", "deploy", "proto", ".git"};
  const fs::path root = GRANULAR_SOURCE_DIR;
  for (const auto& entry : fs::directory_iterator(root)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    if (other.count(name) || allowed().count(name) || name.rfind("build", 0) == 0 ||
        name.rfind('.', 0) == 0)
      continue;
    bool sources = false;
    for (const auto& f : fs::recursive_directory_iterator(entry.path()))
      sources = sources || f.path().extension() == ".cpp" || f.path().extension() == ".hpp";
    EXPECT_FALSE(sources) << name << "/ holds C++ sources but has no row in the layering table";
  }
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The folders the repository's .gitignore names ("/demo-data/", "demo-results/"): output of
// the programs (the demo's data, a build), not part of the tree.
std::set<std::string> ignored_folders(const fs::path& root) {
  std::set<std::string> out;
  std::ifstream in(root / ".gitignore");
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line.back() != '/') continue;
    line.pop_back();
    if (!line.empty() && line[0] == '/') line.erase(0, 1);
    if (!line.empty() && line.find_first_of("*/") == std::string::npos) out.insert(line);
  }
  return out;
}

// The folders of the repository's top level; build folders, ignored ones and hidden ones (but
// .ci) aside.
std::set<std::string> top_level_folders(const fs::path& root) {
  const std::set<std::string> ignored = ignored_folders(root);
  std::set<std::string> out;
  for (const auto& entry : fs::directory_iterator(root)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    if (name.rfind("build", 0) == 0 || (name[0] == '.' && name != ".ci") || ignored.count(name))
      continue;
    out.insert(name);
  }
  return out;
}

TEST(Layering, ReadmeLayoutTableMatchesTheTree) {
  const fs::path root = GRANULAR_SOURCE_DIR;
  const std::string readme = read_file(root / "README.md");
  const std::size_t from = readme.find("## Layout");
  ASSERT_NE(from, std::string::npos) << "README.md has no Layout section";
  const std::string section = readme.substr(from, readme.find("\n## ", from + 1) - from);
  const std::regex row_re(R"re(\n\| `([A-Za-z0-9_.-]+)/` \|)re");
  std::set<std::string> listed;
  for (std::sregex_iterator it(section.begin(), section.end(), row_re), end; it != end; ++it)
    listed.insert((*it)[1].str());
  const std::set<std::string> folders = top_level_folders(root);
  for (const std::string& f : folders)
    EXPECT_TRUE(listed.count(f)) << f << "/ is not in README.md's layout table";
  for (const std::string& f : listed)
    EXPECT_TRUE(folders.count(f)) << "README.md's layout table lists " << f
                                  << "/, which is not in the tree";
}

TEST(Layering, ArchitectureDocumentNamesEveryLibraryFolder) {
  const fs::path root = GRANULAR_SOURCE_DIR;
  const std::string doc = read_file(root / "docs" / "architecture.md");
  ASSERT_FALSE(doc.empty());
  for (const auto& [folder, ok] : allowed())
    EXPECT_NE(doc.find("`" + folder + "/"), std::string::npos)
        << "docs/architecture.md does not name " << folder << "/";
}

}  // namespace
