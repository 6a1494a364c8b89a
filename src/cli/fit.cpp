#include "cli/common.hpp"
namespace uicfit::cli {
void add_fit(CLI::App&, Action&) {}
}  // namespace uicfit::cli
