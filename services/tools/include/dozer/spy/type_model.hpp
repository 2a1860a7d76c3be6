#pragma once
// A self-contained description of a DDS data type, enough to walk its CDR encoding: what dozer-spy
// builds from the TypeObjects that writers announce (see type_object.hpp), independent of Fast
// DDS. Nodes are owned by a TypeGraph and refer to each other by pointer.

#include <cstdint>
#include <deque>
#include <string>
#include <utility>
#include <vector>

namespace dozer::spy {

enum class Kind {
  kBool,
  kByte,  // octet / uint8: a number alone, a base64 blob in a sequence or array
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kInt64,
  kUInt64,
  kFloat32,
  kFloat64,
  kFloat128,
  kChar8,
  kChar16,
  kString,   // bound 0: unbounded
  kWString,  // bound 0: unbounded
  kEnum,     // enum_bits 8/16/32; enumerators (value, name)
  kStruct,   // members in wire order
  kSequence, // element, bound 0: unbounded
  kArray,    // element, dims (row-major, outermost first)
};

struct TypeNode;

struct Member {
  std::string name;
  const TypeNode* type = nullptr;
  bool key = false;
};

struct TypeNode {
  Kind kind = Kind::kStruct;
  std::string name;  // struct and enum names; empty for anonymous collections and primitives
  uint32_t bound = 0;
  std::vector<uint32_t> dims;
  const TypeNode* element = nullptr;
  std::vector<Member> members;
  std::vector<std::pair<int32_t, std::string>> enumerators;
  uint32_t enum_bits = 32;
};

// Owns the nodes of one type and its dependencies. Pointers stay valid while the graph lives
// (std::deque never moves its elements on push_back).
class TypeGraph {
 public:
  TypeNode& add(TypeNode node) { return nodes_.emplace_back(std::move(node)); }
  const TypeNode* root() const { return root_; }
  void set_root(const TypeNode* root) { root_ = root; }
  const TypeNode* primitive(Kind kind);  // shared node of a primitive kind

 private:
  std::deque<TypeNode> nodes_;
  const TypeNode* root_ = nullptr;
};

// "Health{stamp:Time{sec:int32,...},...}"-like one-line description, for `dozer-spy list -v` and tests.
std::string describe(const TypeNode& node);

}  // namespace dozer::spy
