// Hostile fixture files (docs/safety.md): starting from a valid assembly, every key removed, every
// value replaced by a wrong type, an out-of-range number, an empty array, a huge array
// (100000 items) and deep nesting; the whole file truncated at many offsets, empty, with a
// non-UTF-8 byte, a directory. Each input either builds a controller (a removed optional key)
// or throws InputError naming the file and a JSON path: never another exception, a crash or a
// hang. A sample goes through the real `vfkit validate` (message on stderr, exit 2).

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <vfkit/controller.h>

namespace vfkit {
namespace {

namespace fs = std::filesystem;

Json valid_assembly() {
  return Json::parse(R"({
    "robot": {"plugin": "planar_nlink", "params": {"links": [0.4, 0.3, 0.2],
              "joint_limits": [2.5]}, "q0": [0.3, 0.5, 0.4]},
    "frames": [{"name": "tip", "link": "tip"}],
    "fixtures": [
      {"name": "point", "primitive": "stay_on_point", "frame": "tip", "weight": 0.5,
       "params": {"point": [0.6636, 0.5198, 0.0], "return_gain": 0.1},
       "constraint": {"form": "linear", "hyperplanes": 16, "preferred": 0.001, "limit": 0.002,
                      "slack_weight": 10.0}},
      {"name": "floor", "primitive": "stay_above_plane", "frame": "tip",
       "params": {"point": [0.0, -1.0, 0.0], "normal": [0.0, 1.0, 0.0]},
       "constraint": {"form": "linear", "preferred": 0.0}},
      {"name": "hand", "primitive": "follow_input", "frame": "tip", "params": {"rotation": false}}
    ],
    "solver": {"plugin": "qp", "params": {"max_iterations": 100}},
    "period": 0.001,
    "input": {"force_gain": 1.0, "max_translation": 0.01},
    "bounds": {"max_joint_step": [0.05], "joint_limits": true}
  })");
}

// Outcome of one input: "" if it built, the message if it was refused; fails the test on any
// exception other than InputError, or an InputError without file and path.
std::string try_build(const Json& document, const PluginRegistry& registry, bool expect_path) {
  try {
    Controller c(parse_assembly(document, ".", "hostile.json"), registry);
    VectorX dq(c.dof());
    c.step(c.initial_configuration(), Vector6::Zero(), dq);  // a built controller also runs
    EXPECT_TRUE(dq.allFinite());
    return "";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "hostile.json") << e.what();
    if (expect_path) {
      EXPECT_FALSE(e.path().empty()) << e.what();
    }
    EXPECT_EQ(std::string(e.what()).rfind("hostile.json: ", 0), 0u) << e.what();
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what() << "\n" << document.dump().substr(0, 300);
    return e.what();
  }
}

// Every JSON pointer of the document (objects and arrays, recursively), root excluded.
void pointers(const Json& j, const Json::json_pointer& at, std::vector<Json::json_pointer>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      out.push_back(at / it.key());
      pointers(it.value(), at / it.key(), out);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) {
      out.push_back(at / i);
      pointers(j[i], at / i, out);
    }
  }
}

Json deep(int depth) {
  Json j = Json::array();
  for (int i = 0; i < depth; ++i) j = Json::array({j});
  return j;
}

TEST(HostileFiles, EveryKeyAndValueMutatedGivesAPathQualifiedErrorOrAWorkingController) {
  PluginRegistry registry;
  const Json valid = valid_assembly();
  ASSERT_EQ(try_build(valid, registry, true), "");
  std::vector<Json::json_pointer> all;
  pointers(valid, Json::json_pointer(), all);
  const std::vector<Json> replacements = {
      Json("text"),
      Json(true),
      Json(nullptr),
      Json::object(),
      Json::array(),  // wrong types
      Json(-1e300),
      Json(1e300),
      Json(-1),
      Json(0),
      Json(1.5e9),                              // out of range
      Json(std::vector<double>(100000, 0.25)),  // huge array
      deep(2000),                               // deep nesting
      Json({{"unexpected", 1}}),
  };
  int inputs = 0, refused = 0;
  for (const Json::json_pointer& p : all) {
    SCOPED_TRACE(p.to_string());
    // Removed.
    Json removed = valid;
    const Json::json_pointer parent = p.parent_pointer();
    if (removed.at(parent).is_object()) {
      removed.at(parent).erase(p.back());
    } else {
      removed.at(parent).erase(std::stoul(p.back()));
    }
    refused += !try_build(removed, registry, true).empty();
    ++inputs;
    for (const Json& r : replacements) {
      Json changed = valid;
      changed.at(p) = r;
      refused += !try_build(changed, registry, true).empty();
      ++inputs;
    }
  }
  // An unknown key at every object level is refused (typos must not pass silently).
  for (const Json::json_pointer& p : all) {
    if (!valid.at(p).is_object() || p.to_string().find("/params") != std::string::npos) continue;
    Json changed = valid;
    changed.at(p)["colour"] = "red";
    const std::string message = try_build(changed, registry, true);
    EXPECT_NE(message, "") << p.to_string();
    ++inputs;
  }
  std::printf("[hostile] %zu paths, %d mutated documents, %d refused with a path\n", all.size(),
              inputs, refused);
  EXPECT_GT(refused, inputs / 2);
}

fs::path write_file(const std::string& name, const std::string& bytes) {
  const fs::path file = fs::temp_directory_path() / (std::to_string(::getpid()) + "_" + name);
  std::ofstream(file, std::ios::binary) << bytes;
  return file;
}

std::string load_error(const fs::path& file) {
  try {
    load_assembly(file);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string()) << e.what();
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError: " << e.what();
    return e.what();
  }
  return "";
}

TEST(HostileFiles, TruncatedEmptyNonUtf8AndDirectoryFilesNameTheFile) {
  const std::string text = valid_assembly().dump(2);
  int tried = 0;
  for (std::size_t cut = 0; cut < text.size(); cut += 13) {
    const fs::path file = write_file("truncated.json", text.substr(0, cut));
    EXPECT_NE(load_error(file), "") << cut;
    fs::remove(file);
    ++tried;
  }
  const fs::path empty = write_file("empty.json", "");
  EXPECT_EQ(load_error(empty).rfind(empty.string() + ": ", 0), 0u);
  fs::remove(empty);

  std::string bad = text;
  bad.replace(bad.find("planar_nlink"), 1, "\xff");
  const fs::path non_utf8 = write_file("non_utf8.json", bad);
  EXPECT_NE(load_error(non_utf8), "");
  fs::remove(non_utf8);

  const fs::path dir = fs::temp_directory_path() / (std::to_string(::getpid()) + "_dir.json");
  fs::create_directory(dir);
  EXPECT_EQ(load_error(dir).rfind(dir.string() + ": ", 0), 0u);
  fs::remove(dir);

  const fs::path nested =
      write_file("nested.json", std::string(100000, '[') + std::string(100000, ']'));
  EXPECT_NE(load_error(nested), "");
  fs::remove(nested);

  // A number beyond the range of a double is no syntax error to nlohmann (it throws
  // out_of_range): it must still come out as an InputError, not as nlohmann's exception.
  std::string overflow = text;
  overflow.replace(overflow.find("0.001"), 5, "1e400");
  const fs::path huge = write_file("overflow.json", overflow);
  EXPECT_EQ(load_error(huge), huge.string() + ": invalid JSON: number overflow parsing '1e400'");
  fs::remove(huge);
  std::printf("[hostile] %d truncated files\n", tried);
}

struct CliRun {
  int exit_code;
  std::string err;
};

CliRun validate(const fs::path& file) {
  const fs::path err =
      fs::temp_directory_path() / ("vfkit_hostile_err_" + std::to_string(::getpid()));
  const std::string command = std::string(VFKIT_EXECUTABLE) + " validate " + file.string() +
                              " >/dev/null 2>" + err.string();
  const int status = std::system(command.c_str());
  CliRun run{WIFEXITED(status) ? WEXITSTATUS(status) : -1, ""};
  std::ifstream in(err);
  run.err.assign(std::istreambuf_iterator<char>(in), {});
  fs::remove(err);
  return run;
}

TEST(HostileFiles, ASampleThroughTheRealValidateCommandExitsTwoWithThePath) {
  const std::vector<std::pair<std::string, std::function<void(Json&)>>> cases = {
      {"fixtures/1/constraint", [](Json& j) { j["fixtures"][1].erase("constraint"); }},
      {"fixtures[0].params.point", [](Json& j) { j["fixtures"][0]["params"]["point"] = "x"; }},
      {"robot.params.links", [](Json& j) { j["robot"]["params"]["links"] = Json::array(); }},
      {"period", [](Json& j) { j["period"] = -1.0; }},
      {"bounds.max_joint_step",
       [](Json& j) { j["bounds"]["max_joint_step"] = std::vector<double>(100000, 0.1); }},
  };
  for (const auto& [path, mutate] : cases) {
    Json doc = valid_assembly();
    mutate(doc);
    const fs::path file = write_file("cli.json", doc.dump());
    const CliRun r = validate(file);
    fs::remove(file);
    if (path == "fixtures/1/constraint") {
      EXPECT_EQ(r.exit_code, 0) << r.err;  // removing a constraint is valid (objective only)
      continue;
    }
    EXPECT_EQ(r.exit_code, 2) << path << ": " << r.err;
    EXPECT_EQ(r.err.rfind(file.string() + ": " + path, 0), 0u) << r.err;
  }
  const fs::path empty = write_file("cli_empty.json", "");
  const CliRun r = validate(empty);
  fs::remove(empty);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind(empty.string() + ": ", 0), 0u) << r.err;
}

}  // namespace
}  // namespace vfkit
