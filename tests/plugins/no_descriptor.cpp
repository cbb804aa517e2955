// Has the ABI symbol but no descriptor.
#include <cstdint>

#include <vfkit/sdk/plugin.h>
#include <boost/config.hpp>

extern "C" BOOST_SYMBOL_EXPORT const std::uint32_t vfkit_plugin_abi;
const std::uint32_t vfkit_plugin_abi = vfkit::kAbiVersion;
