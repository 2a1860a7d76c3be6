// dozer::config: values, defaults, and the exact wording and location of every error kind.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>

#include "test_config.hpp"

namespace cfgtest {
namespace {

// ---- values and defaults ----

TEST(ConfigRead, EmptyDocumentKeepsEveryDefault) {
  EXPECT_EQ(cfg::load_string<Root>("", "t.yaml"), Root{});
  EXPECT_EQ(cfg::load_string<Root>("# only a comment\n", "t.yaml"), Root{});
}

TEST(ConfigRead, AbsentKeysKeepDefaults) {
  const Root r = cfg::load_string<Root>("control:\n  queue: 16\n", "t.yaml");
  Root expected;
  expected.control.queue = 16;
  EXPECT_EQ(r, expected);
}

TEST(ConfigRead, EmptySectionIsAnEmptyMap) {
  EXPECT_EQ(cfg::load_string<Root>("control:\ndds:\n", "t.yaml"), Root{});
}

TEST(ConfigRead, EveryMemberType) {
  const Root r = cfg::load_string<Root>(R"(
control:
  traction: {c_Ld: 0.6, eps_plus: 0.05, eps_minus: 0.25}
  mode: auto
  period_s: 1e-2
  queue: 0x10
  priority: 255
  feedforward: false
  gain: -2.25
  stamp_ns: 1700000000123456789
  gains: [0, 0.5, 3]
  p_VE_V: [2.5, 0, -0.75]
  p_VS_V: [1.2, -0.1, 2.1]
  limit: 4.5
  segments:
    - name: a
    - {name: b, length_m: 2.5}
  level: debug
  weights: {left: 0.25, right: 0.75}
dds:
  domain: 7
  profile: other
)",
                                        "t.yaml");
  EXPECT_DOUBLE_EQ(r.control.traction.c_Ld, 0.6);
  EXPECT_DOUBLE_EQ(r.control.traction.eps_plus, 0.05);
  EXPECT_DOUBLE_EQ(r.control.traction.eps_minus, 0.25);
  EXPECT_EQ(r.control.mode, Mode::kAuto);
  EXPECT_DOUBLE_EQ(r.control.period_s, 0.01);
  EXPECT_EQ(r.control.queue, 16);
  EXPECT_EQ(r.control.priority, 255);
  EXPECT_FALSE(r.control.feedforward);
  EXPECT_FLOAT_EQ(r.control.gain, -2.25F);
  EXPECT_EQ(r.control.stamp_ns, 1700000000123456789LL);
  EXPECT_EQ(r.control.gains, (std::vector<double>{0.0, 0.5, 3.0}));
  EXPECT_EQ(r.control.p_VE_V, (std::array<double, 3>{2.5, 0.0, -0.75}));
  EXPECT_EQ(r.control.p_VS_V, Eigen::Vector3d(1.2, -0.1, 2.1));
  ASSERT_TRUE(r.control.limit.has_value());
  EXPECT_DOUBLE_EQ(*r.control.limit, 4.5);
  EXPECT_EQ(r.control.segments, (std::vector<Segment>{{"a", 1.0}, {"b", 2.5}}));
  EXPECT_EQ(r.control.level, "debug");
  EXPECT_EQ(r.control.weights, (std::map<std::string, double>{{"left", 0.25}, {"right", 0.75}}));
  EXPECT_EQ(r.dds, (Dds{7, "other"}));
}

TEST(ConfigRead, NumberSpellings) {
  struct Case {
    const char* text;
    double value;
  };
  for (const Case& c : {Case{"5", 5.0}, Case{"-5.", -5.0}, Case{".5", 0.5}, Case{"+2.5e-3", 0.0025},
                        Case{"1E3", 1000.0}, Case{".inf", std::numeric_limits<double>::infinity()},
                        Case{"-.Inf", -std::numeric_limits<double>::infinity()}}) {
    const Root r = cfg::load_string<Root>(std::string("control: {limit: ") + c.text + "}", "t");
    ASSERT_TRUE(r.control.limit.has_value()) << c.text;
    EXPECT_EQ(*r.control.limit, c.value) << c.text;
  }
}

TEST(ConfigRead, BoolSpellingsOfTheCoreSchema) {
  for (const char* t : {"true", "True", "TRUE"}) {
    Root r;
    r.control.feedforward = false;
    EXPECT_TRUE(cfg::load_string<Root>(std::string("control: {feedforward: ") + t + "}", "t")
                    .control.feedforward)
        << t;
  }
  EXPECT_FALSE(cfg::load_string<Root>("control: {feedforward: FALSE}", "t").control.feedforward);
}

TEST(ConfigRead, OptionalNullMeansUnset) {
  EXPECT_FALSE(cfg::load_string<Root>("control: {limit: ~}", "t").control.limit.has_value());
  EXPECT_FALSE(cfg::load_string<Root>("control:\n  limit:\n", "t").control.limit.has_value());
}

TEST(ConfigRead, OptionalWithACheckAndBoolSequence) {
  const Root r = cfg::load_string<Root>("control: {retries: 5, flags: [true, false, true]}", "t");
  EXPECT_EQ(r.control.retries, std::optional<int>(5));
  EXPECT_EQ(r.control.flags, (std::vector<bool>{true, false, true}));
  EXPECT_EQ(error_of("control:\n  retries: 6\n"),
            "t.yaml:2:12: control.retries = 6: out of range [0, 5]");
  EXPECT_EQ(error_of("control:\n  flags: [true, no]\n"),
            "t.yaml:2:17: control.flags[1] = no: expected true or false");
}

TEST(ConfigRead, IntegerLimitsAreExact) {
  EXPECT_EQ(
      cfg::load_string<Root>("control: {stamp_ns: -9223372036854775808}", "t").control.stamp_ns,
      std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(
      cfg::load_string<Root>("control: {stamp_ns: 9223372036854775807}", "t").control.stamp_ns,
      std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(cfg::load_string<Root>("control: {priority: 0}", "t").control.priority, 0);
}

TEST(ConfigRead, ErrorCarriesItsParts) {
  try {
    (void)cfg::load_string<Root>("dds:\n  domain: 300\n", "config/mapping.yaml");
    FAIL() << "no error";
  } catch (const cfg::Error& e) {
    EXPECT_EQ(e.file(), "config/mapping.yaml");
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.column(), 11);
    EXPECT_EQ(e.path(), "dds.domain");
    EXPECT_EQ(e.message(), "dds.domain = 300: out of range [0, 232]");
    EXPECT_STREQ(e.what(), "config/mapping.yaml:2:11: dds.domain = 300: out of range [0, 232]");
  }
}

// ---- range and predicate checks ----

TEST(ConfigErrors, OutOfRangeNamesFileLineColumnPathValueAndRange) {
  EXPECT_EQ(error_of("control:\n  traction:\n    c_Ld: 1.4\n"),
            "t.yaml:3:11: control.traction.c_Ld = 1.4: out of range [0, 0.7]");
  EXPECT_EQ(error_of("control:\n  traction:\n    c_Ld: -0.01\n"),
            "t.yaml:3:11: control.traction.c_Ld = -0.01: out of range [0, 0.7]");
  EXPECT_EQ(error_of("control: {queue: 65}"),
            "t.yaml:1:18: control.queue = 65: out of range [1, 64]");
}

TEST(ConfigErrors, RangeBoundsAreInclusive) {
  EXPECT_DOUBLE_EQ(
      cfg::load_string<Root>("control: {traction: {c_Ld: 0.7}}", "t").control.traction.c_Ld, 0.7);
  EXPECT_DOUBLE_EQ(
      cfg::load_string<Root>("control: {traction: {c_Ld: 0}}", "t").control.traction.c_Ld, 0.0);
}

TEST(ConfigErrors, PredicateMessage) {
  EXPECT_EQ(error_of("control:\n  period_s: 0\n"),
            "t.yaml:2:13: control.period_s = 0: must be > 0");
  EXPECT_EQ(error_of("dds:\n  profile: \"\"\n"),
            "t.yaml:2:12: dds.profile = \"\": must not be empty");
}

TEST(ConfigErrors, OneOfListsTheChoices) {
  EXPECT_EQ(error_of("control:\n  level: verbose\n"),
            "t.yaml:2:10: control.level = verbose: expected one of [trace, debug, info, warn, "
            "error]");
}

TEST(ConfigErrors, EachNamesTheElement) {
  EXPECT_EQ(error_of("control:\n  gains: [1, -2, 3]\n"),
            "t.yaml:2:14: control.gains[1] = -2: must be >= 0");
  EXPECT_EQ(error_of("control:\n  p_VS_V:\n    - 0\n    - 11\n    - 0\n"),
            "t.yaml:4:7: control.p_VS_V[1] = 11: out of range [-10, 10]");
}

TEST(ConfigErrors, CrossMemberCheckPointsAtTheKey) {
  EXPECT_EQ(error_of("control:\n  traction:\n    eps_plus: 0.3\n"),
            "t.yaml:3:15: control.traction.eps_plus = 0.3: must be < eps_minus");
}

TEST(ConfigErrors, CrossMemberCheckOnADefaultPointsAtTheMap) {
  // eps_minus lowered below the default eps_plus = 0.1, which is not in the file.
  EXPECT_EQ(error_of("control:\n  traction:\n    eps_minus: 0.05\n"),
            "t.yaml:3:5: control.traction.eps_plus: must be < eps_minus");
}

// ---- types ----

TEST(ConfigErrors, StringWhereANumberIsExpected) {
  EXPECT_EQ(error_of("dds:\n  domain: abc\n"),
            "t.yaml:2:11: dds.domain = abc: expected an integer");
  EXPECT_EQ(error_of("dds:\n  domain: \"42\"\n"),
            "t.yaml:2:11: dds.domain = \"42\": expected an integer, got a string");
  EXPECT_EQ(error_of("control:\n  period_s: fast\n"),
            "t.yaml:2:13: control.period_s = fast: expected a number");
  EXPECT_EQ(error_of("control:\n  period_s: 1_000\n"),
            "t.yaml:2:13: control.period_s = 1_000: expected a number");
}

TEST(ConfigErrors, FloatForAnInteger) {
  EXPECT_EQ(error_of("dds:\n  domain: 4.5\n"),
            "t.yaml:2:11: dds.domain = 4.5: expected an integer");
  EXPECT_EQ(error_of("dds:\n  domain: 1e2\n"),
            "t.yaml:2:11: dds.domain = 1e2: expected an integer");
}

TEST(ConfigErrors, IntegerOutsideItsType) {
  EXPECT_EQ(error_of("control:\n  priority: 256\n"),
            "t.yaml:2:13: control.priority = 256: expected an integer in [0, 255]");
  EXPECT_EQ(error_of("control:\n  priority: -1\n"),
            "t.yaml:2:13: control.priority = -1: expected a non-negative integer");
  EXPECT_EQ(error_of("control:\n  queue: 2147483648\n"),
            "t.yaml:2:10: control.queue = 2147483648: expected an integer in [-2147483648, "
            "2147483647]");
  EXPECT_EQ(error_of("control:\n  stamp_ns: 99999999999999999999\n"),
            "t.yaml:2:13: control.stamp_ns = 99999999999999999999: expected an integer in "
            "[-9223372036854775808, 9223372036854775807]");
}

TEST(ConfigErrors, FloatOutsideSinglePrecision) {
  EXPECT_EQ(error_of("control:\n  gain: 1e39\n"),
            "t.yaml:2:9: control.gain = 1e39: out of range for a single-precision float");
  EXPECT_EQ(error_of("control:\n  period_s: 1e999\n"),
            "t.yaml:2:13: control.period_s = 1e999: out of range for a double");
}

TEST(ConfigErrors, NaNIsRejected) {
  EXPECT_EQ(error_of("control:\n  period_s: .nan\n"),
            "t.yaml:2:13: control.period_s = .nan: expected a number, not NaN");
}

TEST(ConfigErrors, ContainerWhereAScalarIsExpected) {
  EXPECT_EQ(error_of("dds:\n  domain: {a: 1}\n"),
            "t.yaml:2:11: dds.domain = {...}: expected an integer, got a map");
  EXPECT_EQ(error_of("dds:\n  profile: [a]\n"),
            "t.yaml:2:12: dds.profile = [...]: expected a string, got a sequence");
}

TEST(ConfigErrors, NullWhereAScalarIsExpectedPointsAtTheKey) {
  EXPECT_EQ(error_of("dds:\n  domain:\n  profile: x\n"),
            "t.yaml:2:3: dds.domain = null: expected an integer, got null");
}

TEST(ConfigErrors, BoolSpelledOddly) {
  for (const char* t : {"yes", "on", "1", "y", "\"true\""}) {
    EXPECT_EQ(error_of(std::string("control:\n  feedforward: ") + t + "\n"),
              std::string("t.yaml:2:16: control.feedforward = ") + t + ": expected true or false");
  }
}

TEST(ConfigErrors, EnumNameNotInTheTable) {
  EXPECT_EQ(error_of("control:\n  mode: Auto\n"),
            "t.yaml:2:9: control.mode = Auto: expected one of [off, standby, auto]");
}

TEST(ConfigErrors, ScalarWhereAMapIsExpected) {
  EXPECT_EQ(error_of("control:\n  traction: 0.5\n"),
            "t.yaml:2:13: control.traction = 0.5: expected a map, got a scalar");
  EXPECT_EQ(error_of("- 1\n- 2\n"), "t.yaml:1:1: top level: expected a map, got a sequence");
}

TEST(ConfigErrors, SequenceShape) {
  EXPECT_EQ(error_of("control:\n  p_VE_V: [1, 2]\n"),
            "t.yaml:2:11: control.p_VE_V = [...]: expected a sequence of 3 elements, got 2");
  EXPECT_EQ(error_of("control:\n  p_VS_V: [1, 2, 3, 4]\n"),
            "t.yaml:2:11: control.p_VS_V = [...]: expected a sequence of 3 elements, got 4");
  EXPECT_EQ(error_of("control:\n  gains: 3\n"),
            "t.yaml:2:10: control.gains = 3: expected a sequence, got a scalar");
  EXPECT_EQ(error_of("control:\n  p_VE_V: [1, x, 3]\n"),
            "t.yaml:2:15: control.p_VE_V[1] = x: expected a number");
}

TEST(ConfigErrors, LongAndMultiLineValuesStayOnOneLine) {
  const std::string e = error_of("dds:\n  domain: |\n    12\n    34\n");
  EXPECT_EQ(e, "t.yaml:2:11: dds.domain = \"12\\n34\\n\": expected an integer, got a string");
  const std::string long_value(100, 'x');
  EXPECT_EQ(error_of("dds:\n  domain: " + long_value + "\n"),
            "t.yaml:2:11: dds.domain = " + std::string(57, 'x') + "...: expected an integer");
}

// ---- keys ----

TEST(ConfigErrors, UnknownTopLevelKey) {
  EXPECT_EQ(error_of("dds: {domain: 1}\nmaping: {}\n"),
            "t.yaml:2:1: maping: unknown key; known keys: control, dds");
}

TEST(ConfigErrors, UnknownKeyInANestedMapSuggestsTheNearMiss) {
  EXPECT_EQ(error_of("control:\n  traction:\n    c_ld: 0.5\n"),
            "t.yaml:3:5: control.traction.c_ld: unknown key (did you mean 'c_Ld'?); known keys: "
            "c_Ld, eps_minus, eps_plus");
}

TEST(ConfigErrors, UnknownKeyInASequenceElement) {
  EXPECT_EQ(error_of("control:\n  segments:\n    - name: a\n    - name: b\n      lenght_m: 2\n"),
            "t.yaml:5:7: control.segments[1].lenght_m: unknown key (did you mean 'length_m'?); "
            "known keys: length_m, name");
}

TEST(ConfigErrors, DuplicateKey) {
  EXPECT_EQ(error_of("dds:\n  domain: 1\n  domain: 2\n"),
            "t.yaml:3:3: dds.domain: duplicate key (first on line 2)");
}

TEST(ConfigErrors, MissingRequiredKeyInASequenceElement) {
  EXPECT_EQ(error_of("control:\n  segments:\n    - length_m: 2\n"),
            "t.yaml:3:7: control.segments[0].name: missing required key");
}

TEST(ConfigErrors, RequiredKeysOfAnAbsentSectionAreStillRequired) {
  EXPECT_EQ(error_of<WithSite>("x: 1\n"), "t.yaml:1:1: site.lat_deg: missing required key");
  EXPECT_DOUBLE_EQ(cfg::load_string<WithSite>("site: {lat_deg: 61.5}", "t").site.lat_deg, 61.5);
}

TEST(ConfigErrors, MapKeysMustBeScalars) {
  EXPECT_EQ(error_of("? [a, b]\n: 1\n"),
            "t.yaml:1:3: top level: map keys must be scalars, got a sequence");
}

// ---- files ----

class ConfigFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() /
        ("dozer_config_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path write(const std::string& name, const std::string& text) {
    const auto p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  template <class T = Root>
  std::string error_of_file(const std::filesystem::path& p) {
    try {
      (void)cfg::load_file<T>(p);
    } catch (const cfg::Error& e) {
      return e.what();
    }
    return "no error";
  }
  std::filesystem::path dir_;
};

TEST_F(ConfigFiles, LoadsAFile) {
  const auto p = write("a.yaml", "dds:\n  domain: 3\n");
  EXPECT_EQ(cfg::load_file<Root>(p).dds.domain, 3);
}

TEST_F(ConfigFiles, ErrorsNameTheFileAsGiven) {
  const auto p = write("a.yaml", "dds:\n  domain: 300\n");
  EXPECT_EQ(error_of_file(p), p.string() + ":2:11: dds.domain = 300: out of range [0, 232]");
}

TEST_F(ConfigFiles, MissingFile) {
  const auto p = dir_ / "nope.yaml";
  EXPECT_EQ(error_of_file(p), p.string() + ": cannot read config file: No such file or directory");
}

TEST_F(ConfigFiles, DirectoryInsteadOfAFile) {
  EXPECT_EQ(error_of_file(dir_), dir_.string() + ": cannot read config file: is a directory");
}

TEST_F(ConfigFiles, UnreadableFile) {
  const auto p = write("secret.yaml", "dds: {}\n");
  std::filesystem::permissions(p, std::filesystem::perms::none);
  std::ifstream probe(p);
  if (probe.good()) {
    // Running as root: permission bits do not stop a read, so the file loads.
    EXPECT_EQ(error_of_file(p), "no error");
  } else {
    EXPECT_EQ(error_of_file(p), p.string() + ": cannot read config file: Permission denied");
  }
}

TEST_F(ConfigFiles, SyntaxErrorNamesLineAndColumn) {
  const auto p = write("bad.yaml", "dds:\n  domain: [1, 2\n  profile: x\n");
  const std::string e = error_of_file(p);
  EXPECT_EQ(e.rfind(p.string() + ":3:", 0), 0U) << e;
  EXPECT_NE(e.find(": YAML syntax error: "), std::string::npos) << e;
}

TEST_F(ConfigFiles, TabIndentationIsASyntaxError) {
  const auto p = write("tab.yaml", "dds:\n\tdomain: 1\n");
  EXPECT_EQ(error_of_file(p), p.string() + ":2:8: YAML syntax error: illegal map value");
}

// Issue 13: a config starting with `,` (or a `,` after a document end) made yaml-cpp 0.7's
// LoadAll return empty documents without ever consuming the comma: the loading never ended and
// its memory grew by ~300 MB/s. Parsed in a child process with a 5 s alarm, so today's hang
// fails the test instead of the machine; the error must name where the parser stuck.
void expect_config_error(const std::string& yaml, const std::string& expected) {
  EXPECT_EXIT(
      {
        alarm(5);
        std::string what = "no error";
        try {
          (void)cfg::load_string<Root>(yaml, "t.yaml");
        } catch (const cfg::Error& e) {
          what = e.what();
        }
        std::fprintf(stderr, "[%s]\n", what.c_str());
        std::_Exit(what == expected ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "")
      << yaml;
}

TEST(ConfigErrors, LeadingCommaIsASyntaxErrorNotAnEndlessStreamOfDocuments) {
  expect_config_error(",", "t.yaml:1:1: YAML syntax error: unexpected ','");
  expect_config_error(",dds: {domain: 3}\n", "t.yaml:1:1: YAML syntax error: unexpected ','");
  expect_config_error("  ,\n", "t.yaml:1:3: YAML syntax error: unexpected ','");
  expect_config_error("dds: {}\n...\n,\n", "t.yaml:3:1: YAML syntax error: unexpected ','");
}

TEST(ConfigErrors, ConfigTextIsBoundedInSize) {
  const std::string big = "# " + std::string(1 << 20, 'x') + "\n";
  expect_config_error(big, "t.yaml: config text of 1048579 bytes: more than 1048576");
}

TEST_F(ConfigFiles, OneDocumentOnly) {
  const auto p = write("two.yaml", "dds: {}\n---\ncontrol: {}\n");
  EXPECT_EQ(error_of_file(p), p.string() + ":3:1: expected one YAML document, found 2");
}

}  // namespace
}  // namespace cfgtest
