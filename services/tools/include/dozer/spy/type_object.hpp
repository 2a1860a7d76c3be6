#pragma once
// Fast DDS TypeObjects (XTypes 1.2 as in Fast DDS 2.9) → TypeGraph.
//
// A writer announces the TypeInformation of its type; its complete TypeObject and those of every
// nested struct are fetched by their hashed TypeIdentifiers (TypeLookup service, see session.hpp).
// build_type_graph walks from the root identifier through a lookup of the objects received so
// far and reports which hashed identifiers are still missing, so resolution can iterate.

#include <fastrtps/types/TypeIdentifier.h>
#include <fastrtps/types/TypeObject.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dozer/spy/type_model.hpp"

namespace dozer::spy {

// Map key of a hashed identifier (EK_COMPLETE / EK_MINIMAL): the kind byte and the 14-byte hash.
std::string identifier_key(const eprosima::fastrtps::types::TypeIdentifier& id);
bool is_hashed(const eprosima::fastrtps::types::TypeIdentifier& id);

// The object for a hashed identifier, nullptr when not (yet) known.
using TypeObjectLookup =
    std::function<const eprosima::fastrtps::types::TypeObject*(
        const eprosima::fastrtps::types::TypeIdentifier&)>;

struct BuildResult {
  std::unique_ptr<TypeGraph> graph;  // set when the whole type is resolved
  std::vector<eprosima::fastrtps::types::TypeIdentifier> missing;  // hashed ids still unknown
  std::string error;  // a type dozer-spy cannot walk (union, map, bitset, minimal-only, ...)
};

BuildResult build_type_graph(const eprosima::fastrtps::types::TypeIdentifier& root,
                             const TypeObjectLookup& lookup);

// Compiled-in types: the TypeObjects this process registered with Fast DDS's TypeObjectFactory
// (dozer::idl::register_all_type_objects registers every dozer type under its ROS 2 name, e.g.
// dozer_msgs::msg::dds_::MapTile_). dozer's writers announce no type information (Cyclone DDS
// 0.10 rejects Fast DDS 2.9's; docs/interop.md), so the spy decodes dozer's own types from these.
// The complete identifier registered under `type_name`, nullopt when the name is unknown.
std::optional<eprosima::fastrtps::types::TypeIdentifier> compiled_in_type(const std::string& type_name);
// A lookup over the factory's registered objects, for build_type_graph.
TypeObjectLookup compiled_in_lookup();

}  // namespace dozer::spy
