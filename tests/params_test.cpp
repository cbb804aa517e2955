#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include <vfkit/sdk/params.h>

namespace vfkit {
namespace {

struct Joint {
  std::string type = "revolute";
  double length = 0.1;
  static void describe(ParamSchema<Joint>& s) {
    s.choice("type", &Joint::type, {"revolute", "prismatic"}, {.description = "joint type"});
    s.add("length", &Joint::length,
          {.unit = "m", .description = "link length", .min = 0.0, .min_exclusive = true});
  }
};

struct Example {
  double radius = 0.002;
  int hyperplanes = 8;
  bool enabled = true;
  Vector3 direction = Vector3::UnitZ();
  std::vector<double> gains;
  std::vector<Joint> joints;
  std::string file;
  static void describe(ParamSchema<Example>& s) {
    s.add("radius", &Example::radius,
          {.unit = "m", .description = "region radius", .min = 0.0, .min_exclusive = true});
    s.add("hyperplanes", &Example::hyperplanes, {.description = "faces", .min = 3, .max = 64});
    s.add("enabled", &Example::enabled, {.description = "on"});
    s.add("direction", &Example::direction, {.unit = "1", .description = "axis", .nonzero = true});
    s.add("gains", &Example::gains, {.description = "gains", .max_items = 3});
    s.list("joints", &Example::joints, {.description = "joints"});
    s.file("file", &Example::file, {.description = "a file"});
  }
};

std::string message_of(const Json& j) {
  try {
    ParamSchema<Example>().read(j, ParamContext{"/base"});
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ParamSchema, AbsentKeysKeepTheStructDefaults) {
  const Example e = ParamSchema<Example>().read(Json::object());
  EXPECT_EQ(e.radius, 0.002);
  EXPECT_EQ(e.hyperplanes, 8);
  EXPECT_TRUE(e.enabled);
  EXPECT_EQ(e.direction, Vector3::UnitZ());
}

TEST(ParamSchema, ReadsEveryType) {
  const Example e = ParamSchema<Example>().read(
      Json::parse(R"({"radius": 0.5, "hyperplanes": 16, "enabled": false, "direction": [1, 0, 0],
                      "gains": [1, 2], "joints": [{"type": "prismatic", "length": 0.3}],
                      "file": "robot.urdf"})"),
      ParamContext{"/base/dir"});
  EXPECT_EQ(e.radius, 0.5);
  EXPECT_EQ(e.hyperplanes, 16);
  EXPECT_FALSE(e.enabled);
  EXPECT_EQ(e.direction, Vector3::UnitX());
  EXPECT_EQ(e.gains, (std::vector<double>{1, 2}));
  ASSERT_EQ(e.joints.size(), 1u);
  EXPECT_EQ(e.joints[0].type, "prismatic");
  EXPECT_EQ(e.joints[0].length, 0.3);
  EXPECT_EQ(e.file, "/base/dir/robot.urdf");
}

TEST(ParamSchema, MessagesNameThePathTheRuleAndTheValue) {
  EXPECT_EQ(message_of({{"radius", -1}}), "radius: expected a positive number, got -1");
  EXPECT_EQ(message_of({{"radius", "big"}}), "radius: expected a positive number, got \"big\"");
  EXPECT_EQ(message_of({{"hyperplanes", 2}}), "hyperplanes: expected an integer in [3, 64], got 2");
  EXPECT_EQ(message_of({{"hyperplanes", 3.5}}),
            "hyperplanes: expected an integer in [3, 64], got 3.5");
  EXPECT_EQ(message_of({{"enabled", 1}}), "enabled: expected true or false, got 1");
  EXPECT_EQ(message_of({{"direction", {0, 0, 0}}}),
            "direction: expected a non-zero vector, got [0,0,0]");
  // Its norm overflows: normalised, it would be the zero vector and switch a fixture off.
  EXPECT_EQ(message_of({{"direction", {1e200, 1e200, 0}}}),
            "direction: expected a direction whose length is finite (components below 1e150), "
            "got [1e+200,1e+200,0]");
  EXPECT_EQ(message_of({{"direction", {0, 0}}}),
            "direction: expected an array of 3 numbers, got [0,0]");
  EXPECT_EQ(message_of({{"gains", {1, 2, 3, 4}}}), "gains: expected at most 3 elements, got 4");
  EXPECT_EQ(message_of({{"joints", {{{"type", "ball"}}}}}),
            "joints[0].type: expected one of: revolute, prismatic; got \"ball\"");
  EXPECT_EQ(message_of({{"joints", {{{"length", 0}}}}}),
            "joints[0].length: expected a positive number, got 0");
  EXPECT_EQ(message_of({{"radus", 1}}),
            "radus: unknown key (known: radius, hyperplanes, enabled, direction, gains, joints, "
            "file)");
  EXPECT_EQ(message_of({{"", 1}}).rfind("\"\": unknown key (known: radius, ", 0), 0u);
  EXPECT_EQ(message_of(Json::array()), "expected an object of parameters, got []");
}

TEST(ParamSchema, LongValuesAreShortenedInMessages) {
  const std::string huge(10000, 'x');
  const std::string message = message_of({{"radius", huge}});
  EXPECT_LT(message.size(), 120u);
  EXPECT_NE(message.find("..."), std::string::npos);
}

TEST(ParamSchema, InfosCarryDefaultsUnitsAndRanges) {
  const std::vector<ParamInfo> infos = ParamSchema<Example>().infos();
  ASSERT_EQ(infos.size(), 7u);
  EXPECT_EQ(infos[0].name, "radius");
  EXPECT_EQ(infos[0].unit, "m");
  EXPECT_EQ(infos[0].default_value, Json(0.002));
  EXPECT_EQ(infos[0].range_text(), "(0, inf)");
  EXPECT_EQ(infos[1].range_text(), "[3, 64]");
  EXPECT_EQ(infos[3].default_value, Json::parse("[0.0, 0.0, 1.0]"));
  ASSERT_EQ(infos[5].fields.size(), 2u);
  EXPECT_EQ(infos[5].fields[0].range_text(), "one of: revolute, prismatic");
}

enum class Fit { inner, outer, unnamed };
const char* to_string(Fit f) {
  return f == Fit::inner ? "inner" : f == Fit::outer ? "outer" : "unnamed";
}

struct Typed {
  Fit fit = Fit::outer;
  std::optional<double> limit;
  std::optional<Joint> joint;
  Joint base;
  static void describe(ParamSchema<Typed>& s) {
    s.choice("fit", &Typed::fit, {{"inner", Fit::inner}, {"outer", Fit::outer}},
             {.description = "fit"});
    s.add("limit", &Typed::limit, {.unit = "m", .description = "limit", .min = 0.0});
    s.object("joint", &Typed::joint, {.description = "an optional joint"});
    s.object("base", &Typed::base, {.description = "a joint"});
  }
};

TEST(ParamSchema, ReadsEnumerationsAndOptionalEntries) {
  const ParamSchema<Typed> schema;
  const Typed absent = schema.read(Json::object());
  EXPECT_EQ(absent.fit, Fit::outer);
  EXPECT_FALSE(absent.limit);
  EXPECT_FALSE(absent.joint);
  const Typed given =
      schema.read(Json::parse(R"({"fit": "inner", "limit": 0.5, "joint": {"type": "prismatic"}})"));
  EXPECT_EQ(given.fit, Fit::inner);
  EXPECT_EQ(given.limit, 0.5);
  ASSERT_TRUE(given.joint);
  EXPECT_EQ(given.joint->type, "prismatic");
  EXPECT_EQ(schema.infos()[0].default_value, Json("outer")) << "the default's word, listed";
  EXPECT_TRUE(schema.infos()[1].default_value.is_null()) << "an optional has no default";
  try {
    schema.read(Json::parse(R"({"fit": "middle"})"));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "fit: expected one of: inner, outer; got \"middle\"");
  }
}

// check() holds a struct built in code to the rules a file is read by, with the same paths.
TEST(ParamSchema, ChecksAStructBuiltInCodeByTheRulesOfTheFile) {
  auto error_of = [](auto edit) {
    Typed t;
    edit(t);
    try {
      ParamSchema<Typed>().check(t);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of([](Typed&) {}), "no error");
  EXPECT_EQ(error_of([](Typed& t) { t.fit = Fit::unnamed; }),
            "fit: expected one of: inner, outer; got unnamed")
      << "a value without a word is refused (shown by its to_string)";
  EXPECT_EQ(error_of([](Typed& t) { t.limit = -1.0; }),
            "limit: expected a non-negative number, got -1.0");
  EXPECT_EQ(error_of([](Typed& t) { t.limit = std::nan(""); }),
            "limit: expected a non-negative number, got nan");
  EXPECT_EQ(error_of([](Typed& t) { t.joint = Joint{.type = "hinge"}; }),
            "joint.type: expected one of: revolute, prismatic; got \"hinge\"");
  EXPECT_EQ(error_of([](Typed& t) { t.base.length = 0.0; }),
            "base.length: expected a positive number, got 0.0");
  Example e;
  e.joints.resize(2);
  e.joints[1].length = -1.0;
  try {
    ParamSchema<Example>().check(e);
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "joints[1].length: expected a positive number, got -1.0");
  }
  e.joints[1].length = 1.0;
  e.gains = {1, 2, 3, 4};
  EXPECT_THROW(ParamSchema<Example>().check(e), InputError) << "at most 3 gains";
}

TEST(InputError, ComposesFileAndNestedPaths) {
  const InputError inner("epsilon", "expected a positive number, got -1");
  const InputError outer = inner.within("params").within("fixtures[1]").in_file("retina.json");
  EXPECT_STREQ(outer.what(),
               "retina.json: fixtures[1].params.epsilon: expected a positive number, got -1");
  EXPECT_EQ(outer.path(), "fixtures[1].params.epsilon");
  EXPECT_EQ(join_path("fixtures", "[2].radius"), "fixtures[2].radius");
}

}  // namespace
}  // namespace vfkit
