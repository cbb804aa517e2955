#pragma once
/// @file detail/plugin_factory.h
/// Implementation of the export macros of plugin.h, not an interface: the factory and the
/// parameter list each VFKIT_*_PLUGIN macro points its descriptor at.

#include <type_traits>
#include <vector>

#include "vfkit/sdk/params.h"

namespace vfkit {
namespace plugin_detail {
/// The factory: reads PARAMS with its schema (throws InputError) and constructs the class.
template <class Base, class T, class P>
Base* create(const Json& params, const ParamContext& context) {
  static_assert(std::is_base_of_v<Base, T>,
                "the plugin class must derive from the kind's interface");
  static_assert(std::is_constructible_v<T, const P&>,
                "the plugin class must be constructible from its parameter struct");
  static const ParamSchema<P> schema;
  return new T(schema.read(params, context));
}
/// The parameter list of PARAMS, for the descriptor.
template <class P>
std::vector<ParamInfo> parameters() {
  return ParamSchema<P>().infos();
}
}  // namespace plugin_detail

}  // namespace vfkit
