// Dataset configs (ocp/dataset/config.h): numbers as expressions of pi, defaults, grid axes and
// requirements, the shipped configs, and malformed configs refused with a message naming the
// file and the problem.
#include "ecotraj/ocp/dataset/config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tests/ocp/dataset/dataset_test_util.h"

namespace ecotraj::ocp {
namespace {

using namespace dataset_test;

TEST(DatasetConfig, BadInputIsRefusedWithAMessage) {
  const std::string good = PendulumConfigText(3);
  ASSERT_NO_THROW(ParseDatasetConfig(good, "good.json"));

  ExpectDatasetError([&] { ParseDatasetConfig(good.substr(0, good.size() / 2), "bad.json"); },
                     {"bad.json", "not valid JSON"});
  ExpectDatasetError(  // a number beyond a double's range
      [&] {
        ParseDatasetConfig(Replace(good, R"("version": 1)", R"("version": 1e999)"), "b.json");
      },
      {"b.json", "not valid JSON", "number overflow"});
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(Replace(good, "ecotraj-dataset-config", "ecotraj-actuators"),
                           "bad.json");
      },
      {"bad.json", "\"format\""});
  // Start with 1 axis, goal with 2.
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(
            Replace(
                good, R"("goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}])",
                R"("goal": [{"range": ["-pi/4", "pi/4"], "samples": 3}, {"range": [0, 1], "samples": 2}])"),
            "axes.json");
      },
      {"axes.json", "start has 1 axes", "goal has 2"});
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(
            Ur5eConfigText(R"({"range": [0.3, 0.5], "samples": 2})", "sideways-below-noflip"),
            "branch.json");
      },
      {"branch.json", "unknown IK branch", "sideways-below-noflip"});
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(Replace(good, R"("type": "abs_goal_greater")", R"("type": "bigger")"),
                           "requirement.json");
      },
      {"requirement.json", "bigger", "no known \"type\""});
  // Evaluation sets: a negative margin, an outside set without a margin.
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(Replace(good, R"("margin": "pi/4")", R"("margin": -1)"), "m.json");
      },
      {"m.json", "evaluation.outside", "margins must be >= 0"});
  ExpectDatasetError(
      [&] { ParseDatasetConfig(Replace(good, R"("margin": "pi/4", )", ""), "no-margin.json"); },
      {"no-margin.json", "an outside set needs margin > 0"});
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(Replace(good, R"("seed": 101)", R"("seed": 101, "size": 3)"), "k.json");
      },
      {"k.json", "unknown key 'size'"});
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(
            Replace(good, R"("start": [{"range": ["-pi/4")", R"("start": [{"range": ["-pi/x")"),
            "pi.json");
      },
      {"pi.json", "start[0].range[0]", "expression like"});
}

// Every numeric value outside its domain, and a duplicate key, is refused naming the key.
TEST(DatasetConfig, ValuesOutsideTheirDomainAreRefusedByName) {
  const std::string good = PendulumConfigText(3);
  const std::string error = R"("requirements": [)";
  const std::string tf = R"("tf_s": {"range": [1.0, 1.33], "samples": 2})";
  const std::string start = R"("start": [{"range": ["-pi/4", "pi/4"], "samples": 3}])";
  const std::string count = R"("inside": {"count": 20, "seed": 101})";
  const std::string index = R"({"type": "abs_goal_greater", "index": 0})";
  const struct {
    std::string from, to;
    std::vector<std::string> fragments;
  } cases[] = {
      {error,
       R"("max_terminal_position_error": -1, )" + error,
       {"max_terminal_position_error = -1", "must be > 0"}},
      {error,
       R"("max_terminal_position_error": 0, )" + error,
       {"max_terminal_position_error = 0", "must be > 0"}},
      {error,
       R"("max_terminal_position_error": "nan", )" + error,
       {"max_terminal_position_error", "must be a number"}},
      {tf,
       R"("tf_s": {"range": [2.0, 1.0], "samples": 2})",
       {"tf_s.range [2, 1] is inverted (lo > hi)"}},
      {start,
       R"("start": [{"range": ["pi/4", "-pi/4"], "samples": 3}])",
       {"start[0].range", "is inverted"}},
      {start,
       R"("start": [{"range": ["-pi/4", "pi/4"], "samples": 1e12}])",
       {"start[0].samples", "must be an integer"}},
      {start,
       R"("start": [{"range": ["-pi/4", "pi/4"], "samples": 5000000000}])",
       {"start[0].samples = 5000000000", "must be an integer in [1, 1000000]"}},
      {start,
       R"("start": [{"range": ["-pi/4", "pi/4"], "samples": 1000000}])",
       {"the grid has", "combinations, more than the 1000000 accepted"}},
      {R"("sample_rate_hz": 20)",
       R"("sample_rate_hz": 1e7)",
       {"sample_rate_hz = ", "more than 1000000 samples per trajectory"}},
      {count,
       R"("inside": {"count": -1, "seed": 101})",
       {"evaluation.inside.count = -1", "must be an integer in [0, 1000000]"}},
      {count,
       R"("inside": {"count": 20, "seed": -5})",
       {"evaluation.inside.seed = -5", "must be an integer in [0, 4294967295]"}},
      {count, R"("inside": {"count": 20, "seed": 1.5})", {"evaluation.inside.seed = 1.5"}},
      {index, R"({"type": "abs_goal_greater", "index": 1})", {".index = 1", "in [0, 0]"}},
      {index, R"({"type": "abs_goal_greater", "index": 0.5})", {".index = 0.5"}},
      {error,
       R"("oracle": {"degree": "five"}, )" + error,
       {"oracle.degree = \"five\"", "must be an integer"}},
      {error, R"("oracle": {"knot_grading": 2}, )" + error, {"knot_grading must be in [0, 1)"}},
      // Duplicate keys: the parser would keep one value silently.
      {error,
       R"("sample_rate_hz": 50, )" + error,
       {"key 'sample_rate_hz' appears twice in the top-level object"}},
      {count,
       R"("inside": {"count": 20, "seed": 101, "count": 3})",
       {"key 'count' appears twice in /evaluation/inside"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.to);
    std::vector<std::string> fragments = c.fragments;
    fragments.push_back("domain.json");
    ExpectDatasetError([&] { ParseDatasetConfig(Replace(good, c.from, c.to), "domain.json"); },
                       fragments);
  }
}

// Values of the wrong type or out of range are DatasetErrors naming the key, never a JSON
// library's exception or an out-of-range conversion (each was once one of those).
TEST(DatasetConfig, ValuesOfTheWrongTypeOrRangeAreRefusedNamingTheKey) {
  const std::string good = PendulumConfigText(3);
  const auto refused = [&](const std::string& from, const std::string& to,
                           const std::vector<std::string>& fragments) {
    SCOPED_TRACE(to);
    ExpectDatasetError([&] { ParseDatasetConfig(Replace(good, from, to), "t.json"); }, fragments);
  };
  refused(R"("ecotraj-dataset-config")", "1", {"t.json", "\"format\""});
  refused(R"("version": 1)", R"("version": "1")", {"t.json", "\"version\""});
  refused(R"("version": 1)", R"("version": 1e300)", {"t.json", "\"version\""});
  refused(R"("space": "joint")", R"("space": 0)", {"t.json", "\"space\" must be a string"});
  refused(R"("seed": 101)", R"("seed": "x")",
          {"evaluation.inside.seed = ", "must be an integer in [0, 4294967295]"});
  refused(R"("seed": 101)", R"("seed": -1)",
          {"evaluation.inside.seed = ", "must be an integer in [0, 4294967295]"});
  refused(R"("seed": 101)", R"("seed": 1e300)",
          {"evaluation.inside.seed = ", "must be an integer in [0, 4294967295]"});
  refused(R"("count": 20, "seed": 101)", R"("count": 4294967296, "seed": 101)",
          {"evaluation.inside.count = 4294967296", "must be an integer in [0, 1000000]"});
  refused(R"("samples": 3}])", R"("samples": 2.5}])", {"start[0].samples", "must be an integer"});
  refused(R"("samples": 3}])", R"("samples": 0}])",
          {"start[0].samples = 0 must be an integer in [1, 1000000]"});
  refused(R"("samples": 3}])", R"("samples": 4294967297}])",
          {"start[0].samples", "must be an integer"});
  refused(R"("type": "abs_goal_greater")", R"("type": 3)", {"no known \"type\""});
  refused(R"("index": 0})", R"("index": "0"})", {"requirement", ".index = ", "must be an integer"});
  refused(R"("index": 0})", R"("index": 1e300})",
          {"requirement", ".index = ", "must be an integer"});
  refused(R"("evaluation": {)", R"("oracle": [1], "evaluation": {)",
          {"t.json", "oracle must be an object"});
  refused(R"("evaluation": {)", R"("oracle": {"degree": "5"}, "evaluation": {)",
          {"oracle.degree = \"5\" must be an integer"});
  refused(R"("evaluation": {)", R"("oracle": {"knot_grading": true}, "evaluation": {)",
          {"oracle.knot_grading must be a number"});
  refused(R"("inside": {"count": 20, "seed": 101})", R"("inside": [20, 101])",
          {"evaluation.inside must be an object"});
  // Expressions of pi are whole and finite.
  for (const std::string bad : {"3x*pi", "pi/4abc", "nan*pi", "1e308*pi", "pi/1e-320"}) {
    refused(R"("start": [{"range": ["-pi/4")", R"("start": [{"range": [")" + bad + R"(")",
            {"start[0].range[0]", "expression like"});
  }
}

TEST(DatasetConfig, ReadsExpressionsOfPiAndDefaults) {
  const DatasetConfig c = ParseDatasetConfig(PendulumConfigText(), "pendulum-test.json");
  EXPECT_EQ(c.system, "pendulum");
  EXPECT_EQ(c.robot, "pendulum");
  EXPECT_EQ(c.source, "pendulum-test.json");
  EXPECT_EQ(c.text, PendulumConfigText());
  EXPECT_EQ(c.sample_rate_hz, 20.0);
  EXPECT_FALSE(c.cartesian);
  ASSERT_EQ(c.start.size(), 1u);
  ASSERT_EQ(c.goal.size(), 1u);
  EXPECT_EQ(c.start[0].lo, -kPi / 4);
  EXPECT_EQ(c.start[0].hi, kPi / 4);
  EXPECT_EQ(c.start[0].samples, 4);
  EXPECT_EQ(c.tf.lo, 1.0);
  EXPECT_EQ(c.tf.hi, 1.33);
  EXPECT_EQ(c.tf.samples, 2);
  ASSERT_EQ(c.requirements.size(), 2u);
  EXPECT_EQ(c.requirements[0].type, "abs_goal_greater");
  EXPECT_EQ(c.requirements[1].type, "min_abs_delta");
  EXPECT_EQ(c.requirements[1].value, kPi / 16);
  EXPECT_EQ(c.inside.count, 20);
  EXPECT_EQ(c.inside.seed, 101u);
  EXPECT_FALSE(c.inside.outside);
  EXPECT_TRUE(c.outside.outside);
  EXPECT_EQ(c.outside.margin, kPi / 4);
  EXPECT_EQ(c.outside.tf_margin, 0.25);
  // Defaults: the oracle's options and the verification threshold.
  EXPECT_EQ(c.oracle.degree, OracleOptions{}.degree);
  EXPECT_EQ(c.oracle.segments, OracleOptions{}.segments);
  EXPECT_EQ(c.max_terminal_position_error, 1e-4);

  const DatasetConfig u = ParseDatasetConfig(Ur5eConfigText(), "ur5e-test.json");
  EXPECT_TRUE(u.cartesian);
  EXPECT_EQ(u.ik_branch, "righty-below-noflip");
  EXPECT_EQ(u.ur_geometry, "ur5e");
  EXPECT_EQ(u.orientation_rpy, Eigen::Vector3d(kPi, 0, 0));
}

TEST(DatasetConfig, ShippedConfigsAreValid) {
  for (const std::string system : {"pendulum", "scara", "ur5e"}) {
    SCOPED_TRACE(system);
    const DatasetConfig c = ReadDatasetConfig(DatasetConfigDirectory() + "/" + system + ".json");
    EXPECT_EQ(c.system, system);
    EXPECT_GT(c.inside.count, 0);
    EXPECT_GT(c.outside.count, 0);
  }
}

TEST(DatasetConfig, ReferenceConfiguration) {
  const std::string ur5e = Ur5eConfigText();
  auto with = [&](const std::string& value) {
    return Replace(ur5e, R"("space": "cartesian",)",
                   R"("space": "cartesian", "reference_configuration": )" + value + ",");
  };
  EXPECT_EQ(ParseDatasetConfig(ur5e, "u.json").reference_configuration.size(), 0)
      << "absent: the coordinate map's default";
  const DatasetConfig c =
      ParseDatasetConfig(with(R"(["pi", "-pi/2", 0, 1.5, "pi/2", 0])"), "u.json");
  ASSERT_EQ(c.reference_configuration.size(), 6);
  EXPECT_EQ(c.reference_configuration(0), kPi);
  EXPECT_EQ(c.reference_configuration(1), -kPi / 2);
  EXPECT_EQ(c.reference_configuration(3), 1.5);
  ExpectDatasetError([&] { ParseDatasetConfig(with("3"), "r.json"); },
                     {"r.json", "reference_configuration must be a non-empty array"});
  ExpectDatasetError([&] { ParseDatasetConfig(with("[]"), "r.json"); },
                     {"r.json", "reference_configuration must be a non-empty array"});
  ExpectDatasetError([&] { ParseDatasetConfig(with(R"([0, "half"])"), "r.json"); },
                     {"r.json", "reference_configuration[1]", "expression like"});
  // A joint grid's coordinates are its joints: no reference to choose them by.
  ExpectDatasetError(
      [&] {
        ParseDatasetConfig(Replace(PendulumConfigText(), R"("system")",
                                   R"("reference_configuration": [0], "system")"),
                           "p.json");
      },
      {"p.json", "reference_configuration is for a cartesian grid"});
}

TEST(GridAxis, ValuesIncludeBothEnds) {
  EXPECT_EQ((GridAxis{0.5, 0.5, 1}.Values()), std::vector<double>{0.5});
  EXPECT_EQ((GridAxis{-1.0, 1.0, 3}.Values()), (std::vector<double>{-1.0, 0.0, 1.0}));
  const std::vector<double> v = GridAxis{-kPi / 4, kPi / 4, 4}.Values();
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v.front(), -kPi / 4);
  EXPECT_EQ(v.back(), kPi / 4);
}

TEST(Requirement, HoldsWithTheDocumentedComparisons) {
  const Eigen::VectorXd s = (Eigen::VectorXd(2) << 0.1, -0.2).finished();
  const Eigen::VectorXd g = (Eigen::VectorXd(2) << 0.1, 0.3).finished();
  EXPECT_FALSE((Requirement{"abs_goal_greater", 0}.Holds(s, g)));  // equal, not greater
  EXPECT_TRUE((Requirement{"abs_goal_greater", 1}.Holds(s, g)));
  EXPECT_FALSE((Requirement{"not_equal", 0}.Holds(s, g)));
  EXPECT_TRUE((Requirement{"not_equal", 1}.Holds(s, g)));
  EXPECT_TRUE((Requirement{"increase", 1, 0.4}.Holds(s, g)));
  EXPECT_FALSE((Requirement{"increase", 1, 0.5}.Holds(s, g)));  // 0.5 is not > 0.5
  EXPECT_TRUE((Requirement{"min_abs_delta", 1, 0.49}.Holds(s, g)));
  EXPECT_TRUE((Requirement{"min_l1_delta", 0, 0.49}.Holds(s, g)));
  EXPECT_FALSE((Requirement{"min_l1_delta", 0, 0.5}.Holds(s, g)));
  EXPECT_TRUE(AllHold({}, s, g));
  EXPECT_FALSE(AllHold({Requirement{"not_equal", 1}, Requirement{"not_equal", 0}}, s, g));
}

TEST(EvaluationSetConfig, IsValid) {
  std::string why;
  EXPECT_TRUE(EvaluationSetConfig{}.IsValid(&why)) << why;
  EvaluationSetConfig set;
  set.count = -1;
  EXPECT_FALSE(set.IsValid(&why));
  EXPECT_NE(why.find("count"), std::string::npos) << why;
  set.count = 5;
  set.tf_margin = -0.1;
  EXPECT_FALSE(set.IsValid(&why));
  EXPECT_NE(why.find("margins"), std::string::npos) << why;
  set.tf_margin = 0.1;
  set.outside = true;
  EXPECT_FALSE(set.IsValid(&why));
  EXPECT_NE(why.find("outside set needs margin"), std::string::npos) << why;
  set.margin = 0.2;
  EXPECT_TRUE(set.IsValid(nullptr));
}

}  // namespace
}  // namespace ecotraj::ocp
