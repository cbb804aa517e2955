// `vfkit serve` over loopback UDP: the paper's port-and-path scenario through the server and
// vfkit::client gives `vfkit run`'s trace (in this process, and through the vfkit program),
// faults on the wire are answered by holds, a dead robot meets the watchdog, other senders are
// ignored, and the serve loop allocates nothing.

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <vfkit/client.h>
#include <vfkit/server.h>
#include <vfkit/sim/runner.h>

#include "allocation_counter.h"

namespace vfkit {
namespace {

using protocol::Command;
using protocol::LinkStatus;

const std::string kPortAndPath = std::string(VFKIT_SOURCE_DIR) + "/configs/port_and_path.json";
constexpr std::int64_t kMs = 1000000;

// Timing checks that a loaded test machine could trip are relaxed where a test is not about
// them: nothing is late, the watchdog waits 2 s.
SessionOptions relaxed() {
  SessionOptions o;
  o.late_factor = 1e6;
  o.timeout_periods = 2000;
  return o;
}

ServerOptions on_free_port(const SessionOptions& session) {
  ServerOptions o;
  o.bind = {0x7F000001, 0};
  o.session = session;
  return o;
}

// Drives `cycles` cycles of the assembly's scenario through `client`, as `vfkit run` does
// (q <- q_next, the wrench of the scenario at k * period), and compares every row with `trace`.
void drive_and_compare(Client& client, Runner& r, const Trace& trace) {
  const Controller& controller = r.controller();
  const int dof = controller.dof();
  const double period = controller.assembly().period;
  const int q_col = trace.column("q_" + controller.robot().joint_names()[0]);
  std::vector<int> slack_cols, after_cols;
  for (const FixtureSpec& f : controller.assembly().fixtures) {
    slack_cols.push_back(trace.has_column(f.name + "_slack") ? trace.column(f.name + "_slack")
                                                             : -1);
    after_cols.push_back(trace.has_column(f.name + "_error_linearised")
                             ? trace.column(f.name + "_error_linearised")
                             : -1);
  }
  VectorX q = controller.initial_configuration();
  Command command;
  double worst = 0.0;
  for (int k = 0; k < trace.rows(); ++k) {
    for (int j = 0; j < dof; ++j) worst = std::max(worst, std::abs(q[j] - trace.at(k, q_col + j)));
    const Vector6 w = r.scenario().force.at(k * period);
    std::array<double, 6> wrench{};
    for (int j = 0; j < 6; ++j) wrench[static_cast<std::size_t>(j)] = w[j];
    ASSERT_EQ(client.cycle(q.data(), dof, wrench, command), ExchangeResult::ok) << "cycle " << k;
    ASSERT_EQ(command.link, LinkStatus::ok) << "cycle " << k << ": " << to_string(command.link);
    ASSERT_EQ(command.cycle_status, static_cast<int>(trace.status(k))) << "cycle " << k;
    for (std::size_t i = 0; i < slack_cols.size(); ++i) {
      if (slack_cols[i] < 0 || trace.status(k) != CycleStatus::ok) continue;
      worst = std::max(worst, std::abs(command.fixtures[i].slack - trace.at(k, slack_cols[i])));
      worst =
          std::max(worst, std::abs(command.fixtures[i].error_after - trace.at(k, after_cols[i])));
    }
    for (int j = 0; j < dof; ++j) q[j] = command.q_next[static_cast<std::size_t>(j)];
  }
  EXPECT_LE(worst, 1e-12);
}

TEST(Serve, PortAndPathThroughTheServerGivesTheTraceOfRun) {
  PluginRegistry registry;
  const Assembly assembly = load_assembly(kPortAndPath);
  Runner runner(assembly, registry);
  const Trace& trace = runner.run();
  ASSERT_GT(trace.rows(), 1000);

  Controller controller(assembly, registry);
  Server server(controller, on_free_port(relaxed()));
  server.start();
  Client client({.server = server.local(), .timeout_ns = 2000 * kMs});
  drive_and_compare(client, runner, trace);
  server.stop();
  EXPECT_EQ(server.stats().cycles, static_cast<std::uint64_t>(trace.rows()));
}

// Starts `vfkit serve` on a free port; returns its pid and port.
struct ServeProcess {
  pid_t pid = -1;
  std::uint16_t port = 0;
  ~ServeProcess() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      int status = 0;
      waitpid(pid, &status, 0);
    }
  }
};

TEST(Serve, PortAndPathThroughTheVfkitProgramGivesTheTraceOfRun) {
  int pipe_fd[2];
  ASSERT_EQ(pipe(pipe_fd), 0);
  ServeProcess serve;
  serve.pid = fork();
  ASSERT_GE(serve.pid, 0);
  if (serve.pid == 0) {
    dup2(pipe_fd[1], STDOUT_FILENO);
    close(pipe_fd[0]);
    execl(VFKIT_EXECUTABLE, VFKIT_EXECUTABLE, "serve", kPortAndPath.c_str(), "--bind",
          "127.0.0.1:0", "--late-factor", "1000000", "--timeout-periods", "2000", "--duration",
          "120", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(pipe_fd[1]);
  FILE* out = fdopen(pipe_fd[0], "r");
  char line[512] = {};
  ASSERT_NE(std::fgets(line, sizeof line, out), nullptr) << "vfkit serve printed nothing";
  const std::string text = line;
  const std::string key = "listening on 127.0.0.1:";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos) << text;
  serve.port = static_cast<std::uint16_t>(std::stoi(text.substr(at + key.size())));

  PluginRegistry registry;
  Runner runner(load_assembly(kPortAndPath), registry);
  const Trace& trace = runner.run();
  Client client({.server = {0x7F000001, serve.port}, .timeout_ns = 2000 * kMs});
  drive_and_compare(client, runner, trace);
  std::fclose(out);
}

struct Link : ::testing::Test {
  PluginRegistry registry;
  Assembly assembly = load_assembly(kPortAndPath);
  Controller controller{assembly, registry};
  std::unique_ptr<Server> server;
  std::unique_ptr<Client> client;
  VectorX q = controller.initial_configuration();
  std::array<double, 6> wrench{0, 1, 0, 0, 0, 0};
  Command command;

  void start(const SessionOptions& session) {
    server = std::make_unique<Server>(controller, on_free_port(session));
    server->start();
    client = std::make_unique<Client>(
        ClientOptions{.server = server->local(), .timeout_ns = 2000 * kMs});
  }
  void good_cycles(int n) {
    for (int k = 0; k < n; ++k) {
      ASSERT_EQ(client->cycle(q.data(), controller.dof(), wrench, command), ExchangeResult::ok);
      ASSERT_EQ(command.link, LinkStatus::ok) << to_string(command.link);
      for (int j = 0; j < controller.dof(); ++j) q[j] = command.q_next[static_cast<std::size_t>(j)];
    }
  }
  protocol::State state(std::uint64_t sequence) const {
    protocol::State s;
    s.sequence = sequence;
    s.stamp_ns = static_cast<std::uint64_t>(monotonic_ns());
    s.dof = controller.dof();
    for (int j = 0; j < s.dof; ++j) s.q[static_cast<std::size_t>(j)] = q[j];
    s.wrench = wrench;
    return s;
  }
  // Sends `s` and returns the link status of the answer to its sequence number.
  LinkStatus answer(const protocol::State& s) {
    EXPECT_TRUE(client->send(s));
    EXPECT_EQ(client->receive(s.sequence, command, 2000 * kMs), ExchangeResult::ok);
    return command.link;
  }
};

TEST_F(Link, LossReorderingDuplicationCorruptionJumpsAndNaNOnTheWireAreHeld) {
  start(relaxed());
  good_cycles(5);
  std::uint64_t seq = client->next_sequence();
  EXPECT_EQ(answer(state(seq + 1)), LinkStatus::missing) << "state seq was lost";
  EXPECT_EQ(answer(state(seq + 3)), LinkStatus::missing);
  EXPECT_EQ(answer(state(seq + 2)), LinkStatus::out_of_order) << "reordered";
  EXPECT_EQ(answer(state(seq + 3)), LinkStatus::duplicate);
  EXPECT_EQ(answer(state(seq + 4)), LinkStatus::ok);
  protocol::State stale = state(seq + 5);
  stale.stamp_ns -= 1000 * static_cast<std::uint64_t>(kMs);
  EXPECT_EQ(answer(stale), LinkStatus::stale);
  protocol::State jump = state(seq + 6);
  jump.q[0] += 0.01;
  EXPECT_EQ(answer(jump), LinkStatus::q_jump);
  for (int j = 0; j < controller.dof(); ++j)
    EXPECT_EQ(command.q_next[static_cast<std::size_t>(j)], jump.q[static_cast<std::size_t>(j)]);
  protocol::State nan = state(seq + 7);
  nan.wrench[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(answer(nan), LinkStatus::non_finite);

  std::uint8_t bytes[protocol::kMaxMessageSize];
  const std::size_t n = protocol::encode(state(seq + 8), bytes, sizeof bytes);
  bytes[n / 2] ^= 0x40;
  ASSERT_TRUE(client->send_bytes(bytes, n));
  ASSERT_EQ(client->receive_any(command, 2000 * kMs), ExchangeResult::ok);
  EXPECT_EQ(command.link, LinkStatus::corrupt);
  EXPECT_EQ(command.sequence, seq + 7) << "the last state's sequence: a corrupt one has none";
  for (int j = 0; j < controller.dof(); ++j)
    EXPECT_EQ(command.dq[static_cast<std::size_t>(j)], 0.0);
}

TEST_F(Link, ADeadRobotGetsOneTimeoutHoldThenSilenceUntilItSynchronisesAgain) {
  SessionOptions session = relaxed();
  session.timeout_periods = 50;  // 50 ms at 1 kHz
  start(session);
  good_cycles(3);
  const std::int64_t silent_since = monotonic_ns();
  ASSERT_EQ(client->receive_any(command, 2000 * kMs), ExchangeResult::ok) << "no timeout hold";
  EXPECT_EQ(command.link, LinkStatus::timeout);
  EXPECT_GE(monotonic_ns() - silent_since, 45 * kMs);
  EXPECT_EQ(client->receive_any(command, 100 * kMs), ExchangeResult::timeout) << "only once";
  EXPECT_TRUE(client->send(state(client->next_sequence())));
  EXPECT_EQ(client->receive_any(command, 100 * kMs), ExchangeResult::timeout)
      << "a state without sync is not answered";
  client->resynchronise();
  good_cycles(1);
  EXPECT_NE(command.flags & protocol::kFlagSynchronised, 0u) << "answered as a sync";
  good_cycles(2);
  server->stop();
  EXPECT_EQ(server->session().counts()[static_cast<std::size_t>(LinkStatus::timeout)], 1u);
  EXPECT_EQ(server->session().counts()[static_cast<std::size_t>(LinkStatus::not_synchronised)], 1u);
}

TEST(Serve, OnlyTheConfiguredRobotIsAnswered) {
  PluginRegistry registry;
  Controller controller(load_assembly(kPortAndPath), registry);
  UdpSocket robot({0x7F000001, 0}, "robot");
  ServerOptions options = on_free_port(relaxed());
  options.robot = robot.local();
  Server server(controller, options);
  server.start();

  Client stranger({.server = server.local(), .timeout_ns = 100 * kMs});
  const VectorX q = controller.initial_configuration();
  Command command;
  EXPECT_EQ(stranger.cycle(q.data(), controller.dof(), {}, command), ExchangeResult::timeout);

  protocol::State sync;
  sync.flags = protocol::kFlagSync;
  sync.sequence = 1;
  sync.dof = controller.dof();
  for (int j = 0; j < sync.dof; ++j) sync.q[static_cast<std::size_t>(j)] = q[j];
  std::uint8_t bytes[protocol::kMaxMessageSize];
  const std::size_t n = protocol::encode(sync, bytes, sizeof bytes);
  ASSERT_TRUE(robot.send_to(bytes, n, server.local()));
  Endpoint from;
  const long got = robot.receive(bytes, sizeof bytes, from, 2000 * kMs);
  ASSERT_GT(got, 0);
  EXPECT_EQ(from, server.local());
  ASSERT_EQ(protocol::decode(bytes, static_cast<std::size_t>(got), command),
            protocol::DecodeError::none);
  EXPECT_EQ(command.link, LinkStatus::ok);
  server.stop();
  EXPECT_EQ(server.stats().foreign, 1u);
  EXPECT_EQ(server.stats().answers, 1u);
}

TEST_F(Link, TheServeLoopAllocatesNothingPerCycle) {
  // The hook runs on the loop's thread: it reads that thread's allocation count after the
  // first answer and after the last.
  std::atomic<std::size_t> after_first{0}, after_last{0};
  constexpr std::uint64_t kCycles = 400;
  ServerOptions options = on_free_port(relaxed());
  options.on_answer = [&](std::uint64_t k) {
    if (k == 1) after_first = vfkit::testing::allocation_count();
    if (k == kCycles) after_last = vfkit::testing::allocation_count();
  };
  server = std::make_unique<Server>(controller, options);
  server->start();
  client =
      std::make_unique<Client>(ClientOptions{.server = server->local(), .timeout_ns = 2000 * kMs});
  good_cycles(static_cast<int>(kCycles) - 10);
  // Holds too: a duplicate and a corrupt datagram.
  const std::uint64_t seq = client->next_sequence() - 1;
  EXPECT_EQ(answer(state(seq)), LinkStatus::duplicate);
  std::uint8_t junk[40] = {};
  client->send_bytes(junk, sizeof junk);
  ASSERT_EQ(client->receive_any(command, 2000 * kMs), ExchangeResult::ok);
  good_cycles(8);
  server->stop();
  ASSERT_EQ(server->stats().answers, kCycles);
  EXPECT_EQ(after_last.load() - after_first.load(), 0u);
}

}  // namespace
}  // namespace vfkit
