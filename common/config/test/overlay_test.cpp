// dozer::config: overlay files, --set assignments, and writing a struct back out (to_yaml).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_config.hpp"

namespace cfgtest {
namespace {

class Overlay : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("dozer_overlay_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::create_directories(dir_);
    base_ = write("base.yaml",
                  "control:\n"
                  "  queue: 4\n"
                  "  traction:\n"
                  "    c_Ld: 0.55\n"
                  "    eps_plus: 0.02\n"
                  "dds:\n"
                  "  domain: 1\n");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path write(const std::string& name, const std::string& text) {
    const auto p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  std::string error_of_load(const cfg::Overrides& o) {
    try {
      (void)cfg::load_file<Root>(base_, o);
    } catch (const cfg::Error& e) {
      return e.what();
    }
    return "no error";
  }
  std::filesystem::path dir_;
  std::filesystem::path base_;
};

TEST_F(Overlay, FileMergesMapByMap) {
  const auto site = write("site.yaml", "control:\n  traction:\n    c_Ld: 0.65\ndds: {domain: 9}\n");
  const Root r = cfg::load_file<Root>(base_, {.files = {site}});
  EXPECT_DOUBLE_EQ(r.control.traction.c_Ld, 0.65);      // from the overlay
  EXPECT_DOUBLE_EQ(r.control.traction.eps_plus, 0.02);  // kept from the base, same map
  EXPECT_EQ(r.control.queue, 4);                        // kept from the base
  EXPECT_EQ(r.dds.domain, 9);
}

TEST_F(Overlay, SequenceIsReplacedNotAppended) {
  const auto a = write("a.yaml", "control: {gains: [1, 2, 3]}\n");
  const auto b = write("b.yaml", "control: {gains: [7]}\n");
  EXPECT_EQ(cfg::load_file<Root>(base_, {.files = {a, b}}).control.gains,
            (std::vector<double>{7.0}));
}

TEST_F(Overlay, ErrorInAnOverlayNamesTheOverlayFile) {
  const auto site = write("site.yaml", "control:\n  traction:\n    c_Ld: 0.9\n");
  EXPECT_EQ(error_of_load({.files = {site}}),
            site.string() + ":3:11: control.traction.c_Ld = 0.9: out of range [0, 0.7]");
}

TEST_F(Overlay, UnknownKeyInAnOverlayNamesTheOverlayFile) {
  const auto site = write("site.yaml", "control:\n  traktion: {}\n");
  const std::string e = error_of_load({.files = {site}});
  EXPECT_EQ(e.rfind(site.string() + ":2:", 0), 0U) << e;
  EXPECT_NE(e.find("control.traktion: unknown key (did you mean 'traction'?)"), std::string::npos)
      << e;
}

TEST_F(Overlay, ErrorsOutsideTheOverlayStillNameTheBase) {
  const auto bad_base = write("bad.yaml", "dds:\n  domain: 500\ncontrol: {queue: 2}\n");
  const auto site = write("site.yaml", "control: {queue: 3}\n");
  try {
    (void)cfg::load_file<Root>(bad_base, {.files = {site}});
    FAIL() << "no error";
  } catch (const cfg::Error& e) {
    EXPECT_EQ(std::string(e.what()),
              bad_base.string() + ":2:11: dds.domain = 500: out of range [0, 232]");
  }
}

TEST_F(Overlay, SetAssignsScalarsAndSequences) {
  const Root r = cfg::load_file<Root>(base_, {.set = {"dds.domain=12", "control.p_VE_V=[1, 2, 3]",
                                                      "control.mode=auto", "dds.profile=a=b"}});
  EXPECT_EQ(r.dds.domain, 12);
  EXPECT_EQ(r.control.p_VE_V, (std::array<double, 3>{1.0, 2.0, 3.0}));
  EXPECT_EQ(r.control.mode, Mode::kAuto);
  EXPECT_EQ(r.dds.profile, "a=b");  // only the first '=' splits
  EXPECT_EQ(r.control.queue, 4);
}

// A program with several set options (dozer-sim --control-set / --mapping-set / --scenario-set)
// names its option, and then the file the assignment was applied to.
TEST_F(Overlay, SetErrorsNameTheirOptionAndFile) {
  const std::string f = base_.string();
  EXPECT_EQ(error_of_load({.set = {"dds.domain=abc"}, .set_option = "--control-set"}),
            f + " (--control-set dds.domain=abc): dds.domain = abc: expected an integer");
  EXPECT_EQ(error_of_load({.set = {"dds.domian=3"}, .set_option = "--control-set"}),
            f + " (--control-set dds.domian=3): dds.domian: unknown key (did you mean 'domain'?); "
                "known keys: domain, profile");
  EXPECT_EQ(cfg::load_file<Root>(base_, {.set = {"dds.domain=12"}, .set_option = "--control-set"}).dds.domain,
            12);
}

TEST_F(Overlay, SetCreatesMissingSections) {
  const auto empty = write("empty.yaml", "");
  const Root r = cfg::load_file<Root>(empty, {.set = {"control.traction.c_Ld=0.6"}});
  EXPECT_DOUBLE_EQ(r.control.traction.c_Ld, 0.6);
}

TEST_F(Overlay, SetIsAppliedAfterFiles) {
  const auto site = write("site.yaml", "dds: {domain: 9}\n");
  EXPECT_EQ(cfg::load_file<Root>(base_, {.files = {site}, .set = {"dds.domain=10"}}).dds.domain,
            10);
}

TEST_F(Overlay, SetErrorsNameTheArgument) {
  EXPECT_EQ(error_of_load({.set = {"dds.domain=abc"}}),
            "--set dds.domain=abc: dds.domain = abc: expected an integer");
  EXPECT_EQ(error_of_load({.set = {"dds.domian=3"}}),
            "--set dds.domian=3: dds.domian: unknown key (did you mean 'domain'?); known keys: "
            "domain, profile");
  EXPECT_EQ(error_of_load({.set = {"dds.domain"}}), "--set dds.domain: expected key.path=value");
  EXPECT_EQ(error_of_load({.set = {"dds..domain=1"}}),
            "--set dds..domain=1: empty key in 'dds..domain'");
  EXPECT_EQ(error_of_load({.set = {"dds.domain.x=1"}}),
            "--set dds.domain.x=1: dds.domain: is a scalar, not a map");
}

// ---- to_yaml ----

TEST(ToYaml, WritesEveryKeyWithDefaults) {
  EXPECT_EQ(cfg::to_yaml(Dds{}), "domain: 42\nprofile: dozer_participant\n");
  Traction t;
  t.c_Ld = 0.7;
  EXPECT_EQ(cfg::to_yaml(t), "c_Ld: 0.7\neps_plus: 0.1\neps_minus: 0.2\n");
}

TEST(ToYaml, RoundTripsThroughLoadString) {
  Root r;
  r.control.traction.c_Ld = 0.65;
  r.control.mode = Mode::kOff;
  r.control.priority = 3;
  r.control.gain = 0.1F;
  r.control.stamp_ns = -1700000000123456789LL;
  r.control.gains = {0.0, 1e-9, 123456.789};
  r.control.p_VS_V = Eigen::Vector3d(0.1, -0.2, 0.3);
  r.control.limit = 2.0;
  r.control.retries = 3;
  r.control.flags = {true, false};
  r.control.segments = {{"first", 1.5}, {"true", 2.0}};
  r.control.weights = {{"a", 1.0}};
  r.dds.profile = "~";
  const std::string text = cfg::to_yaml(r);
  EXPECT_EQ(cfg::load_string<Root>(text, "dumped"), r) << text;
}

TEST(ToYaml, UnsetOptionalIsWrittenAsNull) {
  const std::string text = cfg::to_yaml(Root{});
  EXPECT_NE(text.find("limit: ~"), std::string::npos) << text;
  EXPECT_EQ(cfg::load_string<Root>(text, "dumped"), Root{});
}

TEST(ToYaml, EnumNamesAndFlowSequences) {
  Root r;
  r.control.mode = Mode::kAuto;
  const std::string text = cfg::to_yaml(r);
  EXPECT_NE(text.find("  mode: auto\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  p_VE_V: [0, 0, 0]\n"), std::string::npos) << text;
  EXPECT_EQ(cfg::enum_name(Mode::kStandby), "standby");
}

}  // namespace
}  // namespace cfgtest
