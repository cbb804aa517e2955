#include "live_view.h"

#include <vector>

#include "http_server.h"
#include "scene.h"
#include "vfkit/controller.h"

namespace vfkit::view {

struct LiveView::Impl {
  SceneSampler sampler;
  LiveFeed feed;
  protocol::Command command;  // the reader's copy, on the view's thread
  std::vector<double> slacks;
  std::unique_ptr<HttpServer> server;
  std::atomic<bool> stop{false};
  std::thread thread;

  Impl(const Assembly& a, const PluginRegistry& registry) : sampler(a, registry) {}

  // /live.json: the latest command as a scene sample, or {"cycle": 0} before the first.
  std::string live() {
    const std::uint64_t published = feed.latest(command);
    if (published == 0) return R"({"cycle":0})";
    const Eigen::Map<const VectorX> q(command.q_next.data(), command.dof);
    slacks.assign(static_cast<std::size_t>(command.fixture_count), 0.0);
    for (int i = 0; i < command.fixture_count; ++i) {
      slacks[static_cast<std::size_t>(i)] = command.fixtures[static_cast<std::size_t>(i)].slack;
    }
    Json sample = sampler.sample(q, slacks);
    sample["cycle"] = published;
    sample["sequence"] = command.sequence;
    sample["t"] = static_cast<double>(command.stamp_ns) * 1e-9;
    sample["status"] = command.link == protocol::LinkStatus::ok
                           ? to_string(static_cast<CycleStatus>(command.cycle_status))
                           : to_string(command.link);
    return sample.dump();
  }
};

LiveView::LiveView(const Assembly& assembly, const PluginRegistry& registry,
                   const std::string& address, std::uint16_t port)
    : impl_(std::make_unique<Impl>(assembly, registry)) {
  Impl& s = *impl_;
  Json scene = s.sampler.scene_at_q0();
  scene["live"] = true;
  s.server = std::make_unique<HttpServer>(address, port, scene.dump(), [&s] { return s.live(); });
  s.thread = std::thread([&s] { s.server->run(s.stop); });
}

LiveView::~LiveView() {
  impl_->stop.store(true);
  if (impl_->thread.joinable()) impl_->thread.join();
}

LiveFeed& LiveView::feed() noexcept { return impl_->feed; }

std::uint16_t LiveView::port() const noexcept { return impl_->server->port(); }

}  // namespace vfkit::view
