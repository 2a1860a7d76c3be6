#include "dozer/spy/type_object.hpp"

#include <fastrtps/types/TypeObjectFactory.h>
#include <fastrtps/types/TypesBase.h>

#include <map>

namespace dozer::spy {

namespace types = eprosima::fastrtps::types;

std::string identifier_key(const types::TypeIdentifier& id) {
  std::string key(1, static_cast<char>(id._d()));
  if (is_hashed(id)) key.append(reinterpret_cast<const char*>(id.equivalence_hash()), 14);
  return key;
}

bool is_hashed(const types::TypeIdentifier& id) {
  return id._d() == types::EK_COMPLETE || id._d() == types::EK_MINIMAL;
}

namespace {

class Builder {
 public:
  Builder(const TypeObjectLookup& lookup, BuildResult& result)
      : lookup_(lookup), result_(result), graph_(*result.graph) {}

  // nullptr when missing or unsupported (recorded in result_).
  const TypeNode* node(const types::TypeIdentifier& id, int depth) {
    if (depth > 64) return fail("type nesting deeper than 64");
    switch (id._d()) {
      case types::TK_BOOLEAN: return graph_.primitive(Kind::kBool);
      case types::TK_BYTE: return graph_.primitive(Kind::kByte);
      case types::TK_INT16: return graph_.primitive(Kind::kInt16);
      case types::TK_UINT16: return graph_.primitive(Kind::kUInt16);
      case types::TK_INT32: return graph_.primitive(Kind::kInt32);
      case types::TK_UINT32: return graph_.primitive(Kind::kUInt32);
      case types::TK_INT64: return graph_.primitive(Kind::kInt64);
      case types::TK_UINT64: return graph_.primitive(Kind::kUInt64);
      case types::TK_FLOAT32: return graph_.primitive(Kind::kFloat32);
      case types::TK_FLOAT64: return graph_.primitive(Kind::kFloat64);
      case types::TK_FLOAT128: return graph_.primitive(Kind::kFloat128);
      case types::TK_CHAR8: return graph_.primitive(Kind::kChar8);
      case types::TK_CHAR16: return graph_.primitive(Kind::kChar16);
      case types::TI_STRING8_SMALL: return string(Kind::kString, id.string_sdefn().bound());
      case types::TI_STRING8_LARGE: return string(Kind::kString, id.string_ldefn().bound());
      case types::TI_STRING16_SMALL: return string(Kind::kWString, id.string_sdefn().bound());
      case types::TI_STRING16_LARGE: return string(Kind::kWString, id.string_ldefn().bound());
      case types::TI_PLAIN_SEQUENCE_SMALL:
        return sequence(id.seq_sdefn().element_identifier(), id.seq_sdefn().bound(), depth);
      case types::TI_PLAIN_SEQUENCE_LARGE:
        return sequence(id.seq_ldefn().element_identifier(), id.seq_ldefn().bound(), depth);
      case types::TI_PLAIN_ARRAY_SMALL: {
        std::vector<uint32_t> dims(id.array_sdefn().array_bound_seq().begin(),
                                   id.array_sdefn().array_bound_seq().end());
        return array(id.array_sdefn().element_identifier(), std::move(dims), depth);
      }
      case types::TI_PLAIN_ARRAY_LARGE: {
        std::vector<uint32_t> dims(id.array_ldefn().array_bound_seq().begin(),
                                   id.array_ldefn().array_bound_seq().end());
        return array(id.array_ldefn().element_identifier(), std::move(dims), depth);
      }
      case types::EK_COMPLETE: return hashed(id, depth);
      case types::EK_MINIMAL:
        return fail("only a minimal TypeObject (no member names) is available");
      default: {
        return fail("type identifier kind " + std::to_string(id._d()) + " not supported");
      }
    }
  }

 private:
  const TypeNode* fail(const std::string& what) {
    if (result_.error.empty()) result_.error = what;
    return nullptr;
  }

  const TypeNode* string(Kind kind, uint32_t bound) {
    TypeNode n;
    n.kind = kind;
    n.bound = bound;
    return &graph_.add(std::move(n));
  }

  const TypeNode* sequence(const types::TypeIdentifier* element, uint32_t bound, int depth) {
    if (element == nullptr) return fail("sequence without element type");
    const TypeNode* e = node(*element, depth + 1);
    if (e == nullptr) return nullptr;
    TypeNode n;
    n.kind = Kind::kSequence;
    n.bound = bound;
    n.element = e;
    return &graph_.add(std::move(n));
  }

  const TypeNode* array(const types::TypeIdentifier* element, std::vector<uint32_t> dims,
                        int depth) {
    if (element == nullptr || dims.empty()) return fail("array without element type or bounds");
    const TypeNode* e = node(*element, depth + 1);
    if (e == nullptr) return nullptr;
    TypeNode n;
    n.kind = Kind::kArray;
    n.dims = std::move(dims);
    n.element = e;
    return &graph_.add(std::move(n));
  }

  const TypeNode* hashed(const types::TypeIdentifier& id, int depth) {
    const std::string key = identifier_key(id);
    if (auto it = done_.find(key); it != done_.end()) return it->second;
    const types::TypeObject* object = lookup_(id);
    if (object == nullptr) {
      result_.missing.push_back(id);
      return nullptr;
    }
    if (object->_d() != types::EK_COMPLETE) return fail("TypeObject is not complete");
    const types::CompleteTypeObject& complete = object->complete();
    switch (complete._d()) {
      case types::TK_STRUCTURE: return structure(key, complete.struct_type(), depth);
      case types::TK_ENUM: return enumeration(key, complete.enumerated_type());
      case types::TK_ALIAS: {
        const TypeNode* target = node(complete.alias_type().body().common().related_type(), depth + 1);
        if (target != nullptr) done_[key] = target;
        return target;
      }
      default:
        return fail("type kind " + std::to_string(complete._d()) + " (union, map, bitset, ...) "
                    "not supported");
    }
  }

  const TypeNode* structure(const std::string& key, const types::CompleteStructType& s, int depth) {
    if (s.header().base_type()._d() != types::TK_NONE) {
      return fail("struct inheritance not supported (" + s.header().detail().type_name() + ")");
    }
    TypeNode n;
    n.kind = Kind::kStruct;
    n.name = s.header().detail().type_name();
    bool complete = true;
    for (const types::CompleteStructMember& m : s.member_seq()) {
      if (m.common().member_flags().IS_OPTIONAL()) {
        return fail("optional member " + m.detail().name() + " not supported");
      }
      const TypeNode* t = node(m.common().member_type_id(), depth + 1);
      if (t == nullptr) {
        complete = false;  // keep walking: collect every missing identifier in one pass
        continue;
      }
      n.members.push_back(Member{m.detail().name(), t, m.common().member_flags().IS_KEY()});
    }
    if (!complete) return nullptr;
    const TypeNode* added = &graph_.add(std::move(n));
    done_[key] = added;
    return added;
  }

  const TypeNode* enumeration(const std::string& key, const types::CompleteEnumeratedType& e) {
    TypeNode n;
    n.kind = Kind::kEnum;
    n.name = e.header().detail().type_name();
    // Fast CDR 1.x writes every enum as uint32, whatever its bit bound.
    n.enum_bits = 32;
    for (const types::CompleteEnumeratedLiteral& l : e.literal_seq()) {
      n.enumerators.emplace_back(l.common().value(), l.detail().name());
    }
    const TypeNode* added = &graph_.add(std::move(n));
    done_[key] = added;
    return added;
  }

  const TypeObjectLookup& lookup_;
  BuildResult& result_;
  TypeGraph& graph_;
  std::map<std::string, const TypeNode*> done_;
};

}  // namespace

BuildResult build_type_graph(const types::TypeIdentifier& root, const TypeObjectLookup& lookup) {
  BuildResult result;
  result.graph = std::make_unique<TypeGraph>();
  Builder builder(lookup, result);
  const TypeNode* node = builder.node(root, 0);
  if (node == nullptr || !result.error.empty()) {
    result.graph.reset();
    return result;
  }
  result.graph->set_root(node);
  return result;
}

std::optional<types::TypeIdentifier> compiled_in_type(const std::string& type_name) {
  const types::TypeIdentifier* id =
      types::TypeObjectFactory::get_instance()->get_type_identifier(type_name, true);
  if (id == nullptr || id->_d() != types::EK_COMPLETE) return std::nullopt;
  return *id;
}

TypeObjectLookup compiled_in_lookup() {
  return [](const types::TypeIdentifier& id) -> const types::TypeObject* {
    return types::TypeObjectFactory::get_instance()->get_type_object(&id);
  };
}

}  // namespace dozer::spy
