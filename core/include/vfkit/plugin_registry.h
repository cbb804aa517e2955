#pragma once
/// @file plugin_registry.h
/// Discovery and loading of plugins. Plugins load by name, from the plugin search path only:
/// never from a path written in a fixture file, and a library is opened only when its plugin
/// is asked for (or when everything is listed).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "vfkit/sdk/plugin.h"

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
/// The registry indexes the search folders by file name alone: a plugin file is named
/// `vfkit_<kind>_<id>.so` (what vfkit_add_plugin builds), so building the index runs no code
/// from any library. A library is opened only when a plugin is asked for by name (find(),
/// create_robot(), create_primitive(), create_solver()), and then only that plugin's file; its
/// ABI version and descriptor are checked and the descriptor's kind and name must be the ones
/// its file name declares. Listing everything (plugins(), problems()) opens every indexed
/// library, once, on the first call.
///
/// Refused, each with a message in problems(): a relative search-path entry (it would be
/// resolved against the current directory; use an absolute path); a `.so` file not named
/// `vfkit_<kind>_<id>.so` (ignored for lookup); a file whose canonical path is outside the
/// canonical folder it was found in (a symbolic link out of the plugin folder); a second file
/// claiming a name already taken (the name becomes unusable); and, once opened, a library that
/// fails to load, is not a vfkit plugin, has another ABI version, a malformed descriptor, or a
/// descriptor that does not match its file name.
///
/// Thread-safe: lookups and the lazy loading take an internal lock.
class PluginRegistry {
 public:
  /// The default search path: the `vfkit/plugins` folder beside the core library (which is
  /// `lib/vfkit/plugins` in the build tree and under an install prefix), then each folder in
  /// the VFKIT_PLUGIN_PATH environment variable (colon-separated, empty entries skipped). The
  /// entries are returned as written; the constructor refuses relative ones.
  static std::vector<std::filesystem::path> default_search_path();

  /// Indexes `search_path` in order, by file name only: no library is opened.
  explicit PluginRegistry(std::vector<std::filesystem::path> search_path = default_search_path());
  ~PluginRegistry();
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;

  /// Every usable plugin, in search order. Opens every indexed library on the first call.
  const std::vector<PluginInfo>& plugins() const;
  /// One message per refused search-path entry or file, naming it and the reason. Opens every
  /// indexed library on the first call (a library's problems are known only once it is open).
  const std::vector<std::string>& problems() const;
  /// The folders indexed, in order: the absolute entries of the search path given.
  const std::vector<std::filesystem::path>& search_path() const noexcept { return search_path_; }

  /// The plugin `name` of `kind`, opening its library if it is not open yet. Throws
  /// InputError (empty path) for a name that contains anything but [a-z0-9_], that is
  /// unknown (the message lists the known plugins of that kind and the search path), of
  /// another kind, or ambiguous; throws PluginError, naming the file, when its library is
  /// refused.
  const PluginInfo& find(PluginKind kind, std::string_view name) const;

  /// Instantiates plugin `name` with its parameters. Throws as find(), and InputError for bad
  /// parameters (path relative to `params`).
  PluginPtr<Robot> create_robot(std::string_view name, const Json& params,
                                const ParamContext& context) const;
  /// As create_robot(), for a primitive plugin.
  PluginPtr<Primitive> create_primitive(std::string_view name, const Json& params,
                                        const ParamContext& context) const;
  /// As create_robot(), for a solver plugin.
  PluginPtr<Solver> create_solver(std::string_view name, const Json& params,
                                  const ParamContext& context) const;

 private:
  struct Entry;
  void index_folder(const std::filesystem::path& dir, std::set<std::filesystem::path>& seen);
  const Entry& opened(PluginKind kind, std::string_view name) const;  // lock held
  // opened() under the lock; an opened entry never changes, so it is read after the lock.
  const Entry& opened_for_create(PluginKind kind, std::string_view name) const;
  void open(Entry& entry) const;  // lock held
  void list_all() const;          // lock held

  std::vector<std::filesystem::path> search_path_;
  std::vector<std::string> index_problems_;
  mutable std::mutex mutex_;
  // Fixed in size after construction (references to entries stay valid); each entry's
  // library is opened lazily under mutex_.
  mutable std::vector<Entry> entries_;
  mutable bool listed_ = false;
  mutable std::vector<PluginInfo> infos_;
  mutable std::vector<std::string> problems_;
};

}  // namespace vfkit
