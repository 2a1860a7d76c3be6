#include "dozer/spy/ros2idl.hpp"

#include <map>
#include <set>
#include <stdexcept>
#include <vector>

namespace dozer::spy {

namespace {

std::vector<std::string> split_scopes(const std::string& name) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const auto at = name.find("::", start);
    parts.push_back(name.substr(start, at - start));
    if (at == std::string::npos) break;
    start = at + 2;
  }
  return parts;
}

// Scopes without the "dds_" module and the trailing '_' it implies.
std::vector<std::string> ros2_scopes(const std::string& dds_name) {
  auto parts = split_scopes(dds_name);
  bool dds = false;
  std::vector<std::string> out;
  for (const auto& p : parts) {
    if (p == "dds_") {
      dds = true;
      continue;
    }
    out.push_back(p);
  }
  if (dds && !out.empty() && out.back().size() > 1 && out.back().back() == '_') out.back().pop_back();
  return out;
}

// Struct name -> modules, from the project's IDL files (CMake: known_types.inc).
const std::map<std::string, std::string>& known_modules() {
  static const std::map<std::string, std::string> table = {
#include "known_types.inc"
  };
  return table;
}

// The modules of the root type: where a nested struct of unknown module is put.
thread_local std::string root_modules;

// The full name of a struct or enum: as announced when qualified, else with its modules from
// the IDL table, else in the root type's modules.
std::vector<std::string> full_scopes(const TypeNode& node) {
  if (node.name.find("::") != std::string::npos) return ros2_scopes(node.name);
  const auto it = known_modules().find(node.name);
  const std::string& modules = it != known_modules().end() ? it->second : root_modules;
  return ros2_scopes(modules.empty() ? node.name : modules + "::" + node.name);
}

std::string qualified(const TypeNode& node) {
  const auto parts = full_scopes(node);
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? "::" : "") + parts[i];
  return s;
}

std::string type_text(const TypeNode& t) {
  switch (t.kind) {
    case Kind::kBool: return "boolean";
    case Kind::kByte: return "uint8";
    case Kind::kInt16: return "int16";
    case Kind::kUInt16: return "uint16";
    case Kind::kInt32: return "int32";
    case Kind::kUInt32: return "uint32";
    case Kind::kInt64: return "int64";
    case Kind::kUInt64: return "uint64";
    case Kind::kFloat32: return "float";
    case Kind::kFloat64: return "double";
    case Kind::kFloat128: return "long double";
    case Kind::kChar8: return "char";
    case Kind::kChar16: return "wchar";
    case Kind::kString: return t.bound ? "string<" + std::to_string(t.bound) + ">" : "string";
    case Kind::kWString: return t.bound ? "wstring<" + std::to_string(t.bound) + ">" : "wstring";
    case Kind::kEnum:
      // XCDR1 enums are 4 bytes; narrower ones are written as their integer.
      if (t.enum_bits == 8) return "uint8";
      if (t.enum_bits == 16) return "uint16";
      return qualified(t);
    case Kind::kStruct: return qualified(t);
    case Kind::kSequence:
      return "sequence<" + type_text(*t.element) +
             (t.bound ? ", " + std::to_string(t.bound) : std::string()) + ">";
    case Kind::kArray: break;
  }
  throw std::invalid_argument("an array has no type name of its own in IDL");
}

void collect(const TypeNode& t, std::vector<const TypeNode*>& order, std::set<const TypeNode*>& seen) {
  if (t.element) collect(*t.element, order, seen);
  if ((t.kind == Kind::kStruct || (t.kind == Kind::kEnum && t.enum_bits == 32)) && seen.insert(&t).second) {
    order.push_back(&t);
    for (const auto& m : t.members) collect(*m.type, order, seen);
  }
}

std::string definition(const TypeNode& t) {
  const auto parts = full_scopes(t);
  std::string s, indent;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    s += indent + "module " + parts[i] + " {\n";
    indent += "  ";
  }
  const std::string& name = parts.back();
  if (t.kind == Kind::kEnum) {
    s += indent + "enum " + name + " {\n";
    for (std::size_t i = 0; i < t.enumerators.size(); ++i) {
      s += indent + "  " + t.enumerators[i].second + (i + 1 < t.enumerators.size() ? ",\n" : "\n");
    }
  } else {
    s += indent + "struct " + name + " {\n";
    for (const auto& m : t.members) {
      const TypeNode* type = m.type;
      std::string dims;
      if (type->kind == Kind::kArray) {
        uint64_t n = 1;
        for (const uint32_t d : type->dims) n *= d;
        dims = "[" + std::to_string(n) + "]";
        type = type->element;
        while (type->kind == Kind::kArray) {  // an array of arrays: one flat run of elements
          uint64_t inner = 1;
          for (const uint32_t d : type->dims) inner *= d;
          n *= inner;
          dims = "[" + std::to_string(n) + "]";
          type = type->element;
        }
      }
      s += indent + "  " + type_text(*type) + " " + m.name + dims + ";\n";
    }
  }
  s += indent + "};\n";
  for (std::size_t i = parts.size() - 1; i-- > 0;) {
    indent.resize(indent.size() - 2);
    s += indent + "};\n";
  }
  return s;
}

std::string slash_name(const TypeNode& t) {
  const auto parts = full_scopes(t);
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? "/" : "") + parts[i];
  return s;
}

}  // namespace

std::string ros2_name(const std::string& dds_type_name) {
  const auto parts = ros2_scopes(dds_type_name);
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? "/" : "") + parts[i];
  return s;
}

std::string dds_type_name(const std::string& ros2) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const auto at = ros2.find('/', start);
    parts.push_back(ros2.substr(start, at - start));
    if (at == std::string::npos) break;
    start = at + 1;
  }
  if (parts.size() < 2) return ros2;
  std::string s;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) s += parts[i] + "::";
  return s + "dds_::" + parts.back() + "_";
}

std::string ros2_topic(const std::string& dds) {
  return dds.rfind("rt/", 0) == 0 ? dds.substr(2) : dds;
}

std::string dds_topic(const std::string& ros2) {
  return !ros2.empty() && ros2[0] == '/' ? "rt" + ros2 : ros2;
}

std::string offered_qos_yaml(bool reliable, bool transient_local) {
  // rmw enums: history 3 unknown; reliability 1 reliable, 2 best effort; durability 1
  // transient local, 2 volatile; liveliness 1 automatic; durations "infinite".
  const std::string inf = "\n    sec: 2147483647\n    nsec: 4294967295";
  return "- history: 3\n  depth: 0\n  reliability: " + std::string(reliable ? "1" : "2") +
         "\n  durability: " + (transient_local ? "1" : "2") + "\n  deadline:" + inf + "\n  lifespan:" + inf +
         "\n  liveliness: 1\n  liveliness_lease_duration:" + inf + "\n  avoid_ros_namespace_conventions: false";
}

std::string ros2idl_schema(const TypeNode& root, const std::string& dds_type_name) {
  if (root.kind != Kind::kStruct) throw std::invalid_argument("the root of a schema is a struct");
  // The root's own name comes from the topic's registered type name when it has modules.
  TypeNode named = root;
  if (!dds_type_name.empty() && dds_type_name.find("::") != std::string::npos) named.name = dds_type_name;
  const auto scopes = full_scopes(named);
  root_modules.clear();
  for (std::size_t i = 0; i + 1 < scopes.size(); ++i) root_modules += (i ? "::" : "") + scopes[i];
  std::vector<const TypeNode*> order;
  std::set<const TypeNode*> seen;
  collect(root, order, seen);
  std::string text = definition(named);
  for (const TypeNode* t : order) {
    if (t == &root) continue;
    text += std::string(80, '=') + "\nIDL: " + slash_name(*t) + "\n" + definition(*t);
  }
  return text;
}

}  // namespace dozer::spy
