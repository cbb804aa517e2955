// A descriptor whose name is a path and whose factory is missing.
#include <vfkit/sdk/plugin.h>

extern "C" BOOST_SYMBOL_EXPORT const std::uint32_t vfkit_plugin_abi;
const std::uint32_t vfkit_plugin_abi = vfkit::kAbiVersion;
extern "C" BOOST_SYMBOL_EXPORT const vfkit::PluginDescriptor* vfkit_plugin_descriptor();
const vfkit::PluginDescriptor* vfkit_plugin_descriptor() {
  static const vfkit::PluginDescriptor d{
      vfkit::PluginKind::primitive, "../evil", "1.0.0", "bad", nullptr, nullptr, nullptr, nullptr};
  return &d;
}
