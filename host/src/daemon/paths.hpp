#pragma once
// Path confinement for names that come from clients (upload file names, download paths).
// A client path is split into components and refused if any is empty, ".", "..", hidden
// (leading '.'), contains a separator, a NUL or a backslash, or is a reserved name; the joined
// path is then compared with the root component by component (never by string prefix, which
// would let "/data/jobs2" pass for "/data/jobs"), after resolving symlinks.
#include <filesystem>
#include <optional>
#include <string>

namespace tf::host::daemon {

// One safe file-name component, or the reason it is refused.
std::optional<std::string> refuse_component(const std::string& name);
// root / relative, or std::nullopt with `why` set when the path leaves the root or names
// something refused. Symlinks inside root that point outside it are refused too.
std::optional<std::filesystem::path> confined_path(const std::filesystem::path& root, const std::string& relative,
                                                   std::string& why);
// True if `inner` (after canonicalisation) lies inside `root`, compared by components.
bool is_within(const std::filesystem::path& root, const std::filesystem::path& inner);

}  // namespace tf::host::daemon
