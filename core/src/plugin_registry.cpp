#include "vfkit/plugin_registry.h"

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <regex>
#include <set>
#include <system_error>
#include <utility>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>

namespace vfkit {

namespace fs = std::filesystem;

const char* to_string(PluginKind kind) noexcept {
  switch (kind) {
    case PluginKind::robot:
      return "robot";
    case PluginKind::primitive:
      return "primitive";
    case PluginKind::solver:
      return "solver";
  }
  return "unknown";
}

Json PluginInfo::to_json() const {
  Json params = Json::array();
  for (const ParamInfo& p : parameters) params.push_back(p.to_json());
  return {{"name", name},        {"kind", vfkit::to_string(kind)},
          {"version", version},  {"abi_version", abi_version},
          {"summary", summary},  {"library", library.string()},
          {"parameters", params}};
}

struct PluginRegistry::Entry {
  PluginKind kind = PluginKind::primitive;  // from the file name
  std::string name;                         // from the file name
  fs::path file;                            // as found in its folder
  fs::path canonical;                       // what is opened
  std::vector<fs::path> duplicates;         // other files claiming the same name
  std::string refusal;                      // set at indexing: never opened
  bool opened = false;                      // open() ran (successfully or not)
  std::string problem;                      // why the library is refused, after open()
  PluginInfo info;
  std::shared_ptr<const boost::dll::shared_library> library;
  const PluginDescriptor* descriptor = nullptr;
};

namespace {

bool valid_name(std::string_view name) {
  static const std::regex pattern("[a-z][a-z0-9_]*");
  return !name.empty() && name.size() <= 64 && std::regex_match(name.begin(), name.end(), pattern);
}

bool valid_kind(PluginKind kind) {
  return kind == PluginKind::robot || kind == PluginKind::primitive || kind == PluginKind::solver;
}

bool has_factory(const PluginDescriptor& d) {
  switch (d.kind) {
    case PluginKind::robot:
      return d.create_robot != nullptr;
    case PluginKind::primitive:
      return d.create_primitive != nullptr;
    case PluginKind::solver:
      return d.create_solver != nullptr;
  }
  return false;
}

// The kind and id a plugin file name declares: `vfkit_<kind>_<id>.so`, or nothing.
std::optional<std::pair<PluginKind, std::string>> parse_file_name(const std::string& file) {
  constexpr std::string_view prefix = "vfkit_", suffix = ".so";
  if (file.size() <= prefix.size() + suffix.size() || file.rfind(prefix, 0) != 0 ||
      file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return std::nullopt;
  }
  const std::string stem = file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
  for (PluginKind kind : {PluginKind::robot, PluginKind::primitive, PluginKind::solver}) {
    const std::string k = std::string(to_string(kind)) + "_";
    if (stem.rfind(k, 0) != 0) continue;
    std::string id = stem.substr(k.size());
    if (!valid_name(id)) return std::nullopt;
    return std::make_pair(kind, std::move(id));
  }
  return std::nullopt;
}

// How the problem of a relative search-path entry starts: "<this>'<entry>' is relative...".
constexpr std::string_view kRelativeEntry = "plugin search path entry ";  // then '<entry>'

// Whether `path` is `dir` or lies below it (both canonical).
bool is_within(const fs::path& path, const fs::path& dir) {
  auto p = path.begin();
  for (auto d = dir.begin(); d != dir.end(); ++d, ++p) {
    if (p == path.end() || *p != *d) return false;
  }
  return true;
}

}  // namespace

std::vector<fs::path> PluginRegistry::default_search_path() {
  std::vector<fs::path> path;
  // The core library's own folder: <prefix>/lib/libvfkit_core.so -> <prefix>/lib/vfkit/plugins.
  boost::dll::fs::path core = boost::dll::this_line_location();
  path.push_back(fs::path(core.parent_path().string()) / "vfkit" / "plugins");
  if (const char* env = std::getenv("VFKIT_PLUGIN_PATH")) {
    std::string list(env);
    std::size_t start = 0;
    while (start <= list.size()) {
      std::size_t end = list.find(':', start);
      if (end == std::string::npos) end = list.size();
      if (end > start) path.emplace_back(list.substr(start, end - start));
      start = end + 1;
    }
  }
  return path;
}

PluginRegistry::PluginRegistry(std::vector<fs::path> search_path) {
  std::set<fs::path> seen;
  for (fs::path& dir : search_path) {
    if (dir.is_relative()) {
      index_problems_.push_back(std::string(kRelativeEntry) + "'" + dir.string() +
                                "' is relative and was refused (it would be resolved against "
                                "the current directory): use an absolute path");
      continue;
    }
    index_folder(dir, seen);
    search_path_.push_back(std::move(dir));
  }
}

PluginRegistry::~PluginRegistry() = default;

void PluginRegistry::index_folder(const fs::path& dir, std::set<fs::path>& seen) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  const fs::path folder = fs::canonical(dir, ec);
  if (ec) return;
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    // is_regular_file follows symbolic links; where they lead is checked below.
    std::error_code file_ec;
    if (entry.is_regular_file(file_ec) && entry.path().extension() == ".so") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    const std::string where = file.string();
    const auto declared = parse_file_name(file.filename().string());
    if (!declared) {
      index_problems_.push_back(where +
                                ": not named vfkit_<kind>_<id>.so (kind robot, primitive or "
                                "solver; id snake_case); ignored");
      continue;
    }
    std::error_code file_ec;
    fs::path canonical = fs::canonical(file, file_ec);
    if (file_ec) {
      index_problems_.push_back(where + ": cannot be resolved: " + file_ec.message());
      continue;
    }
    Entry entry;
    entry.kind = declared->first;
    entry.name = declared->second;
    entry.file = file;
    entry.canonical = canonical;
    if (!is_within(canonical, folder)) {
      // Never opened, and it claims no name: a real plugin of that name elsewhere on the
      // path stays usable.
      entry.refusal = where + ": resolves to " + canonical.string() +
                      ", outside its plugin folder " + folder.string() +
                      "; refused (plugins load from the search path only)";
      entries_.push_back(std::move(entry));
      continue;
    }
    if (!seen.insert(canonical).second) continue;  // the same file through another entry
    bool duplicate = false;
    for (Entry& other : entries_) {
      if (other.name != entry.name || !other.refusal.empty()) continue;
      other.duplicates.push_back(file);
      index_problems_.push_back(where + ": plugin '" + entry.name + "' is also provided by " +
                                other.file.string() +
                                "; the name cannot be used until one of them leaves the plugin "
                                "search path");
      duplicate = true;
      break;
    }
    if (!duplicate) entries_.push_back(std::move(entry));
  }
}

void PluginRegistry::open(Entry& entry) const {
  if (entry.opened) return;
  entry.opened = true;
  if (!entry.refusal.empty()) {
    entry.problem = entry.refusal;
    return;
  }
  const std::string where = entry.file.string();
  auto library = std::make_shared<boost::dll::shared_library>();
  try {
    library->load(boost::dll::fs::path(entry.canonical.string()), boost::dll::load_mode::rtld_now);
  } catch (const std::exception& e) {
    entry.problem = where + ": cannot be loaded: " + e.what();
    return;
  }
  if (!library->has("vfkit_plugin_abi")) {
    entry.problem = where + ": not a vfkit plugin (no symbol vfkit_plugin_abi)";
    return;
  }
  const std::uint32_t abi = library->get<const std::uint32_t>("vfkit_plugin_abi");
  if (abi != kAbiVersion) {
    entry.problem = where + ": built for plugin ABI version " + std::to_string(abi) +
                    ", this vfkit uses ABI version " + std::to_string(kAbiVersion) +
                    "; rebuild the plugin against this vfkit";
    return;
  }
  if (!library->has("vfkit_plugin_descriptor")) {
    entry.problem = where +
                    ": missing symbol vfkit_plugin_descriptor (is the plugin exported with a "
                    "VFKIT_*_PLUGIN macro?)";
    return;
  }
  const PluginDescriptor* d = nullptr;
  try {
    d = library->get<const PluginDescriptor*()>("vfkit_plugin_descriptor")();
  } catch (const std::exception& e) {
    entry.problem = where + ": descriptor failed: " + e.what();
    return;
  }
  if (d == nullptr || !valid_kind(d->kind) || d->name == nullptr || !valid_name(d->name) ||
      d->version == nullptr || d->summary == nullptr || d->parameters == nullptr ||
      !has_factory(*d)) {
    entry.problem = where +
                    ": malformed plugin descriptor (needs a snake_case name, a kind, a version, "
                    "a summary, parameters and the kind's factory)";
    return;
  }
  if (d->kind != entry.kind || entry.name != d->name) {
    entry.problem = where + ": its descriptor declares the " + to_string(d->kind) + " plugin '" +
                    d->name + "' but its file name the " + to_string(entry.kind) + " plugin '" +
                    entry.name + "'; refused (the file must be named vfkit_" + to_string(d->kind) +
                    "_" + d->name + ".so)";
    return;
  }
  PluginInfo info;
  info.name = d->name;
  info.kind = d->kind;
  info.version = d->version;
  info.abi_version = abi;
  info.summary = d->summary;
  info.library = entry.file;
  try {
    info.parameters = d->parameters();
  } catch (const std::exception& e) {
    entry.problem = where + ": listing its parameters failed: " + e.what();
    return;
  }
  entry.info = std::move(info);
  entry.library = std::move(library);
  entry.descriptor = d;
}

void PluginRegistry::list_all() const {
  if (listed_) return;
  problems_ = index_problems_;
  for (Entry& entry : entries_) {
    open(entry);
    if (entry.problem.empty()) {
      infos_.push_back(entry.info);
    } else {
      problems_.push_back(entry.problem);
    }
  }
  listed_ = true;
}

const std::vector<PluginInfo>& PluginRegistry::plugins() const {
  std::lock_guard<std::mutex> lock(mutex_);
  list_all();
  return infos_;
}

const std::vector<std::string>& PluginRegistry::problems() const {
  std::lock_guard<std::mutex> lock(mutex_);
  list_all();
  return problems_;
}

const PluginRegistry::Entry& PluginRegistry::opened(PluginKind kind, std::string_view name) const {
  if (!valid_name(name)) {
    throw InputError("", "invalid plugin name '" + std::string(name) +
                             "': plugins are loaded by name (snake_case) from the plugin search "
                             "path, never by file path");
  }
  for (Entry& e : entries_) {
    if (e.name != name || !e.refusal.empty()) continue;
    if (!e.duplicates.empty()) {
      throw InputError("", "plugin '" + std::string(name) + "' is ambiguous: provided by " +
                               e.file.string() + " and " + e.duplicates.front().string());
    }
    if (e.kind != kind) {
      throw InputError("", "plugin '" + std::string(name) + "' is a " + to_string(e.kind) +
                               " plugin, expected a " + to_string(kind) + " plugin");
    }
    open(e);
    if (!e.problem.empty()) {
      throw PluginError("plugin '" + std::string(name) + "' cannot be used: " + e.problem);
    }
    return e;
  }
  for (const Entry& e : entries_) {
    if (e.name == name) throw PluginError("plugin '" + e.name + "' cannot be used: " + e.refusal);
  }
  std::string message =
      "unknown " + std::string(to_string(kind)) + " plugin '" + std::string(name) + "' (known: ";
  bool any = false;
  for (const Entry& e : entries_) {
    if (e.kind != kind || !e.refusal.empty()) continue;
    if (any) message.append(", ");
    message.append(e.name);
    any = true;
  }
  if (!any) message.append("none");
  message.append("; search path: ");
  for (std::size_t i = 0; i < search_path_.size(); ++i) {
    if (i > 0) message.append(":");
    message.append(search_path_[i].string());
  }
  bool refused = false;
  for (const std::string& problem : index_problems_) {
    if (problem.rfind(kRelativeEntry, 0) != 0) continue;
    message.append(refused ? " " : "; refused relative entries: ");
    // "'<entry>'": from the opening quote to the one before " is relative".
    const std::size_t end = problem.find("' is relative", kRelativeEntry.size());
    message.append(problem, kRelativeEntry.size(), end + 1 - kRelativeEntry.size());
    refused = true;
  }
  if (refused) message.append(", use absolute paths");
  message.append(")");
  throw InputError("", message);
}

const PluginInfo& PluginRegistry::find(PluginKind kind, std::string_view name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return opened(kind, name).info;
}

namespace {

template <class T, class Factory>
PluginPtr<T> make(const std::shared_ptr<const boost::dll::shared_library>& library, Factory factory,
                  const Json& params, const ParamContext& context, const std::string& name) {
  T* object = nullptr;
  try {
    object = factory(params, context);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError("", "plugin '" + name + "' failed to initialise: " + e.what());
  }
  if (object == nullptr) throw PluginError("plugin '" + name + "' returned no object");
  return PluginPtr<T>(object, PluginDeleter{library});
}

}  // namespace

const PluginRegistry::Entry& PluginRegistry::opened_for_create(PluginKind kind,
                                                               std::string_view name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return opened(kind, name);
}

// The factories run outside the lock.
PluginPtr<Robot> PluginRegistry::create_robot(std::string_view name, const Json& params,
                                              const ParamContext& context) const {
  const Entry& e = opened_for_create(PluginKind::robot, name);
  return make<Robot>(e.library, e.descriptor->create_robot, params, context, std::string(name));
}

PluginPtr<Primitive> PluginRegistry::create_primitive(std::string_view name, const Json& params,
                                                      const ParamContext& context) const {
  const Entry& e = opened_for_create(PluginKind::primitive, name);
  return make<Primitive>(e.library, e.descriptor->create_primitive, params, context,
                         std::string(name));
}

PluginPtr<Solver> PluginRegistry::create_solver(std::string_view name, const Json& params,
                                                const ParamContext& context) const {
  const Entry& e = opened_for_create(PluginKind::solver, name);
  return make<Solver>(e.library, e.descriptor->create_solver, params, context, std::string(name));
}

}  // namespace vfkit
