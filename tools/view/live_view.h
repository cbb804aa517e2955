#pragma once
/// @file live_view.h
/// `vfkit serve --view`: the page of `vfkit view` served beside a running controller, following
/// it. The serve loop publishes every command into a LiveFeed; the page polls /live.json (10
/// times a second), answered on this view's own thread with a scene sample (scene.h) at the
/// command's q_next, its status and its slacks. The loop never waits for the view.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "live_feed.h"
#include "vfkit/assembly.h"
#include "vfkit/plugin_registry.h"

namespace vfkit::view {

class LiveView {
 public:
  /// Binds address:port (0: a free port) and starts serving. `assembly` must outlive the view.
  /// Throws InputError or PluginError as SceneSampler does, std::runtime_error if the port
  /// cannot be bound.
  LiveView(const Assembly& assembly, const PluginRegistry& registry, const std::string& address,
           std::uint16_t port);
  ~LiveView();  ///< stops serving
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  /// Where the serve loop publishes (ServerOptions::on_answer).
  LiveFeed& feed() noexcept;
  std::uint16_t port() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfkit::view
