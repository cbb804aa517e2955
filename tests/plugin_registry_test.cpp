#include <dlfcn.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <functional>

#include <vfkit/plugin_registry.h>

namespace vfkit {
namespace {

namespace fs = std::filesystem;
const fs::path kPlugins = VFKIT_TEST_PLUGIN_DIR;

bool any_problem_contains(const PluginRegistry& r, const std::string& file,
                          const std::string& text) {
  return std::any_of(r.problems().begin(), r.problems().end(), [&](const std::string& p) {
    return p.find(file) != std::string::npos && p.find(text) != std::string::npos;
  });
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

TEST(PluginRegistry, FindsAPluginAndItsDescriptor) {
  PluginRegistry registry({kPlugins / "good"});
  EXPECT_TRUE(registry.problems().empty());
  const PluginInfo& info = registry.find(PluginKind::primitive, "lifetime_probe");
  EXPECT_EQ(info.kind, PluginKind::primitive);
  EXPECT_EQ(info.abi_version, kAbiVersion);
  EXPECT_EQ(info.summary, "test probe for library lifetime");
  ASSERT_EQ(info.parameters.size(), 1u);
  EXPECT_EQ(info.parameters[0].name, "value");
  EXPECT_EQ(info.library.filename(), "vfkit_primitive_lifetime_probe.so");
}

TEST(PluginRegistry, EachBrokenLibraryIsReportedByFileAndSkipped) {
  PluginRegistry registry({kPlugins / "broken", kPlugins / "good"});
  // Only the good folder's plugins are listed.
  EXPECT_EQ(registry.plugins().size(), PluginRegistry({kPlugins / "good"}).plugins().size());
  EXPECT_TRUE(
      any_problem_contains(registry, "vfkit_primitive_wrong_abi.so",
                           "built for plugin ABI version 999, this vfkit uses ABI version " +
                               std::to_string(kAbiVersion)));
  EXPECT_TRUE(any_problem_contains(registry, "vfkit_primitive_no_descriptor.so",
                                   "missing symbol vfkit_plugin_descriptor"));
  EXPECT_TRUE(any_problem_contains(registry, "vfkit_primitive_malformed_descriptor.so",
                                   "malformed plugin descriptor"));
  EXPECT_TRUE(any_problem_contains(registry, "vfkit_primitive_not_a_plugin.so",
                                   "not a vfkit plugin (no symbol vfkit_plugin_abi)"));
  EXPECT_TRUE(
      any_problem_contains(registry, "vfkit_primitive_unresolved_symbol.so", "cannot be loaded"));
  EXPECT_EQ(registry.problems().size(), 5u);
}

TEST(PluginRegistry, ABrokenLibraryAskedForByNameIsRefusedWithItsReason) {
  PluginRegistry registry({kPlugins / "broken", kPlugins / "good"});
  const std::string file = (kPlugins / "broken" / "vfkit_primitive_wrong_abi.so").string();
  EXPECT_EQ(error_of([&] { registry.create_primitive("wrong_abi", {}, {}); }),
            "plugin 'wrong_abi' cannot be used: " + file +
                ": built for plugin ABI version 999, this vfkit uses ABI version " +
                std::to_string(kAbiVersion) + "; rebuild the plugin against this vfkit");
  EXPECT_THROW(registry.find(PluginKind::primitive, "not_a_plugin"), PluginError);
  EXPECT_NE(error_of([&] {
              registry.create_primitive("unresolved_symbol", {}, {});
            }).find("vfkit_primitive_unresolved_symbol.so: cannot be loaded"),
            std::string::npos);
  // The good plugins beside them are unaffected.
  EXPECT_EQ(registry.find(PluginKind::primitive, "lifetime_probe").name, "lifetime_probe");
}

TEST(PluginRegistry, ADescriptorThatDoesNotMatchItsFileNameIsRefused) {
  PluginRegistry registry({kPlugins / "mismatch"});
  const fs::path dir = kPlugins / "mismatch";
  EXPECT_EQ(error_of([&] { registry.create_primitive("renamed_probe", {}, {}); }),
            "plugin 'renamed_probe' cannot be used: " +
                (dir / "vfkit_primitive_renamed_probe.so").string() +
                ": its descriptor declares the primitive plugin 'lifetime_probe' but its file "
                "name the primitive plugin 'renamed_probe'; refused (the file must be named "
                "vfkit_primitive_lifetime_probe.so)");
  EXPECT_EQ(error_of([&] { registry.create_robot("kind_probe", {}, {}); }),
            "plugin 'kind_probe' cannot be used: " + (dir / "vfkit_robot_kind_probe.so").string() +
                ": its descriptor declares the primitive plugin 'kind_probe' but its file name "
                "the robot plugin 'kind_probe'; refused (the file must be named "
                "vfkit_primitive_kind_probe.so)");
  // The name in the file is what a lookup uses: the descriptor's name is not known.
  EXPECT_EQ(error_of([&] {
              registry.create_primitive("lifetime_probe", {}, {});
            }).rfind("unknown primitive plugin 'lifetime_probe' (known: renamed_probe;", 0),
            0u);
  EXPECT_TRUE(registry.plugins().empty());
  EXPECT_EQ(registry.problems().size(), 2u);
}

// A fresh, empty folder under the system temporary folder, removed with the object.
struct TempDir {
  fs::path path;
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "vfkit_registry_XXXXXX").string();
    path = mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

TEST(PluginRegistry, BuildingTheIndexAndCreatingAPluginOpensNoOtherLibrary) {
  TempDir markers;
  setenv("VFKIT_TEST_MARKER_DIR", markers.path.c_str(), 1);
  const fs::path opened = markers.path / "static_marker";
  const fs::path misnamed = markers.path / "misnamed_marker";
  {
    PluginRegistry registry({kPlugins / "marker", kPlugins / "good"});
    PluginPtr<Primitive> probe = registry.create_primitive("lifetime_probe", {{"value", 0.5}}, {});
    EXPECT_EQ(probe->nominal_error(), 0.5);
    EXPECT_EQ(registry.find(PluginKind::primitive, "lifetime_probe").name, "lifetime_probe");
    EXPECT_EQ(error_of([&] {
                registry.create_solver("qp_missing", {}, {});
              }).rfind("unknown solver plugin 'qp_missing'", 0),
              0u);
    EXPECT_FALSE(fs::exists(opened)) << "the registry ran the static constructor of a library "
                                        "nobody asked for";
    EXPECT_FALSE(fs::exists(misnamed));
    // Listing opens every library named as a plugin (which proves the marker works), and
    // still not the misnamed one, which is only reported.
    EXPECT_TRUE(any_problem_contains(registry, "vfkit_primitive_static_marker.so",
                                     "not a vfkit plugin (no symbol vfkit_plugin_abi)"));
    EXPECT_TRUE(fs::exists(opened));
    EXPECT_FALSE(fs::exists(misnamed));
    EXPECT_TRUE(any_problem_contains(registry, "libmisnamed_marker.so",
                                     ": not named vfkit_<kind>_<id>.so (kind robot, primitive or "
                                     "solver; id snake_case); ignored"));
  }
  unsetenv("VFKIT_TEST_MARKER_DIR");
}

TEST(PluginRegistry, ASymbolicLinkOutOfThePluginFolderIsRefusedAndNeverOpened) {
  TempDir dir;
  TempDir markers;
  setenv("VFKIT_TEST_MARKER_DIR", markers.path.c_str(), 1);
  const fs::path target = fs::canonical(kPlugins / "marker" / "vfkit_primitive_static_marker.so");
  const fs::path link = dir.path / "vfkit_primitive_static_marker.so";
  fs::create_symlink(target, link);
  const fs::path folder = fs::canonical(dir.path);
  const std::string refusal = link.string() + ": resolves to " + target.string() +
                              ", outside its plugin folder " + folder.string() +
                              "; refused (plugins load from the search path only)";
  PluginRegistry registry({dir.path});
  EXPECT_EQ(error_of([&] { registry.create_primitive("static_marker", {}, {}); }),
            "plugin 'static_marker' cannot be used: " + refusal);
  EXPECT_THROW(registry.find(PluginKind::primitive, "static_marker"), PluginError);
  ASSERT_EQ(registry.problems().size(), 1u);
  EXPECT_EQ(registry.problems()[0], refusal);
  EXPECT_TRUE(registry.plugins().empty());
  EXPECT_FALSE(fs::exists(markers.path / "static_marker")) << "the linked library was opened";
  unsetenv("VFKIT_TEST_MARKER_DIR");
}

TEST(PluginRegistry, ARefusedLinkClaimsNoNameAndALinkInsideTheFolderIsUsed) {
  TempDir outside;
  TempDir inside;
  const fs::path probe = fs::canonical(kPlugins / "good" / "vfkit_primitive_lifetime_probe.so");
  fs::create_symlink(probe, outside.path / "vfkit_primitive_lifetime_probe.so");
  // Inside: the file itself lives in a subfolder of the search-path folder (not indexed), a
  // link to it in the folder.
  fs::create_directory(inside.path / "store");
  fs::copy_file(probe, inside.path / "store" / "probe.so");
  fs::create_symlink(inside.path / "store" / "probe.so",
                     inside.path / "vfkit_primitive_lifetime_probe.so");
  {
    PluginRegistry registry({outside.path, inside.path});
    EXPECT_EQ(registry.create_primitive("lifetime_probe", {{"value", 0.75}}, {})->nominal_error(),
              0.75);
    EXPECT_EQ(registry.find(PluginKind::primitive, "lifetime_probe").library,
              inside.path / "vfkit_primitive_lifetime_probe.so");
    ASSERT_EQ(registry.problems().size(), 1u);
    EXPECT_NE(registry.problems()[0].find("outside its plugin folder"), std::string::npos);
  }
}

TEST(PluginRegistry, RelativeSearchPathEntriesAreRefusedNotResolvedAgainstTheWorkingFolder) {
  // Restores the working folder and VFKIT_PLUGIN_PATH even if an assertion returns early.
  struct Restore {
    fs::path cwd = fs::current_path();
    ~Restore() {
      unsetenv("VFKIT_PLUGIN_PATH");
      fs::current_path(cwd);
    }
  } restore;
  fs::current_path(kPlugins);  // "good" would name a folder of plugins from here
  {
    PluginRegistry registry({"good", "./good", kPlugins / "mismatch"});
    ASSERT_EQ(registry.search_path().size(), 1u);
    EXPECT_EQ(registry.search_path()[0], kPlugins / "mismatch");
    EXPECT_NE(error_of([&] { registry.create_primitive("lifetime_probe", {}, {}); })
                  .find("search path: " + (kPlugins / "mismatch").string() +
                        "; refused relative entries: 'good' './good', use absolute paths)"),
              std::string::npos);
    EXPECT_EQ(registry.problems()[0],
              "plugin search path entry 'good' is relative and was refused (it would be "
              "resolved against the current directory): use an absolute path");
    EXPECT_TRUE(any_problem_contains(registry, "'./good'", "is relative and was refused"));
  }
  setenv("VFKIT_PLUGIN_PATH", "good", 1);
  {
    PluginRegistry registry;  // the default path: beside the core library, then "good"
    EXPECT_THROW(registry.find(PluginKind::primitive, "lifetime_probe"), InputError);
    EXPECT_TRUE(any_problem_contains(registry, "'good'", "use an absolute path"));
  }
}

TEST(PluginRegistry, TwoLibrariesWithOneNameMakeTheNameUnusable) {
  PluginRegistry registry({kPlugins / "duplicate_a", kPlugins / "duplicate_b"});
  EXPECT_TRUE(any_problem_contains(registry, "duplicate_b", "is also provided by"));
  EXPECT_NE(error_of([&] {
              registry.create_primitive("lifetime_probe", {}, {});
            }).find("plugin 'lifetime_probe' is ambiguous: provided by"),
            std::string::npos);
}

TEST(PluginRegistry, UnknownNamesListTheKnownOnesAndTheSearchPath) {
  PluginRegistry registry({kPlugins / "good"});
  EXPECT_EQ(
      error_of([&] { registry.create_primitive("stay_on_pint", {}, {}); }),
      "unknown primitive plugin 'stay_on_pint' (known: glitch, lifetime_probe; search path: " +
          (kPlugins / "good").string() + ")");
  EXPECT_EQ(error_of([&] { registry.create_solver("lifetime_probe", {}, {}); }),
            "plugin 'lifetime_probe' is a primitive plugin, expected a solver plugin");
}

TEST(PluginRegistry, NamesThatLookLikePathsAreRefused) {
  PluginRegistry registry({kPlugins / "good"});
  for (const char* name : {"../good/vfkit_primitive_lifetime_probe.so", "/tmp/x", "a/b", "A"}) {
    EXPECT_NE(error_of([&] { registry.create_primitive(name, {}, {}); })
                  .find("plugins are loaded by name (snake_case) from the plugin search path, "
                        "never by file path"),
              std::string::npos)
        << name;
  }
}

TEST(PluginRegistry, BadParametersArePathQualified) {
  PluginRegistry registry({kPlugins / "good"});
  EXPECT_EQ(error_of([&] {
              registry.create_primitive("lifetime_probe", {{"value", -2}}, {});
            }),
            "value: expected a non-negative number, got -2");
}

TEST(PluginRegistry, TheLibraryOutlivesEveryObjectMadeFromIt) {
  const std::string library = (kPlugins / "good" / "vfkit_primitive_lifetime_probe.so").string();
  PluginPtr<Primitive> probe;
  {
    PluginRegistry registry({kPlugins / "good"});
    probe = registry.create_primitive("lifetime_probe", {{"value", 0.25}}, {});
  }
  // The registry is gone; the object's code must still be mapped.
  void* handle = dlopen(library.c_str(), RTLD_NOW | RTLD_NOLOAD);
  ASSERT_NE(handle, nullptr) << "library unloaded while an object from it is alive";
  dlclose(handle);
  EXPECT_EQ(probe->shape(), ErrorShape::halfspace);
  EXPECT_EQ(probe->nominal_error(), 0.25);
  probe.reset();  // the last reference: destructor runs, then the library goes
  EXPECT_EQ(dlopen(library.c_str(), RTLD_NOW | RTLD_NOLOAD), nullptr)
      << "library still loaded after its last object died";
}

TEST(PluginRegistry, DefaultSearchPathStartsBesideTheCoreLibraryThenTheEnvironment) {
  setenv("VFKIT_PLUGIN_PATH", "/first:/second", 1);
  const std::vector<fs::path> path = PluginRegistry::default_search_path();
  unsetenv("VFKIT_PLUGIN_PATH");
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(path[0].filename(), "plugins");
  EXPECT_EQ(path[0].parent_path().filename(), "vfkit");
  EXPECT_EQ(path[1], fs::path("/first"));
  EXPECT_EQ(path[2], fs::path("/second"));
}

}  // namespace
}  // namespace vfkit
