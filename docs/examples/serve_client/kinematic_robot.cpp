// A kinematic robot driven by `vfkit serve`: each period it sends q and a constant push, and
// moves to the commanded q_next (or holds).
//
//   kinematic_robot 127.0.0.1:47000 CYCLES q0,q1,...   # exit 0 if every cycle was ok

#include <array>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <vfkit/client.h>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: kinematic_robot ADDR:PORT CYCLES q0,q1,...\n");
    return 2;
  }
  vfkit::Client client(
      {.server = vfkit::parse_endpoint(argv[1], "ADDR:PORT"), .timeout_ns = 1000000000});
  const int cycles = std::atoi(argv[2]);
  std::vector<double> q;
  std::stringstream text(argv[3]);
  for (std::string item; std::getline(text, item, ',');) q.push_back(std::stod(item));
  const std::array<double, 6> wrench{0.0, 1.0, 0.0, 0.0, 0.0, 0.0};  // N, in the input frame
  vfkit::protocol::Command command;
  int ok = 0;
  for (int k = 0; k < cycles; ++k) {
    if (client.cycle(q.data(), static_cast<int>(q.size()), wrench, command) !=
            vfkit::ExchangeResult::ok ||
        command.link != vfkit::protocol::LinkStatus::ok || command.cycle_status != 0) {
      continue;  // hold
    }
    ++ok;
    for (std::size_t j = 0; j < q.size(); ++j) q[j] = command.q_next[j];
  }
  std::printf("%d of %d cycles ok\n", ok, cycles);
  return ok == cycles ? 0 : 1;
}
