// Claims a future ABI version: the loader must refuse it before reading its descriptor.
#include <cstdint>

#include <boost/config.hpp>

extern "C" BOOST_SYMBOL_EXPORT const std::uint32_t vfkit_plugin_abi;
const std::uint32_t vfkit_plugin_abi = 999;
