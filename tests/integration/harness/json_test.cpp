// The minimal JSON reader used to check dozer-spy's output.
#include "json.hpp"

#include <gtest/gtest.h>

namespace dozer::itest {
namespace {

TEST(Json, ReadsAHealthLineAndTellsTopLevelFromNestedFields) {
  const auto v = parse_json(
      R"({"stamp":{"sec":12,"nanosec":500},"service":"dozer-mapping","state":1,)"
      R"("faults":[],"peers":[{"service":"dozer-control","alive":true,"age_s":0.25}]})");
  ASSERT_TRUE(v.has_value());
  ASSERT_NE(v->find("service"), nullptr);
  EXPECT_EQ(v->find("service")->string, "dozer-mapping");
  EXPECT_EQ(v->find("state")->number, 1.0);
  EXPECT_EQ(v->find("stamp")->find("nanosec")->number, 500.0);
  const JsonValue* peers = v->find("peers");
  ASSERT_NE(peers, nullptr);
  ASSERT_EQ(peers->array.size(), 1U);
  EXPECT_EQ(peers->array[0].find("service")->string, "dozer-control");
  EXPECT_TRUE(peers->array[0].find("alive")->boolean);
  EXPECT_EQ(peers->array[0].find("age_s")->number, 0.25);
  EXPECT_EQ(v->find("faults")->kind, JsonValue::Kind::kArray);
  EXPECT_EQ(v->find("missing"), nullptr);
}

TEST(Json, DecodesEscapesAndLiterals) {
  const auto v = parse_json(R"( ["a\"b\\c\n", -1.5e2, null, false] )");
  ASSERT_TRUE(v.has_value());
  ASSERT_EQ(v->array.size(), 4U);
  EXPECT_EQ(v->array[0].string, "a\"b\\c\n");
  EXPECT_EQ(v->array[1].number, -150.0);
  EXPECT_EQ(v->array[2].kind, JsonValue::Kind::kNull);
  EXPECT_EQ(v->array[3].kind, JsonValue::Kind::kBool);
  EXPECT_FALSE(v->array[3].boolean);
}

TEST(Json, RejectsWhatIsNotOneJsonValueAndSaysWhere) {
  std::string error;
  EXPECT_FALSE(parse_json(R"({"service":"dozer-mapping")", &error).has_value());
  EXPECT_NE(error.find("offset 26"), std::string::npos) << error;
  EXPECT_FALSE(parse_json("{} {}", &error).has_value());
  EXPECT_NE(error.find("trailing"), std::string::npos) << error;
  EXPECT_FALSE(parse_json("service: dozer-mapping").has_value());
  EXPECT_FALSE(parse_json("").has_value());
  EXPECT_FALSE(parse_json("\"tab\tin string\"").has_value());
}

}  // namespace
}  // namespace dozer::itest
