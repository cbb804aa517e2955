#pragma once
/// @file page.h
/// The page of `vfkit view` (web/index.html and the bundled script, embedded in the program at
/// build time: it needs no file, network or CDN at run time).

#include <string>
#include <string_view>

#include "vfkit/sdk/params.h"

namespace vfkit::view {

/// web/index.html, which loads app.js and fetches scene.json.
std::string_view index_html() noexcept;
/// The bundled script (src/main.js with three.js, by web/build.mjs).
std::string_view app_js() noexcept;

/// One self-contained HTML file: the page with its script and `scene` inlined.
std::string standalone_html(const Json& scene);

}  // namespace vfkit::view
