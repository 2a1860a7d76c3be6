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

}  // namespace dozer::spy
