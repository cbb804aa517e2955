#include <dlfcn.h>
#include <gtest/gtest.h>

#include <algorithm>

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
      any_problem_contains(registry, "libtest_wrong_abi.so",
                           "built for plugin ABI version 999, this vfkit uses ABI version " +
                               std::to_string(kAbiVersion)));
  EXPECT_TRUE(any_problem_contains(registry, "libtest_no_descriptor.so",
                                   "missing symbol vfkit_plugin_descriptor"));
  EXPECT_TRUE(any_problem_contains(registry, "libtest_malformed_descriptor.so",
                                   "malformed plugin descriptor"));
  EXPECT_TRUE(any_problem_contains(registry, "libtest_not_a_plugin.so",
                                   "not a vfkit plugin (no symbol vfkit_plugin_abi)"));
  EXPECT_TRUE(any_problem_contains(registry, "libtest_unresolved_symbol.so", "cannot be loaded"));
  EXPECT_EQ(registry.problems().size(), 5u);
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
  EXPECT_EQ(error_of([&] { registry.create_primitive("stay_on_pint", {}, {}); }),
            "unknown primitive plugin 'stay_on_pint' (known: lifetime_probe; search path: " +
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
