#include "io/hdf5_write.hpp"

#include <H5Cpp.h>

#include "common/error.hpp"

namespace uicfit::io {

namespace {
void string_attribute(H5::H5Object& obj, const std::string& key, const std::string& value) {
  const H5::StrType type(H5::PredType::C_S1, value.empty() ? 1 : value.size());
  H5::Attribute a = obj.createAttribute(key, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, value);
}
}  // namespace

void write_hdf5_table(const std::filesystem::path& path, const std::string& group, const std::vector<Hdf5Column>& columns,
                      const std::vector<std::pair<std::string, std::string>>& root_attributes) {
  for (const auto& c : columns)
    if (c.values.size() != columns.front().values.size())
      throw Error(Location{path.string()}, "HDF5 table: column '" + c.name + "' has " + std::to_string(c.values.size()) + " values, '" +
                                               columns.front().name + "' " + std::to_string(columns.front().values.size()));
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  H5::Exception::dontPrint();
  try {
    {
      H5::H5File f(tmp.string(), H5F_ACC_TRUNC);
      H5::Group root = f.openGroup("/");
      for (const auto& [k, v] : root_attributes) string_attribute(root, k, v);
      H5::Group g = f.createGroup("/" + group);
      for (const auto& c : columns) {
        const hsize_t n = c.values.size();
        H5::DataSet ds = g.createDataSet(c.name, H5::PredType::IEEE_F64LE, H5::DataSpace(1, &n));
        if (n) ds.write(c.values.data(), H5::PredType::NATIVE_DOUBLE);
        string_attribute(ds, "unit", c.unit);
        if (!c.description.empty()) string_attribute(ds, "description", c.description);
      }
    }
    std::filesystem::rename(tmp, path);
  } catch (const H5::Exception& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw Error(Location{path.string()}, "HDF5: " + e.getDetailMsg());
  }
}

}  // namespace uicfit::io
