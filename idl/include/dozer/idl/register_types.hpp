#pragma once
// Registration of the TypeObjects of every dozer DDS type (generated from idl/ at build time).

namespace dozer::idl {

// Registers the TypeObject of every type in idl/ with Fast DDS's TypeObjectFactory, so that
// writers announce complete type information and tools can build DynamicTypes from it.
// Idempotent and thread-safe; call once before creating participants.
void register_all_type_objects();

}  // namespace dozer::idl
