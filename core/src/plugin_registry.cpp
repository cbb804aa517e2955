#include "vfkit/plugin_registry.h"

#include <algorithm>
#include <cstdlib>
#include <regex>
#include <set>
#include <system_error>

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

struct PluginRegistry::Loaded {
  PluginInfo info;
  std::shared_ptr<const boost::dll::shared_library> library;
  const PluginDescriptor* descriptor = nullptr;
  std::vector<fs::path> duplicates;  // other libraries claiming the same name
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

PluginRegistry::PluginRegistry(std::vector<fs::path> search_path)
    : search_path_(std::move(search_path)) {
  std::set<fs::path> seen;
  for (const fs::path& dir : search_path_) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
      if (entry.is_regular_file(ec) && entry.path().extension() == ".so") {
        files.push_back(entry.path());
      }
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
      fs::path canonical = fs::weakly_canonical(file, ec);
      if (!seen.insert(ec ? file : canonical).second) continue;
      scan_library(file);
    }
  }
  for (const Loaded& l : loaded_) infos_.push_back(l.info);
}

PluginRegistry::~PluginRegistry() = default;

void PluginRegistry::scan_library(const fs::path& file) {
  const std::string where = file.string();
  auto library = std::make_shared<boost::dll::shared_library>();
  try {
    library->load(boost::dll::fs::path(where), boost::dll::load_mode::rtld_now);
  } catch (const std::exception& e) {
    problems_.push_back(where + ": cannot be loaded: " + e.what());
    return;
  }
  if (!library->has("vfkit_plugin_abi")) {
    problems_.push_back(where + ": not a vfkit plugin (no symbol vfkit_plugin_abi)");
    return;
  }
  const std::uint32_t abi = library->get<const std::uint32_t>("vfkit_plugin_abi");
  if (abi != kAbiVersion) {
    problems_.push_back(where + ": built for plugin ABI version " + std::to_string(abi) +
                        ", this vfkit uses ABI version " + std::to_string(kAbiVersion) +
                        "; rebuild the plugin against this vfkit");
    return;
  }
  if (!library->has("vfkit_plugin_descriptor")) {
    problems_.push_back(where +
                        ": missing symbol vfkit_plugin_descriptor (is the plugin "
                        "exported with a VFKIT_*_PLUGIN macro?)");
    return;
  }
  const PluginDescriptor* d = nullptr;
  try {
    d = library->get<const PluginDescriptor*()>("vfkit_plugin_descriptor")();
  } catch (const std::exception& e) {
    problems_.push_back(where + ": descriptor failed: " + e.what());
    return;
  }
  if (d == nullptr || !valid_kind(d->kind) || d->name == nullptr || !valid_name(d->name) ||
      d->version == nullptr || d->summary == nullptr || d->parameters == nullptr ||
      !has_factory(*d)) {
    problems_.push_back(where +
                        ": malformed plugin descriptor (needs a snake_case name, a "
                        "kind, a version, a summary, parameters and the kind's factory)");
    return;
  }
  Loaded loaded;
  loaded.info.name = d->name;
  loaded.info.kind = d->kind;
  loaded.info.version = d->version;
  loaded.info.abi_version = abi;
  loaded.info.summary = d->summary;
  loaded.info.library = file;
  try {
    loaded.info.parameters = d->parameters();
  } catch (const std::exception& e) {
    problems_.push_back(where + ": listing its parameters failed: " + e.what());
    return;
  }
  for (Loaded& other : loaded_) {
    if (other.info.name == loaded.info.name) {
      other.duplicates.push_back(file);
      problems_.push_back(where + ": plugin '" + loaded.info.name + "' is also provided by " +
                          other.info.library.string() +
                          "; the name cannot be used until one "
                          "of them leaves the plugin search path");
      return;
    }
  }
  loaded.library = std::move(library);
  loaded.descriptor = d;
  loaded_.push_back(std::move(loaded));
}

const PluginRegistry::Loaded& PluginRegistry::loaded(PluginKind kind, std::string_view name) const {
  if (!valid_name(name)) {
    throw InputError("", "invalid plugin name '" + std::string(name) +
                             "': plugins are loaded by name (snake_case) from the plugin search "
                             "path, never by file path");
  }
  for (const Loaded& l : loaded_) {
    if (l.info.name != name) continue;
    if (!l.duplicates.empty()) {
      throw InputError("", "plugin '" + std::string(name) + "' is ambiguous: provided by " +
                               l.info.library.string() + " and " + l.duplicates.front().string());
    }
    if (l.info.kind != kind) {
      throw InputError("", "plugin '" + std::string(name) + "' is a " + to_string(l.info.kind) +
                               " plugin, expected a " + to_string(kind) + " plugin");
    }
    return l;
  }
  std::string known;
  for (const Loaded& l : loaded_) {
    if (l.info.kind == kind) known += (known.empty() ? "" : ", ") + l.info.name;
  }
  std::string dirs;
  for (const fs::path& p : search_path_) dirs += (dirs.empty() ? "" : ":") + p.string();
  throw InputError("", "unknown " + std::string(to_string(kind)) + " plugin '" + std::string(name) +
                           "' (known: " + (known.empty() ? "none" : known) +
                           "; search path: " + dirs + ")");
}

const PluginInfo& PluginRegistry::find(PluginKind kind, std::string_view name) const {
  return loaded(kind, name).info;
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

PluginPtr<Robot> PluginRegistry::create_robot(std::string_view name, const Json& params,
                                              const ParamContext& context) const {
  const Loaded& l = loaded(PluginKind::robot, name);
  return make<Robot>(l.library, l.descriptor->create_robot, params, context, l.info.name);
}

PluginPtr<Primitive> PluginRegistry::create_primitive(std::string_view name, const Json& params,
                                                      const ParamContext& context) const {
  const Loaded& l = loaded(PluginKind::primitive, name);
  return make<Primitive>(l.library, l.descriptor->create_primitive, params, context, l.info.name);
}

PluginPtr<Solver> PluginRegistry::create_solver(std::string_view name, const Json& params,
                                                const ParamContext& context) const {
  const Loaded& l = loaded(PluginKind::solver, name);
  return make<Solver>(l.library, l.descriptor->create_solver, params, context, l.info.name);
}

}  // namespace vfkit
