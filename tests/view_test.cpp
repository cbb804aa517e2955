// vfkit view (tools/view): the scene's geometry against closed forms on the planar arm, the
// polytopes against their known vertices, the trace reader's errors, the HTTP server and the
// exported page. The page itself is tested in Chromium (tests/browser/view_test.mjs).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <thread>

#include <vfkit/fixture_errors.h>
#include <vfkit/fixture_layout.h>
#include <vfkit/polytope.h>
#include <vfkit/sdk/errors.h>
#include <vfkit/sim/runner.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "allocation_counter.h"
#include "http_server.h"
#include "live_feed.h"
#include "page.h"
#include "scene.h"

namespace vfkit {
namespace {

namespace fs = std::filesystem;

constexpr double kL1 = 0.3, kL2 = 0.2;
constexpr double kQ1 = 0.4, kQ2 = -0.7;

Vector3 tip(double q1, double q2) {
  return {kL1 * std::cos(q1) + kL2 * std::cos(q1 + q2),
          kL1 * std::sin(q1) + kL2 * std::sin(q1 + q2), 0.0};
}

// The planar arm with a point (nonlinear), a line (linear, 8 faces), a plane and the user's
// input (no constraint), started at (kQ1, kQ2).
Assembly assembly(const std::string& name = "arm") {
  const Json doc = {
      {"name", name},
      {"robot",
       {{"plugin", "planar_nlink"}, {"params", {{"links", {kL1, kL2}}}}, {"q0", {kQ1, kQ2}}}},
      {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
      {"fixtures",
       {{{"name", "point"},
         {"primitive", "stay_on_point"},
         {"frame", "tip"},
         {"params", {{"point", {0.35, 0.1, 0.0}}}},
         {"constraint", {{"form", "nonlinear"}, {"preferred", 0.3}}}},
        {{"name", "line"},
         {"primitive", "move_along_line"},
         {"frame", "tip"},
         {"params", {{"point", {0.0, 0.05, 0.0}}, {"direction", {1.0, 0.0, 0.0}}}},
         {"constraint",
          {{"form", "linear"},
           {"hyperplanes", 8},
           {"preferred", 0.1},
           {"limit", 0.3},
           {"slack_weight", 1.0}}}},
        {{"name", "plane"},
         {"primitive", "stay_above_plane"},
         {"frame", "tip"},
         {"params", {{"point", {0.0, -0.2, 0.0}}, {"normal", {0.0, 1.0, 0.0}}}},
         {"constraint", {{"form", "linear"}, {"preferred", 0.01}}}},
        {{"name", "hand"}, {"primitive", "follow_input"}, {"frame", "tip"}}}},
      {"solver", {{"plugin", "qp"}}},
  };
  return parse_assembly(doc, ".", "arm.json");
}

Vector3 vec(const Json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

PluginRegistry& registry() {
  static PluginRegistry r;
  return r;
}

TEST(Polytope, A16GonHasItsVerticesOnTheCircumcircleInOrderEachOnTwoFaces) {
  const FixtureLayout layout = make_fixture_layout(
      ConstraintSpec{
          .form = ConstraintForm::linear, .hyperplanes = 16, .preferred = 1.0, .limit = {}},
      ErrorShape::polygon, RegionUnit::length);
  const double h = 0.3;
  const std::vector<Vector3> v = view::polytope_vertices(layout.normals, 2, h);
  ASSERT_EQ(v.size(), 16u);
  for (std::size_t k = 0; k < v.size(); ++k) {
    EXPECT_NEAR(v[k].norm(), h / std::cos(std::numbers::pi / 16), 1e-12);
    const Eigen::VectorXd rows = layout.normals.leftCols(2) * v[k].head(2);
    EXPECT_EQ(((rows.array() - h).abs() < 1e-12).count(), 2) << "vertex " << k;
    EXPECT_LE(rows.maxCoeff(), h + 1e-12);
    // Counter-clockwise: each vertex turns left of the previous one.
    const Vector3& a = v[k];
    const Vector3& b = v[(k + 1) % v.size()];
    EXPECT_GT(a.x() * b.y() - a.y() * b.x(), 0.0);
  }
}

TEST(Polytope, PolyhedraHaveTheVerticesOfTheirSolidAndReachTheirCircumradius) {
  // The cube (6 faces): 8 vertices at sqrt(3) h; the icosahedron's 20 faces meet in 12.
  for (const auto& [faces, count] : {std::pair{6, 8u}, std::pair{20, 12u}, std::pair{16, 0u}}) {
    const std::vector<Vector3> normals = sphere_normals(faces);
    Eigen::Matrix<double, Eigen::Dynamic, 3> n(faces, 3);
    for (int k = 0; k < faces; ++k) n.row(k) = normals[static_cast<std::size_t>(k)].transpose();
    const double h = 0.5;
    const std::vector<Vector3> v = view::polytope_vertices(n, 3, h);
    if (count > 0) {
      EXPECT_EQ(v.size(), count) << faces << " faces";
    }
    double farthest = 0.0;
    for (const Vector3& x : v) {
      const Eigen::VectorXd rows = n * x;
      EXPECT_LE(rows.maxCoeff(), h * (1 + 1e-9));
      EXPECT_GE(((rows.array() - h).abs() < 1e-9).count(), 3);
      farthest = std::max(farthest, x.norm());
    }
    EXPECT_NEAR(farthest, circumradius(normals) * h, 1e-9) << faces << " faces";
  }
}

TEST(Scene, PlacesEachFixturesErrorSpaceAtItsClosedFormTarget) {
  const Assembly a = assembly();
  const Json scene = view::build_scene(a, registry(), std::nullopt);
  ASSERT_EQ(scene["samples"].size(), 1u);
  const Json& s = scene["samples"][0];
  EXPECT_EQ(s["status"], "q0");
  const Vector3 p = tip(kQ1, kQ2);
  // The last link origin is the tip (the planar arm's closed form).
  EXPECT_LT((vec(s["links"].back()) - p).norm(), 1e-7);
  EXPECT_LT((vec(s["frames"][0]) - p).norm(), 1e-7);
  const Json& point = s["fixtures"][0];
  const Json& line = s["fixtures"][1];
  const Json& plane = s["fixtures"][2];
  EXPECT_TRUE(s["fixtures"][3].is_null());  // the user's input has no region
  // The point's error space is centred on the point, one map column per axis.
  EXPECT_LT((vec(point["origin"]) - Vector3(0.35, 0.1, 0.0)).norm(), 1e-7);
  EXPECT_EQ(point["map"].size(), 3u);
  EXPECT_EQ(point["null"].size(), 0u);
  EXPECT_NEAR(point["error"].get<double>(), (p - Vector3(0.35, 0.1, 0.0)).norm(), 1e-7);
  // The line's zero-error point is the tip's foot on it; the error does not see the direction.
  EXPECT_LT((vec(line["origin"]) - Vector3(p.x(), 0.05, 0.0)).norm(), 1e-7);
  ASSERT_EQ(line["null"].size(), 1u);
  EXPECT_NEAR(std::abs(vec(line["null"][0]).x()), 1.0, 1e-7);
  // The plane's: the tip's foot on the plane, its map along the normal, the plane spanned by
  // the null vectors.
  EXPECT_LT((vec(plane["origin"]) - Vector3(p.x(), -0.2, 0.0)).norm(), 1e-7);
  ASSERT_EQ(plane["map"].size(), 1u);
  EXPECT_NEAR(std::abs(vec(plane["map"][0]).y()), 1.0, 1e-7);
  EXPECT_EQ(plane["null"].size(), 2u);
  // Regions in error space: the line's enforced limit is the inscribed octagon (vertices on
  // the limit circle), its preferred region sampled on the circle.
  const Json& f = scene["fixtures"][1];
  EXPECT_EQ(f["form"], "linear");
  EXPECT_EQ(f["regions"]["enforced_limit"].size(), 8u);
  for (const Json& v : f["regions"]["enforced_limit"]) {
    EXPECT_NEAR(std::hypot(v[0].get<double>(), v[1].get<double>()), 0.3, 1e-6);
  }
  for (const Json& v : f["regions"]["preferred"]) {
    EXPECT_NEAR(std::hypot(v[0].get<double>(), v[1].get<double>()), 0.1, 1e-6);
  }
  // Its band slack is radial: the preferred region is enforced exactly, the circle itself.
  EXPECT_EQ(f["band"], "radial");
  EXPECT_EQ(f["regions"]["enforced_preferred"], f["regions"]["preferred"]);
  // With the paper's slack per face the faces enforce it: the inscribed octagon of 0.1.
  Assembly per_face = assembly();
  per_face.fixtures[1].constraint->band = BandSlack::per_face;
  const Json g = view::build_scene(per_face, registry(), std::nullopt)["fixtures"][1];
  EXPECT_EQ(g["band"], "per_face");
  EXPECT_EQ(g["regions"]["enforced_preferred"].size(), 8u);
  for (const Json& v : g["regions"]["enforced_preferred"]) {
    EXPECT_NEAR(std::hypot(v[0].get<double>(), v[1].get<double>()), 0.1, 1e-6);
  }
  EXPECT_TRUE(scene["fixtures"][0]["exact"].get<bool>());
  EXPECT_FALSE(scene["fixtures"][3]["constrained"].get<bool>());
}

TEST(Scene, TracesThePapersSinusoidAndTheShaftLineThroughThePort) {
  // configs/port_and_path.json: the sinusoid c(s) = (s, A sin(2 pi s / lambda), 0) for s in
  // [start, end] (follow_curve's defaults), and the port at (0, 0, 0.03).
  register_assembly_section(kScenarioKey);  // the file's simulated user, unused here
  const Assembly a = load_assembly(fs::path(VFKIT_SOURCE_DIR) / "configs/port_and_path.json");
  const Json scene = view::build_scene(a, registry(), std::nullopt);
  const Json& path = scene["geometry"][0];
  const Json& port = scene["geometry"][1];
  const Json& sinusoid = a.fixtures[0].params["sinusoid"];
  const double A = sinusoid["amplitude"], lambda = sinusoid["wavelength"];
  const double start = sinusoid["start"], end = sinusoid["end"];
  ASSERT_TRUE(path.is_array());
  double lowest = 1.0, highest = -1.0;
  int on_curve = 0;
  for (const Json& j : path) {
    const Vector3 x = vec(j);
    lowest = std::min(lowest, x.x());
    highest = std::max(highest, x.x());
    if (x.x() < start || x.x() > end) continue;  // past an end: along the end's tangent
    EXPECT_NEAR(x.y(), A * std::sin(2.0 * std::numbers::pi * x.x() / lambda), 1e-6) << x.x();
    EXPECT_NEAR(x.z(), 0.0, 1e-9);
    ++on_curve;
  }
  EXPECT_LE(lowest, start);
  EXPECT_GE(highest, end);
  // At least one point per 0.5 mm of the curve's 15 mm.
  EXPECT_GE(on_curve, 30);
  // The port's: the line through the port along the shaft at q0.
  ASSERT_TRUE(port.is_array());
  const Json& shaft = scene["samples"][0]["frames"][2];
  const Vector3 axis(shaft[9].get<double>(), shaft[10].get<double>(), shaft[11].get<double>());
  const Vector3 target = vec(a.fixtures[1].params["port"]);
  double spread = 0.0;
  for (const Json& j : port) {
    EXPECT_LT((vec(j) - target).cross(axis).norm(), 1e-7);
    spread = std::max(spread, (vec(j) - target).norm());
  }
  EXPECT_GT(spread, 0.01);
  // No trace for the user's input, a 2-vector angle or a plane: here, none but these two.
  EXPECT_EQ(scene["geometry"].size(), a.fixtures.size());
}

TEST(Scene, CarriesTheUrdfsVisualGeometryAndEachLinksRotation) {
  // tests/data/view/visual_arm.urdf: the planar arm of this file (L1 0.3, L2 0.2) with a
  // cylinder on the base, a box on link1, a cylinder turned about y and a mesh on link2, a
  // sphere on the tip.
  const Assembly a = load_assembly(fs::path(VFKIT_TEST_DATA_DIR) / "view/visual_arm.json");
  const Json scene = view::build_scene(a, registry(), std::nullopt);
  const Json& robot = scene["robot"];
  const std::vector<std::string> links = robot["links"];
  const auto id = [&](const std::string& name) {
    return static_cast<int>(std::find(links.begin(), links.end(), name) - links.begin());
  };
  const Json& v = robot["visuals"];
  ASSERT_EQ(v.size(), 5u);
  EXPECT_EQ(v[0]["type"], "cylinder");
  EXPECT_EQ(v[0]["link"], id("base"));
  EXPECT_EQ(v[0]["color"], Json({0.6f, 0.6f, 0.65f, 1.0f}));  // the file's global material
  EXPECT_EQ(v[1]["type"], "box");
  EXPECT_EQ(v[1]["link"], id("link1"));
  EXPECT_EQ(v[1]["size"], Json({0.3, 0.04, 0.04}));
  EXPECT_NEAR(v[1]["origin"][0].get<double>(), 0.15, 1e-12);
  EXPECT_EQ(v[2]["type"], "cylinder");
  // rpy (0, pi/2, 0) as a quaternion: (0, sin pi/4, 0, cos pi/4).
  EXPECT_NEAR(v[2]["origin"][4].get<double>(), std::sin(std::numbers::pi / 4), 1e-7);
  EXPECT_NEAR(v[2]["origin"][6].get<double>(), std::cos(std::numbers::pi / 4), 1e-7);
  EXPECT_EQ(v[3]["type"], "mesh");
  EXPECT_EQ(v[3]["file"], "package://visual_arm/meshes/link2.stl");
  EXPECT_EQ(v[4]["type"], "sphere");
  EXPECT_EQ(v[4]["link"], id("tip"));
  // Each link's rotation at q0 = (0.4, -0.7): link2 and the tip are turned by q1 + q2 about z.
  const Json& sample = scene["samples"][0];
  const Json& r = sample["rotations"][static_cast<std::size_t>(id("tip"))];
  const double half = 0.5 * (0.4 - 0.7);
  EXPECT_NEAR(std::abs(r[2].get<double>()), std::abs(std::sin(half)), 1e-7);
  EXPECT_NEAR(std::abs(r[3].get<double>()), std::cos(half), 1e-7);
  EXPECT_LT((vec(sample["links"][static_cast<std::size_t>(id("tip"))]) - tip(0.4, -0.7)).norm(),
            1e-7);
  // Without a URDF there are none, and no rotations.
  const Json plain = view::build_scene(assembly(), registry(), std::nullopt);
  EXPECT_TRUE(plain["robot"]["visuals"].empty());
  EXPECT_FALSE(plain["samples"][0].contains("rotations"));
}

class SceneOfARun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vfkit_view_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write_trace(const std::string& text) { std::ofstream(dir_ / "trace.csv") << text; }
  fs::path dir_;
};

TEST_F(SceneOfARun, SamplesTheTraceAndDrawsTheRobotAtEachRecordedConfiguration) {
  const Assembly a = assembly();
  const view::SceneSampler sampler(a, registry());
  const std::vector<std::string>& joints = sampler.joint_names();
  ASSERT_EQ(joints.size(), 2u);
  std::string trace =
      "time,q_" + joints[0] + ",q_" + joints[1] + ",tip_x,tip_y,tip_z,line_slack,status\n";
  const int cycles = 50;
  for (int k = 0; k < cycles; ++k) {
    const double q1 = kQ1 + 0.01 * k, q2 = kQ2 - 0.005 * k;
    const Vector3 p = tip(q1, q2);
    trace += std::to_string(0.001 * k) + "," + std::to_string(q1) + "," + std::to_string(q2) + "," +
             std::to_string(p.x()) + "," + std::to_string(p.y()) + ",0," +
             std::to_string(1e-4 * k) + "," + (k == 7 ? "solver_failure" : "ok") + "\n";
  }
  write_trace(trace);
  view::SceneOptions options;
  options.max_samples = 10;
  const Json scene = view::build_scene(a, registry(), dir_, options);
  ASSERT_EQ(scene["samples"].size(), 10u);
  EXPECT_EQ(scene["samples"].front()["cycle"], 0);
  EXPECT_EQ(scene["samples"].back()["cycle"], cycles - 1);
  for (const Json& s : scene["samples"]) {
    const int k = s["cycle"].get<int>();
    const Vector3 p = tip(kQ1 + 0.01 * k, kQ2 - 0.005 * k);
    EXPECT_LT((vec(s["links"].back()) - p).norm(), 1e-5) << "cycle " << k;
    EXPECT_NEAR(s["fixtures"][1]["slack"].get<double>(), 1e-4 * k, 1e-9);
    EXPECT_FALSE(s["fixtures"][0].contains("slack"));  // no column for it
  }
  const Json& t = scene["trajectory"];
  ASSERT_EQ(t["frames"][0].size(), static_cast<std::size_t>(cycles));
  EXPECT_EQ(t["status"][7], "solver_failure");
  EXPECT_LT((vec(t["frames"][0][20]) - tip(kQ1 + 0.2, kQ2 - 0.1)).norm(), 1e-5);
}

TEST_F(SceneOfARun, ABadTraceIsAnErrorNamingTheFileAndTheLine) {
  const Assembly a = assembly();
  const view::SceneSampler sampler(a, registry());
  const std::string header =
      "time,q_" + sampler.joint_names()[0] + ",q_" + sampler.joint_names()[1] + ",status\n";
  const std::string file = (dir_ / "trace.csv").string();
  const auto message = [&](const std::string& text) {
    write_trace(text);
    try {
      view::build_scene(a, registry(), dir_);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(header + "0,0.1,0.2,ok\n0,0.1,x,ok\n"),
            file + ": line 3: column q_" + sampler.joint_names()[1] + ": not a number: \"x\"");
  EXPECT_EQ(message(header + "0,0.1,ok\n"), file + ": line 2: expected 4 values, got 3");
  EXPECT_EQ(message(header), file + ": the trace has no cycles");
  EXPECT_EQ(message("time,q_other,status\n0,1,ok\n"),
            file + ": no column q_" + sampler.joint_names()[0] +
                ": the run is of another robot than arm.json");
  EXPECT_EQ(message("a,b\n1,2\n"), file + ": not a vfkit run trace (no time and status columns)");
}

TEST(LiveFeed, PublishAllocatesNothingAndDropsRatherThanWaitForTheReader) {
  view::LiveFeed feed;
  protocol::Command out;
  EXPECT_EQ(feed.latest(out), 0u);
  // A reader polling as fast as it can, on its own thread, while the loop publishes.
  std::atomic<bool> done{false};
  std::thread reader([&] {
    protocol::Command seen;
    while (!done.load()) (void)feed.latest(seen);
  });
  protocol::Command c;
  c.dof = 7;
  constexpr int kPublished = 100000;
  std::uint64_t last_sequence = 0;
  {
    testing::AllocationScope scope;
    for (int k = 1; k <= kPublished; ++k) {
      c.sequence = static_cast<std::uint64_t>(k);
      c.q_next[0] = 1e-3 * k;
      feed.publish(c);
    }
    last_sequence = c.sequence;
    EXPECT_EQ(scope.allocations(), 0u);
  }
  done = true;
  reader.join();
  // Every publish either landed or was dropped while the reader held the buffer; the last one
  // that landed is whole (its q matches its sequence).
  const std::uint64_t landed = feed.latest(out);
  EXPECT_GE(landed, 1u);
  EXPECT_LE(landed, static_cast<std::uint64_t>(kPublished));
  EXPECT_LE(out.sequence, last_sequence);
  EXPECT_DOUBLE_EQ(out.q_next[0], 1e-3 * static_cast<double>(out.sequence));
}

TEST(FixtureErrors, LineariseAtAllocatesNothing) {
  const Assembly a = assembly();
  FixtureErrors errors(a, registry());
  std::vector<double> e(a.fixtures.size());
  ASSERT_TRUE(errors.evaluate(Eigen::Vector2d(kQ1, kQ2), e));
  FrameState state = errors.frame_state(0);
  ErrorValue value;
  testing::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    state.p_base.x() += 1e-4;
    EXPECT_TRUE(errors.linearise_at(1, state, value));
  }
  EXPECT_EQ(scope.allocations(), 0u);
  // The line's error at the moved point: its distance to y = 0.05, z = 0.
  EXPECT_NEAR(value.e.head(2).norm(), std::abs(state.p_base.y() - 0.05), 1e-12);
  EXPECT_FALSE(errors.linearise_at(3, state, value));  // the user's input: unconstrained
}

// GET or POST `target` on the server at `port`: the status and the body.
std::pair<int, std::string> request(std::uint16_t port, boost::beast::http::verb verb,
                                    const std::string& target) {
  namespace http = boost::beast::http;
  boost::asio::io_context io;
  boost::asio::ip::tcp::socket socket(io);
  socket.connect({boost::asio::ip::make_address("127.0.0.1"), port});
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  req.prepare_payload();
  http::write(socket, req);
  boost::beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(socket, buffer, res);
  return {res.result_int(), res.body()};
}

TEST(HttpServer, ServesThePageItsScriptAndTheSceneAndNothingElse) {
  const std::string scene = R"({"format":"vfkit-view-1"})";
  int live_calls = 0;
  view::HttpServer server("127.0.0.1", 0, scene, [&] {
    ++live_calls;
    return std::string(R"({"cycle":3})");
  });
  ASSERT_GT(server.port(), 0);
  std::atomic<bool> stop{false};
  std::thread thread([&] { server.run(stop); });
  namespace http = boost::beast::http;
  EXPECT_EQ(request(server.port(), http::verb::get, "/scene.json"), std::pair(200, scene));
  EXPECT_EQ(request(server.port(), http::verb::get, "/"),
            std::pair(200, std::string(view::index_html())));
  EXPECT_EQ(request(server.port(), http::verb::get, "/app.js?v=1"),
            std::pair(200, std::string(view::app_js())));
  EXPECT_EQ(request(server.port(), http::verb::get, "/live.json").second, R"({"cycle":3})");
  EXPECT_EQ(live_calls, 1);
  EXPECT_EQ(request(server.port(), http::verb::get, "/../etc/passwd").first, 404);
  EXPECT_EQ(request(server.port(), http::verb::post, "/scene.json").first, 405);
  stop = true;
  thread.join();
}

TEST(HttpServer, APortInUseIsAnErrorNamingTheAddress) {
  view::HttpServer first("127.0.0.1", 0, "{}");
  try {
    view::HttpServer second("127.0.0.1", first.port(), "{}");
    FAIL() << "bound a port in use";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(first.port())),
              std::string::npos)
        << e.what();
  }
}

TEST(StandaloneHtml, InlinesTheScriptAndTheSceneWhichCannotCloseItsElement) {
  const Assembly a = assembly("a </script><script>alert(1)</script> b");
  const Json scene = view::build_scene(a, registry(), std::nullopt);
  const std::string html = view::standalone_html(scene);
  EXPECT_EQ(html.find("src=\"app.js\""), std::string::npos);
  EXPECT_NE(html.find(std::string(view::app_js())), std::string::npos);
  // Two elements close: the scene's and the script's; the name's "</" is written "<\/".
  std::size_t closes = 0;
  for (std::size_t k = html.find("</script>"); k != std::string::npos;
       k = html.find("</script>", k + 1)) {
    ++closes;
  }
  EXPECT_EQ(closes, 2u);
  const std::size_t begin = html.find("<script id=\"vfkit-scene\" type=\"application/json\">");
  ASSERT_NE(begin, std::string::npos);
  const std::size_t from = html.find('>', begin) + 1;
  const Json back = Json::parse(html.substr(from, html.find("</script>", from) - from));
  EXPECT_EQ(back, scene);
}

}  // namespace
}  // namespace vfkit
