// Fuzz target `protocol`: any bytes as a datagram of the serve link (docs/protocol.md).
//  - The decoder never reads out of bounds; a datagram it accepts re-encodes to the same size,
//    and the re-encoding decodes to the same message (fields, not reserved bytes).
//  - Fed to a ServeSession of a planar arm (the clock advancing one period per input, so that
//    states in sequence reach the controller): no answer commands motion unless its link status
//    is ok, and every dq is finite.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>

#include <vfkit/serve_session.h>

#include "fuzz_check.h"

namespace {

using namespace vfkit;

template <class Message>
void check_round_trip(const std::uint8_t* data, std::size_t size) {
  static Message first, second;
  if (protocol::decode(data, size, first) != protocol::DecodeError::none) return;
  static std::uint8_t buffer[protocol::kMaxMessageSize];
  const std::size_t n = protocol::encode(first, buffer, sizeof buffer);
  VFKIT_FUZZ_CHECK(n == size, "re-encoded %zu bytes of a %zu-byte datagram", n, size);
  VFKIT_FUZZ_CHECK(protocol::decode(buffer, n, second) == protocol::DecodeError::none,
                   "the re-encoding does not decode");
  static std::uint8_t again[protocol::kMaxMessageSize];
  VFKIT_FUZZ_CHECK(
      protocol::encode(second, again, sizeof again) == n && std::memcmp(buffer, again, n) == 0,
      "decode and encode are not inverse");
}

struct Arm {
  PluginRegistry registry;
  std::unique_ptr<Controller> controller;
  std::unique_ptr<ServeSession> session;
  std::int64_t now = 0;
  Arm() {
    const Json doc = {
        {"robot",
         {{"plugin", "planar_nlink"},
          {"params", {{"links", {0.4, 0.3, 0.2}}}},
          {"q0", {0.3, 0.5, 0.4}}}},
        {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
        {"fixtures",
         {{{"name", "floor"},
           {"primitive", "stay_above_plane"},
           {"frame", "tip"},
           {"weight", 0.0},
           {"params", {{"point", {0.0, -1.0, 0.0}}, {"normal", {0.0, 1.0, 0.0}}}},
           {"constraint", {{"form", "linear"}, {"preferred", 0.0}}}},
          {{"name", "hand"},
           {"primitive", "follow_input"},
           {"frame", "tip"},
           {"params", {{"rotation", false}}}}}},
        {"solver", {{"plugin", "qp"}}},
    };
    controller = std::make_unique<Controller>(parse_assembly(doc, ".", "arm.json"), registry);
    session = std::make_unique<ServeSession>(*controller, SessionOptions{});
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check_round_trip<protocol::State>(data, size);
  check_round_trip<protocol::Command>(data, size);

  static Arm arm;
  arm.now += arm.session->period_ns();
  const protocol::Command* c = arm.session->on_datagram(data, size, arm.now);
  if (c == nullptr) return 0;
  for (int j = 0; j < c->dof; ++j) {
    const double dq = c->dq[static_cast<std::size_t>(j)];
    VFKIT_FUZZ_CHECK(std::isfinite(dq), "dq[%d] = %g", j, dq);
    VFKIT_FUZZ_CHECK(c->link == protocol::LinkStatus::ok || dq == 0.0,
                     "a hold (%s) commands dq[%d] = %g", protocol::to_string(c->link), j, dq);
  }
  return 0;
}
