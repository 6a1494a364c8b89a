#pragma once
// The lab record of lab_files.hpp as HDF5 and MATLAB files (the tests that include this link
// HDF5's C++ library and matio).
#include <H5Cpp.h>
#include <matio.h>

#include "lab_files.hpp"

namespace uicfit::test {

inline void write_hdf5(const std::filesystem::path& file, const LabRecord& r) {
  H5::H5File f(file.string(), H5F_ACC_TRUNC);
  H5::Group g = f.createGroup("/rig");
  auto put = [&](const std::string& name, const std::vector<int64_t>& v, double scale, const std::string& unit) {
    std::vector<double> d(v.size());
    for (size_t i = 0; i < v.size(); ++i) d[i] = static_cast<double>(v[i]) * scale;
    const hsize_t n = d.size();
    H5::DataSet ds = g.createDataSet(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &n));
    ds.write(d.data(), H5::PredType::NATIVE_DOUBLE);
    const H5::StrType st(H5::PredType::C_S1, unit.size());
    ds.createAttribute("unit", st, H5::DataSpace(H5S_SCALAR)).write(st, unit);
  };
  put("time", r.t, 1e-4, "s");      // s
  put("disp", r.x, 1e-5, "mm");     // mm
  put("force", r.F, 1e-4, "kN");    // kN
}

// MATLAB variables t [s], x [mm], F [kN], as column vectors or (row = true) row vectors.
inline void write_mat(const std::filesystem::path& file, const LabRecord& r, mat_ft version, bool row_vectors) {
  mat_t* m = Mat_CreateVer(file.string().c_str(), nullptr, version);
  auto put = [&](const char* name, const std::vector<int64_t>& v, double scale) {
    std::vector<double> d(v.size());
    for (size_t i = 0; i < v.size(); ++i) d[i] = static_cast<double>(v[i]) * scale;
    size_t dims[2] = {row_vectors ? 1 : d.size(), row_vectors ? d.size() : 1};
    matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, d.data(), 0);
    Mat_VarWrite(m, var, MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  };
  put("t", r.t, 1e-4);
  put("x", r.x, 1e-5);
  put("F", r.F, 1e-4);
  Mat_Close(m);
}

}  // namespace uicfit::test
