// Checks of a value already read from a file, with the field and value in the message: the
// machine description's and the simulator scenario's validate() use them. Each throws
// std::invalid_argument "FIELD = VALUE: must be RULE" when the check fails.
#pragma once

#include <string>

namespace dozer::machine {

void require(bool ok, const std::string& field, double value, const char* rule);
void require_positive(const std::string& field, double value);      // finite and > 0
void require_non_negative(const std::string& field, double value);  // finite and >= 0

}  // namespace dozer::machine
