// vfkit serve: the controller of a fixture assembly answering a robot over UDP
// (docs/serve.md, docs/protocol.md); with --bench, a simulated robot in the same process
// measures the round trip at the assembly's period.

#include <pthread.h>
#include <sched.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <vector>

#include <vfkit/client.h>
#include <vfkit/server.h>
#include <vfkit/sim/runner.h>
#include <vfkit/sim/statistics.h>

#include "cli.h"
#ifdef VFKIT_WITH_VIEW
#include "../view/live_view.h"
#endif

namespace vfkit::cli {
namespace {

double positive_option(const Args& args, const std::string& name, double fallback) {
  const auto text = args.value(name);
  if (!text) return fallback;
  const double v = parse_numbers(name, *text, 1)[0];
  if (!(v > 0.0)) throw InputError("--" + name, "expected a positive number, got " + *text);
  return v;
}

void print_counts(const ServeSession& session) {
  std::string counts;
  for (int k = 0; k < protocol::kLinkStatusCount; ++k) {
    const std::uint64_t n = session.counts()[static_cast<std::size_t>(k)];
    if (n == 0) continue;
    counts += (counts.empty() ? "" : ", ") + std::to_string(n) + " " +
              protocol::to_string(static_cast<protocol::LinkStatus>(k));
  }
  std::fprintf(stderr, "  states by link status: %s\n", counts.empty() ? "none" : counts.c_str());
}

// The simulated robot of --bench: a 1/period loop on absolute deadlines, integrating q <- q_next
// and pushing with the scenario's wrench (repeated over the bench's duration).
int bench(Controller& controller, Server& server, double seconds, bool realtime, int priority) {
  const Assembly& a = controller.assembly();
  const std::int64_t period_ns = std::llround(a.period * 1e9);
  const long cycles = std::lround(seconds / a.period);
  ForceProfile force;
  double scenario_duration = 0.0;
  if (!scenario_section(a).is_null()) {
    const Scenario scenario = parse_scenario(a);
    force = scenario.force;
    scenario_duration = scenario.duration;
  }
  if (realtime) {
    sched_param param{};
    param.sched_priority = priority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) != 0) {
      std::fprintf(stderr, "vfkit serve --bench: SCHED_FIFO refused for the robot's thread\n");
    }
  }
  // The answer must come within the period: later, the robot's cycle has missed its deadline.
  Client client({.server = server.local(), .bind = {0x7F000001, 0}, .timeout_ns = period_ns});
  std::vector<double> rtt_us;
  rtt_us.reserve(static_cast<std::size_t>(cycles));
  VectorX q = controller.initial_configuration();
  const int dof = controller.dof();
  long missed = 0, holds = 0;
  protocol::Command command;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (long k = 0; k < cycles; ++k) {
    const double t = scenario_duration > 0.0 ? std::fmod(k * a.period, scenario_duration) : 0.0;
    const Vector6 w = force.at(t);
    std::array<double, 6> wrench{};
    for (int j = 0; j < 6; ++j) wrench[static_cast<std::size_t>(j)] = w[j];
    const std::int64_t sent = monotonic_ns();
    const ExchangeResult r = client.cycle(q.data(), dof, wrench, command);
    const std::int64_t received = monotonic_ns();
    if (r != ExchangeResult::ok) {
      ++missed;
    } else {
      rtt_us.push_back(static_cast<double>(received - sent) * 1e-3);
      if (received - sent > period_ns) ++missed;
      if (command.link != protocol::LinkStatus::ok) {
        ++holds;
      } else {
        for (int j = 0; j < dof; ++j) q[j] = command.q_next[static_cast<std::size_t>(j)];
      }
    }
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1000000000) {
      next.tv_nsec -= 1000000000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  std::sort(rtt_us.begin(), rtt_us.end());
  const auto quantile = [&](double p) { return quantile_of_sorted(rtt_us, p); };
  std::printf("cycles %ld, period %.3f ms, duration %.1f s\n", cycles, a.period * 1e3, seconds);
  std::printf("round trip (us): median %.1f, p99 %.1f, p99.9 %.1f, max %.1f\n", quantile(0.5),
              quantile(0.99), quantile(0.999), rtt_us.empty() ? std::nan("") : rtt_us.back());
  std::printf("missed deadlines %ld (no answer within the period), holds %ld\n", missed, holds);
  std::printf("server compute max %.1f us; realtime: %s\n",
              static_cast<double>(server.stats().max_compute_ns) * 1e-3,
              server.realtime_report().c_str());
  return missed == 0 ? kExitOk : kExitFailure;
}

int run(const Args& args) {
  if (args.positional.size() != 1) usage_error("serve", "expected exactly one FILE");
  const bool benching = args.has("bench");
  ServerOptions options;
  // The bench listens on a free port unless told otherwise.
  options.bind = parse_endpoint(
      args.value("bind").value_or(benching ? "127.0.0.1:0" : "127.0.0.1:47000"), "--bind");
  options.robot = parse_endpoint(args.value("robot").value_or("127.0.0.1:0"), "--robot");
  options.session.late_factor = positive_option(args, "late-factor", options.session.late_factor);
  options.session.timeout_periods = static_cast<int>(
      std::lround(positive_option(args, "timeout-periods", options.session.timeout_periods)));
  options.session.max_jump = positive_option(args, "max-jump", options.session.max_jump);
  options.realtime = args.has("realtime");
  options.priority = static_cast<int>(std::lround(positive_option(args, "priority", 80)));
  const double duration =
      positive_option(args, "duration", std::numeric_limits<double>::infinity());
  const double bench_seconds = benching ? positive_option(args, "bench", 60.0) : 0.0;

  PluginRegistry registry;
  Controller controller(load_assembly(args.positional[0]), registry);
  log_plugins(registry, controller.assembly());

  // SIGINT and SIGTERM are waited for by this thread: blocked before the loop's thread starts,
  // so it inherits the mask and is never interrupted by them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  // --view: the page of `vfkit view` following this session (tools/view/live_view.h); its
  // thread starts after the signal mask, like the loop's.
  Server* serving = nullptr;
#ifdef VFKIT_WITH_VIEW
  std::unique_ptr<view::LiveView> live;
  if (const auto text = args.value("view")) {
    const double port = parse_numbers("--view", *text, 1)[0];
    if (!(port >= 0 && port <= 65535 && port == std::floor(port))) {
      throw InputError("--view", "expected a port in [0, 65535], got " + *text);
    }
    try {
      live = std::make_unique<view::LiveView>(controller.assembly(), registry, "127.0.0.1",
                                              static_cast<std::uint16_t>(port));
    } catch (const std::runtime_error& e) {
      throw InputError("--view", e.what());
    }
    options.on_answer = [&serving, feed = &live->feed()](std::uint64_t) {
      feed->publish(serving->session().last_command());
    };
  }
#else
  if (args.has("view")) {
    throw InputError("--view",
                     "this vfkit was built without vfkit view (it needs Node.js and "
                     "tools/view/web/node_modules: tools/install_deps.sh)");
  }
#endif
  Server server(controller, options);
  serving = &server;
  server.start();
  std::printf("vfkit serve: listening on %s for %s (period %.6g s, %d joints, %zu fixtures)\n",
              to_string(server.local()).c_str(), to_string(options.robot).c_str(),
              controller.assembly().period, controller.dof(),
              controller.assembly().fixtures.size());
  if (options.realtime)
    std::printf("vfkit serve: realtime: %s\n", server.realtime_report().c_str());
#ifdef VFKIT_WITH_VIEW
  if (live) std::printf("vfkit serve: view on http://127.0.0.1:%u/\n", unsigned{live->port()});
#endif
  std::fflush(stdout);

  int status = kExitOk;
  if (benching) {
    status = bench(controller, server, bench_seconds, options.realtime, options.priority);
  } else {
    const double until = duration;
    timespec wait{0, 100000000};
    const std::int64_t start = monotonic_ns();
    while (static_cast<double>(monotonic_ns() - start) * 1e-9 < until) {
      if (sigtimedwait(&signals, nullptr, &wait) > 0) break;
    }
  }
  server.stop();
  const ServerStats stats = server.stats();
  std::fprintf(stderr,
               "vfkit serve: %llu datagrams, %llu ignored from other senders, %llu answers, %llu "
               "cycles, compute max %.1f us\n",
               static_cast<unsigned long long>(stats.datagrams),
               static_cast<unsigned long long>(stats.foreign),
               static_cast<unsigned long long>(stats.answers),
               static_cast<unsigned long long>(stats.cycles),
               static_cast<double>(stats.max_compute_ns) * 1e-3);
  print_counts(server.session());
  return status;
}

const bool registered = register_command({
    "serve",
    "answer a robot over UDP: states in, commands out, with a watchdog (docs/serve.md)",
    "usage: vfkit serve FILE [--bind ADDR:PORT] [--robot ADDR:PORT] [--realtime]\n"
    "                  [--priority P] [--late-factor F] [--timeout-periods N] [--max-jump X]\n"
    "                  [--duration S] [--bench S] [--view PORT]\n\n"
    "Runs the controller of fixture assembly FILE as a server: each state message (q, the\n"
    "user's wrench) from the robot is answered by a command message (dq, q_next, statuses,\n"
    "per-fixture errors). The protocol is docs/protocol.md; the failure policy docs/serve.md.\n\n"
    "--bind      where to listen (default 127.0.0.1:47000; the bench: 127.0.0.1:0)\n"
    "--robot     the only sender answered (default 127.0.0.1:0: any port of the loopback)\n"
    "--realtime  lock memory and run the loop under SCHED_FIFO (--priority, default 80) where\n"
    "            permitted; docs/serve.md says how to grant it\n"
    "--late-factor F      a state later than F periods after the previous is late (1.5)\n"
    "--timeout-periods N  periods without a usable state before the watchdog holds (10)\n"
    "--max-jump X         largest |q - last q_next| per joint, rad or m (0.001)\n"
    "--duration S         stop after S seconds (default: at SIGINT or SIGTERM)\n"
    "--bench S            run a simulated robot in this process for S seconds at the\n"
    "                     assembly's period and print the round-trip latency (median, p99,\n"
    "                     p99.9, max) and the missed deadlines\n"
    "--view PORT          serve the page of `vfkit view` on http://127.0.0.1:PORT/ (0: a\n"
    "                     free port), following the session: the robot at each command's\n"
    "                     q_next, the fixtures' regions there, status and slacks (10 Hz)\n\n"
    "Prints `vfkit serve: listening on ADDR:PORT ...` on stdout once the socket is bound\n"
    "(and `vfkit serve: view on URL` with --view).\n"
    "Exit status: 0, or 1 if the bench missed a deadline, 2 for bad input.\n\n"
    "example: vfkit serve configs/port_and_path.json --bench 60\n",
    {"bind", "robot", "priority", "late-factor", "timeout-periods", "max-jump", "duration", "view",
     "bench"},
    {"realtime"},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
