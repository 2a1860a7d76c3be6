#include "dozer/spy/type_model.hpp"

namespace dozer::spy {

const TypeNode* TypeGraph::primitive(Kind kind) {
  for (const TypeNode& n : nodes_) {
    if (n.kind == kind && n.name.empty() && n.element == nullptr && n.bound == 0) return &n;
  }
  TypeNode node;
  node.kind = kind;
  return &add(std::move(node));
}

namespace {

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::kBool: return "bool";
    case Kind::kByte: return "uint8";
    case Kind::kInt16: return "int16";
    case Kind::kUInt16: return "uint16";
    case Kind::kInt32: return "int32";
    case Kind::kUInt32: return "uint32";
    case Kind::kInt64: return "int64";
    case Kind::kUInt64: return "uint64";
    case Kind::kFloat32: return "float32";
    case Kind::kFloat64: return "float64";
    case Kind::kFloat128: return "float128";
    case Kind::kChar8: return "char";
    case Kind::kChar16: return "wchar";
    case Kind::kString: return "string";
    case Kind::kWString: return "wstring";
    case Kind::kEnum: return "enum";
    case Kind::kStruct: return "struct";
    case Kind::kSequence: return "sequence";
    case Kind::kArray: return "array";
  }
  return "?";
}

void describe_into(const TypeNode& node, std::string& out, int depth) {
  if (depth > 32) {
    out += "...";
    return;
  }
  switch (node.kind) {
    case Kind::kString:
    case Kind::kWString:
      out += kind_name(node.kind);
      if (node.bound != 0) out += "<" + std::to_string(node.bound) + ">";
      return;
    case Kind::kSequence:
      out += "sequence<";
      describe_into(*node.element, out, depth + 1);
      if (node.bound != 0) out += "," + std::to_string(node.bound);
      out += ">";
      return;
    case Kind::kArray:
      describe_into(*node.element, out, depth + 1);
      for (uint32_t d : node.dims) out += "[" + std::to_string(d) + "]";
      return;
    case Kind::kEnum:
      out += "enum " + node.name;
      return;
    case Kind::kStruct: {
      out += node.name + "{";
      bool first = true;
      for (const Member& m : node.members) {
        if (!first) out += ",";
        first = false;
        out += m.name + ":";
        describe_into(*m.type, out, depth + 1);
      }
      out += "}";
      return;
    }
    default:
      out += kind_name(node.kind);
  }
}

}  // namespace

std::string describe(const TypeNode& node) {
  std::string out;
  describe_into(node, out, 0);
  return out;
}

}  // namespace dozer::spy
