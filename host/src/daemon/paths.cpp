#include "daemon/paths.hpp"

#include <algorithm>
#include <array>
#include <cctype>

namespace tf::host::daemon {

namespace fs = std::filesystem;

std::optional<std::string> refuse_component(const std::string& name) {
  static const std::array<const char*, 6> reserved = {"thermoformd.sqlite", "admin-credentials.json", "incoming", "jobs",
                                                      "console", "lost+found"};
  if (name.empty()) return "an empty path component";
  if (name == "." || name == "..") return "\"" + name + "\" (no relative steps)";
  if (name[0] == '.') return "\"" + name + "\" (hidden names are reserved)";
  if (name.size() > 200) return "a name longer than 200 characters";
  for (unsigned char c : name)
    if (c == '/' || c == '\\' || c == 0 || c < 0x20) return "\"" + name + "\" (separators and control characters are not allowed)";
  if (std::find(reserved.begin(), reserved.end(), name) != reserved.end()) return "\"" + name + "\" (a reserved name)";
  return std::nullopt;
}

bool is_within(const fs::path& root, const fs::path& inner) {
  std::error_code ec;
  const fs::path r = fs::weakly_canonical(root, ec);
  if (ec) return false;
  const fs::path i = fs::weakly_canonical(inner, ec);
  if (ec) return false;
  auto ri = r.begin(), ii = i.begin();
  for (; ri != r.end(); ++ri, ++ii) {
    if (ri->empty()) continue;  // a trailing separator
    if (ii == i.end() || *ri != *ii) return false;
  }
  return true;
}

std::optional<fs::path> confined_path(const fs::path& root, const std::string& relative, std::string& why) {
  if (relative.empty()) {
    why = "an empty path";
    return std::nullopt;
  }
  if (relative[0] == '/') {
    why = "an absolute path (give a name relative to the folder)";
    return std::nullopt;
  }
  fs::path out = root;
  std::size_t start = 0;
  while (start <= relative.size()) {
    const auto slash = relative.find('/', start);
    const std::string part = relative.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (auto r = refuse_component(part)) {
      why = *r;
      return std::nullopt;
    }
    out /= part;
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  if (!is_within(root, out)) {
    why = "a path that leaves its folder";
    return std::nullopt;
  }
  return out;
}

}  // namespace tf::host::daemon
