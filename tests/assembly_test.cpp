#include <gtest/gtest.h>
#include <sys/stat.h>  // mkfifo
#include <unistd.h>    // getpid

#include <filesystem>
#include <fstream>

#include <vfkit/assembly.h>

namespace vfkit {
namespace {

namespace fs = std::filesystem;

Json valid_document() {
  return Json::parse(R"({
    "name": "example",
    "robot": {"plugin": "planar_nlink", "params": {"links": [0.3, 0.2]}, "q0": [0.1, 0.2]},
    "frames": [{"name": "tip", "link": "tip"},
               {"name": "shaft", "type": "closest_point", "link": "tip", "target": [0, 0, 0.03],
                "segment": [-0.1, 0.0]}],
    "fixtures": [{"name": "point", "primitive": "stay_on_point", "frame": "tip",
                  "params": {"point": [0.5, 0, 0]},
                  "constraint": {"form": "linear", "hyperplanes": 8, "preferred": 0.001,
                                 "limit": 0.002, "slack_weight": 0.001}},
                 {"primitive": "follow_input", "frame": "tip", "weight": 2}],
    "solver": {"plugin": "qp"},
    "input": {"frame": "tip", "force_gain": 0.02},
    "bounds": {"max_joint_step": [0.01]},
    "period": 0.002
  })");
}

std::string error_of(const Json& document) {
  try {
    parse_assembly(document, "/configs", "port.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Assembly, ParsesEveryEntryWithDefaults) {
  const Assembly a = parse_assembly(valid_document(), "/configs", "port.json");
  EXPECT_EQ(a.name, "example");
  EXPECT_EQ(a.robot.plugin, "planar_nlink");
  EXPECT_EQ(a.robot.q0, (std::vector<double>{0.1, 0.2}));
  ASSERT_EQ(a.frames.size(), 2u);
  EXPECT_EQ(a.frames[1].type, FrameType::closest_point);
  EXPECT_EQ(a.frames[1].segment, (std::vector<double>{-0.1, 0.0}));
  ASSERT_EQ(a.fixtures.size(), 2u);
  ASSERT_TRUE(a.fixtures[0].constraint);
  EXPECT_EQ(a.fixtures[0].constraint->form, ConstraintForm::linear);
  EXPECT_TRUE(a.fixtures[0].constraint->soft());
  EXPECT_EQ(a.fixtures[1].name, "fixture1");
  EXPECT_EQ(a.fixtures[1].weight, 2.0);
  EXPECT_FALSE(a.fixtures[1].constraint) << "no constraint entry: objective only";
  EXPECT_EQ(a.input.force_gain, 0.02);
  EXPECT_EQ(a.input.torque_gain, 0.1);
  EXPECT_EQ(a.period, 0.002);
  EXPECT_EQ(a.base_dir, fs::path("/configs"));
}

TEST(Assembly, LimitDefaultsToPreferredMakingAStrictlyHardConstraint) {
  Json d = valid_document();
  d["fixtures"][0]["constraint"].erase("limit");
  d["fixtures"][0]["constraint"].erase("slack_weight");
  const Assembly a = parse_assembly(d, "/configs", "port.json");
  EXPECT_FALSE(a.fixtures[0].constraint->limit);
  EXPECT_EQ(a.fixtures[0].constraint->outer(), 0.001);
  EXPECT_FALSE(a.fixtures[0].constraint->soft());
}

struct BadCase {
  const char* json_pointer;  // where to change the valid document
  Json value;                // new value (null: remove the key)
  const char* expected;
};

class AssemblyRejects : public ::testing::TestWithParam<BadCase> {};

TEST_P(AssemblyRejects, WithAPathQualifiedMessage) {
  const BadCase& c = GetParam();
  Json d = valid_document();
  const Json::json_pointer pointer(c.json_pointer);
  if (c.value.is_null()) {
    d[pointer.parent_pointer()].erase(pointer.back());
  } else {
    d[pointer] = c.value;
  }
  EXPECT_EQ(error_of(d), c.expected);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, AssemblyRejects,
    ::testing::Values(
        BadCase{"/robot", nullptr, "port.json: robot: required key is missing"},
        BadCase{"/robot/plugin", nullptr, "port.json: robot.plugin: required key is missing"},
        BadCase{"/robot/plugin", 3, "port.json: robot.plugin: expected a string, got 3"},
        BadCase{"/robot/q0", "zero", "port.json: robot.q0: expected an array, got \"zero\""},
        BadCase{"/robot/q0/1", "x", "port.json: robot.q0[1]: expected a number, got \"x\""},
        BadCase{"/frames", Json::array(),
                "port.json: frames: expected at least 1 element(s), got 0"},
        BadCase{"/frames/1/name", "tip", "port.json: frames[1].name: duplicate frame name 'tip'"},
        BadCase{"/frames/1/type", "wrist",
                "port.json: frames[1].type: expected one of: link, closest_point; got \"wrist\""},
        BadCase{"/frames/1/segment", Json::array({0.1, -0.1}),
                "port.json: frames[1].segment: expected [min, max] with min < max"},
        BadCase{"/frames/0/line_direction", Json::array({0, 0, 0}),
                "port.json: frames[0].line_direction: expected a non-zero vector, got [0,0,0]"},
        BadCase{"/fixtures/0/frame", "tpi",
                "port.json: fixtures[0].frame: unknown frame 'tpi' (frames: tip, shaft)"},
        BadCase{"/fixtures/0/weight", -1,
                "port.json: fixtures[0].weight: expected a number in [0, 1000000000], got -1"},
        BadCase{"/fixtures/0/weight", 1e10,
                "port.json: fixtures[0].weight: expected a number in [0, 1000000000], got "
                "10000000000.0"},
        BadCase{"/fixtures/0/constraint/slack_weight", 1e308,
                "port.json: fixtures[0].constraint.slack_weight: expected a number in [0, "
                "1000000], got 1e+308"},
        BadCase{"/fixtures/0/wieght", 1,
                "port.json: fixtures[0].wieght: unknown key (known: name, primitive, frame, "
                "weight, params, constraint)"},
        BadCase{"/fixtures/0/constraint/form", "quadratic",
                "port.json: fixtures[0].constraint.form: expected one of: linear, nonlinear; got "
                "\"quadratic\""},
        BadCase{"/fixtures/0/constraint/hyperplanes", 2,
                "port.json: fixtures[0].constraint.hyperplanes: expected an integer in [3, 256], "
                "got 2"},
        BadCase{"/fixtures/0/constraint/limit", 0.0005,
                "port.json: fixtures[0].constraint.limit: expected a number >= preferred (0.001), "
                "got 0.0005"},
        BadCase{"/fixtures/0/constraint/slack_weight", nullptr,
                "port.json: fixtures[0].constraint.stiffness: a soft constraint (limit > "
                "preferred) needs a positive stiffness (N/m or N m/rad) or slack_weight"},
        BadCase{"/fixtures/1/name", "point",
                "port.json: fixtures[1].name: duplicate fixture name 'point'"},
        BadCase{"/input/frame", "hand",
                "port.json: input.frame: unknown frame 'hand' (frames: tip, shaft)"},
        BadCase{"/input/max_translation", 0,
                "port.json: input.max_translation: expected a positive number, got 0"},
        BadCase{"/bounds/max_joint_step/0", -0.1,
                "port.json: bounds.max_joint_step[0]: expected a positive number, got -0.1"},
        BadCase{"/period", 0, "port.json: period: expected a number in (0, 10], got 0"},
        BadCase{"/scenario", Json::object(),
                "port.json: scenario: unknown key (known: name, description, robot, frames, "
                "fixtures, solver, input, bounds, period, regularization; sections of the "
                "libraries loaded: none)"},
        BadCase{"/solvr", Json::object(),
                "port.json: solvr: unknown key (known: name, description, robot, frames, "
                "fixtures, solver, input, bounds, period, regularization; sections of the "
                "libraries loaded: none)"}));

class JsonFile : public ::testing::Test {
 protected:
  fs::path dir_ = fs::temp_directory_path() / ("vfkit_assembly_test_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  std::string error_of_file(const fs::path& file) {
    try {
      load_assembly(file);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  }
};

TEST_F(JsonFile, BrokenFilesNameTheFileAndTheProblem) {
  const fs::path missing = dir_ / "missing.json";
  EXPECT_EQ(error_of_file(missing), missing.string() + ": no such file");
  EXPECT_EQ(error_of_file(dir_), dir_.string() + ": is a directory, expected a JSON file");
  const fs::path empty = write("empty.json", "  \n");
  EXPECT_EQ(error_of_file(empty), empty.string() + ": empty file, expected a JSON document");
  const fs::path truncated = write("truncated.json", "{\"robot\": {\"plugin\": \"x\"");
  EXPECT_EQ(error_of_file(truncated).rfind(truncated.string() + ": invalid JSON at line 1", 0), 0u)
      << error_of_file(truncated);
  const fs::path second_line = write("second.json", "{\n  \"a\": tru\n}");
  EXPECT_NE(error_of_file(second_line).find("line 2"), std::string::npos)
      << error_of_file(second_line);
  const fs::path binary = write("binary.json", "{\"name\": \"\xff\xfe\"}");
  EXPECT_NE(error_of_file(binary).find("invalid JSON"), std::string::npos);
  const fs::path deep = write("deep.json", std::string(200, '[') + std::string(200, ']'));
  EXPECT_EQ(error_of_file(deep), deep.string() + ": nested deeper than 64 levels");
  const fs::path array = write("array.json", "[1, 2]");
  EXPECT_EQ(error_of_file(array),
            array.string() + ": expected a JSON object (a fixture assembly), got array");
}

TEST_F(JsonFile, AKeyTwiceInOneObjectIsRefusedWithItsPath) {
  // nlohmann keeps the last of two equal keys: the second `preferred` would silently win.
  const fs::path twice = write("twice.json", R"({"fixtures": [{"name": "a"},
      {"name": "b", "constraint": {"preferred": 0.005, "limit": 0.01, "preferred": 5.0}}]})");
  EXPECT_EQ(error_of_file(twice), twice.string() +
                                      ": fixtures[1].constraint.preferred: this key appears "
                                      "twice in its object; a JSON reader keeps one of them "
                                      "silently, so remove the other");
  const fs::path top = write("top.json", R"({"period": 0.001, "robot": {}, "period": 0.002})");
  EXPECT_EQ(error_of_file(top).rfind(top.string() + ": period: this key appears twice", 0), 0u)
      << error_of_file(top);
  // Equal keys in different objects are fine (the document then fails for other reasons).
  const fs::path apart = write("apart.json", R"([{"a": 1}, {"a": 2}, [[{"a": 3}]]])");
  EXPECT_EQ(error_of_file(apart),
            apart.string() + ": expected a JSON object (a fixture assembly), got array");
}

TEST_F(JsonFile, AFifoIsRefusedInsteadOfBlocking) {
  const fs::path fifo = dir_ / "pipe.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(error_of_file(fifo), fifo.string() + ": is not a regular file, expected a JSON file");
}

TEST_F(JsonFile, RelativePathsResolveAgainstTheFilesFolder) {
  Json d = valid_document();
  const fs::path file = write("ok.json", d.dump());
  const Assembly a = load_assembly(file);
  EXPECT_EQ(a.base_dir, dir_);
  EXPECT_EQ(a.file, file);
}

}  // namespace
}  // namespace vfkit
