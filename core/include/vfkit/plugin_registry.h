#pragma once
/// @file plugin_registry.h
/// Discovery and loading of plugins. Plugins load by name, from the plugin search path only:
/// never from a path written in a fixture file.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vfkit/plugin.h"

namespace vfkit {

/// Deletes a plugin object, then releases its library: the library outlives every object made
/// from it (the object's destructor and vtable live in the library).
struct PluginDeleter {
  std::shared_ptr<const void> library;
  template <class T>
  /// Deletes `object`, then drops this reference to its library.
  void operator()(T* object) noexcept {
    delete object;
    library.reset();  // after the destructor ran: it lives in the library
  }
};
/// An object made by a plugin. Destroying it may unload the library if it held the last
/// reference.
template <class T>
using PluginPtr = std::unique_ptr<T, PluginDeleter>;

/// What is known of one discovered plugin.
struct PluginInfo {
  std::string name;
  PluginKind kind = PluginKind::primitive;
  std::string version;
  std::uint32_t abi_version = 0;
  std::string summary;
  std::filesystem::path library;
  std::vector<ParamInfo> parameters;
  /// The entry of `vfkit plugins --json`: name, kind, version, abi_version, summary,
  /// library, parameters.
  Json to_json() const;
};

/// The plugins found on a search path.
///
/// Every library in the search folders is opened once; a library that cannot be used (fails
/// to load, is not a vfkit plugin, has another ABI version, a malformed descriptor, or a name
/// already taken) is skipped and recorded in problems() with a message naming the file.
class PluginRegistry {
 public:
  /// The default search path: the `vfkit/plugins` folder beside the core library (which is
  /// `lib/vfkit/plugins` in the build tree and under an install prefix), then each folder in
  /// the VFKIT_PLUGIN_PATH environment variable (colon-separated).
  static std::vector<std::filesystem::path> default_search_path();

  /// Scans `search_path` in order.
  explicit PluginRegistry(std::vector<std::filesystem::path> search_path = default_search_path());
  ~PluginRegistry();
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;

  /// Every plugin found, in search order.
  const std::vector<PluginInfo>& plugins() const noexcept { return infos_; }
  /// One message per library that was skipped, naming the file and the reason.
  const std::vector<std::string>& problems() const noexcept { return problems_; }
  /// The folders scanned, in order.
  const std::vector<std::filesystem::path>& search_path() const noexcept { return search_path_; }

  /// The plugin `name` of `kind`. Throws InputError (empty path) for a name that contains
  /// anything but [a-z0-9_], or that is unknown: the message lists the known plugins of that
  /// kind and the search path.
  const PluginInfo& find(PluginKind kind, std::string_view name) const;

  /// Instantiates plugin `name` with its parameters. Throws InputError: unknown name (empty
  /// path), or bad parameters (path relative to `params`).
  PluginPtr<Robot> create_robot(std::string_view name, const Json& params,
                                const ParamContext& context) const;
  /// As create_robot(), for a primitive plugin.
  PluginPtr<Primitive> create_primitive(std::string_view name, const Json& params,
                                        const ParamContext& context) const;
  /// As create_robot(), for a solver plugin.
  PluginPtr<Solver> create_solver(std::string_view name, const Json& params,
                                  const ParamContext& context) const;

 private:
  struct Loaded;
  void scan_library(const std::filesystem::path& file);
  const Loaded& loaded(PluginKind kind, std::string_view name) const;

  std::vector<std::filesystem::path> search_path_;
  std::vector<PluginInfo> infos_;
  std::vector<Loaded> loaded_;
  std::vector<std::string> problems_;
};

}  // namespace vfkit
