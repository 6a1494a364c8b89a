#pragma once
// The reference page of every parameter-file key (docs/parameters.md), made from the schemas that
// the readers use: `uicfit params` prints it, and a test holds the committed page to it.
#include <string>

namespace uicfit::calib {

std::string parameter_reference_markdown();

}  // namespace uicfit::calib
