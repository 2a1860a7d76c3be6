// The CDR walker on hand-built types and hand-encoded bytes: alignment, both byte orders,
// bounds and corrupt input.
#include <gtest/gtest.h>

#include "dozer/spy/cdr_json.hpp"

namespace dozer::spy {
namespace {

std::vector<uint8_t> le(std::initializer_list<int> bytes) {
  std::vector<uint8_t> out{0x00, 0x01, 0x00, 0x00};  // CDR_LE encapsulation
  for (int b : bytes) out.push_back(static_cast<uint8_t>(b));
  return out;
}

struct Fixture : ::testing::Test {
  TypeGraph g;
  const TypeNode* structure(std::vector<Member> members, std::string name = "S") {
    TypeNode n;
    n.kind = Kind::kStruct;
    n.name = std::move(name);
    n.members = std::move(members);
    return &g.add(std::move(n));
  }
  const TypeNode* sequence(const TypeNode* element, uint32_t bound = 0) {
    TypeNode n;
    n.kind = Kind::kSequence;
    n.element = element;
    n.bound = bound;
    return &g.add(std::move(n));
  }
  const TypeNode* string(uint32_t bound = 0) {
    TypeNode n;
    n.kind = Kind::kString;
    n.bound = bound;
    return &g.add(std::move(n));
  }
};

TEST_F(Fixture, AlignsEachPrimitiveToItsSizeAfterTheHeader) {
  // struct { uint8 a; double b; uint16 c; } : a at 0, 7 pad bytes, b at 8, c at 16.
  const TypeNode* t = structure({{"a", g.primitive(Kind::kByte)},
                                 {"b", g.primitive(Kind::kFloat64)},
                                 {"c", g.primitive(Kind::kUInt16)}});
  const auto bytes = le({5, 0, 0, 0, 0, 0, 0, 0,               // a, padding
                         0, 0, 0, 0, 0, 0, 0xF8, 0x3F,         // 1.5
                         0x34, 0x12});                         // 0x1234
  const DecodeResult r = decode_to_json(*t, bytes);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.json, R"({"a":5,"b":1.5,"c":4660})");
}

TEST_F(Fixture, BigEndianEncapsulation) {
  const TypeNode* t = structure({{"v", g.primitive(Kind::kInt32)}});
  const std::vector<uint8_t> bytes{0x00, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFE};
  const DecodeResult r = decode_to_json(*t, bytes);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.json, R"({"v":-2})");
}

TEST_F(Fixture, StringsCountTheirNulAndAreEscaped) {
  const TypeNode* t = structure({{"s", string()}, {"n", g.primitive(Kind::kUInt32)}});
  // "a\"b" : length 4 (3 chars + NUL), then padding to 4, then n = 7.
  const auto bytes = le({4, 0, 0, 0, 'a', '"', 'b', 0, 7, 0, 0, 0});
  const DecodeResult r = decode_to_json(*t, bytes);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.json, R"({"s":"a\"b","n":7})");
}

TEST_F(Fixture, SequenceOfStructs) {
  const TypeNode* point = structure({{"x", g.primitive(Kind::kInt16)}}, "P");
  const TypeNode* t = structure({{"pts", sequence(point)}});
  const auto bytes = le({2, 0, 0, 0, 1, 0, 0xFF, 0xFF});
  const DecodeResult r = decode_to_json(*t, bytes);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.json, R"({"pts":[{"x":1},{"x":-1}]})");
}

TEST_F(Fixture, HugeSequenceCountIsRejectedBeforeLooping) {
  const TypeNode* t = structure({{"pts", sequence(g.primitive(Kind::kFloat64))}});
  const auto bytes = le({0xFF, 0xFF, 0xFF, 0x7F, 0, 0, 0, 0});
  const DecodeResult r = decode_to_json(*t, bytes);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("past the end"), std::string::npos) << r.error;
}

TEST_F(Fixture, SequenceOverItsBoundIsRejected) {
  const TypeNode* t = structure({{"b", sequence(g.primitive(Kind::kInt16), 1)}});
  const auto bytes = le({2, 0, 0, 0, 1, 0, 2, 0});
  const DecodeResult r = decode_to_json(*t, bytes);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("exceeds bound 1"), std::string::npos) << r.error;
}

TEST_F(Fixture, StringLengthPastTheEndIsRejected) {
  const TypeNode* t = structure({{"s", string()}});
  EXPECT_FALSE(decode_to_json(*t, le({200, 0, 0, 0, 'a', 0})).ok);
}

TEST_F(Fixture, UnsupportedEncapsulationIsNamed) {
  const TypeNode* t = structure({{"v", g.primitive(Kind::kInt32)}});
  const DecodeResult r = decode_to_json(*t, std::vector<uint8_t>{0x00, 0x03, 0, 0, 1, 0, 0, 0});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("0x0003"), std::string::npos) << r.error;
}

TEST_F(Fixture, NonFiniteFloatsBecomeStrings) {
  const TypeNode* t = structure({{"f", g.primitive(Kind::kFloat32)}});
  const DecodeResult r = decode_to_json(*t, le({0, 0, 0xC0, 0x7F}));  // quiet NaN
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.json, R"({"f":"nan"})");
}

TEST_F(Fixture, EnumsPrintTheirNames) {
  TypeNode e;
  e.kind = Kind::kEnum;
  e.name = "Mode";
  e.enumerators = {{0, "OFF"}, {1, "AUTO"}};
  const TypeNode* t = structure({{"m", &g.add(std::move(e))}});
  const DecodeResult r = decode_to_json(*t, le({1, 0, 0, 0}));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.json, R"({"m":"AUTO"})");
}

// (The CRC-32C of long byte sequences is common/maptile's, tested there.)
TEST(Codecs, Base64KnownValues) {
  EXPECT_EQ(base64(std::vector<uint8_t>{'M', 'a', 'n'}), "TWFu");
  EXPECT_EQ(base64(std::vector<uint8_t>{'M', 'a'}), "TWE=");
  EXPECT_EQ(base64(std::vector<uint8_t>{'M'}), "TQ==");
}

}  // namespace
}  // namespace dozer::spy
