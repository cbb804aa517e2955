#include "page.h"

#include <stdexcept>

namespace vfkit::view {

// Written by embed.py from web/index.html and the bundle (view_assets.cpp in the build tree).
extern const char kIndexHtml[];
extern const unsigned long kIndexHtmlSize;
extern const char kAppJs[];
extern const unsigned long kAppJsSize;

std::string_view index_html() noexcept { return {kIndexHtml, kIndexHtmlSize}; }
std::string_view app_js() noexcept { return {kAppJs, kAppJsSize}; }

std::string standalone_html(const Json& scene) {
  std::string html(index_html());
  const std::string tag = "<script src=\"app.js\"></script>";
  const std::size_t at = html.find(tag);
  if (at == std::string::npos) throw std::logic_error("index.html does not load app.js");
  // Inside a <script> element only "</" can end it early; "<\/" is the same JSON string.
  std::string json = scene.dump();
  for (std::size_t k = json.find("</"); k != std::string::npos; k = json.find("</", k + 3)) {
    json.replace(k, 2, "<\\/");
  }
  // embed.py checked that the bundle has no "</script".
  const std::string inlined = "<script id=\"vfkit-scene\" type=\"application/json\">" + json +
                              "</script>\n<script>" + std::string(app_js()) + "</script>";
  html.replace(at, tag.size(), inlined);
  return html;
}

}  // namespace vfkit::view
