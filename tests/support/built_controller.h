#pragma once
// A Controller built from an in-memory fixture assembly with the real plugins (the build's
// plugin folder through the default search path), for integration tests.

#include <memory>
#include <string>

#include <vfkit/controller.h>

namespace vfkit {

/// The registry outlives the controller whose plugins it loaded.
struct Built {
  PluginRegistry registry;
  std::unique_ptr<Controller> controller;
  explicit Built(const Json& document)
      : controller(
            std::make_unique<Controller>(parse_assembly(document, ".", "test.json"), registry)) {}
};

/// The InputError message building `document` gives, or "no error".
inline std::string build_error(const Json& document) {
  try {
    Built built(document);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace vfkit
