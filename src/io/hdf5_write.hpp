#pragma once
// Time histories as self-describing HDF5: one 1-D dataset of doubles per column under a group,
// each with a "unit" attribute (and a "description" where one is given), the file's own
// attributes on the root group. Written to a temporary file and renamed, so that a failed write
// leaves nothing half-written. Read back by uicfit's own HDF5 reader (io/binary_data.hpp) and by
// h5py in the tests.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace uicfit::io {

struct Hdf5Column {
  std::string name, unit, description;
  std::vector<double> values;
};

// Throws Error naming the file when HDF5 refuses; columns must have equal lengths.
void write_hdf5_table(const std::filesystem::path& path, const std::string& group, const std::vector<Hdf5Column>& columns,
                      const std::vector<std::pair<std::string, std::string>>& root_attributes);

}  // namespace uicfit::io
