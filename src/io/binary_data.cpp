#include "io/binary_data.hpp"

#include <H5Cpp.h>
#include <matio.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>

#include "common/error.hpp"

namespace uicfit::io {
namespace fs = std::filesystem;

const char* to_string(BinaryKind k) { return k == BinaryKind::hdf5 ? "hdf5" : "mat"; }

std::optional<BinaryKind> binary_kind(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char head[128] = {};
  in.read(head, sizeof head);
  const auto n = static_cast<size_t>(in.gcount());
  static const char kHdf5[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  if (n >= 8 && std::memcmp(head, kHdf5, 8) == 0) return BinaryKind::hdf5;
  // A MAT file (v5 and v7.3 alike) starts with a 116-byte text header "MATLAB 5.0 MAT-file ..." /
  // "MATLAB 7.3 MAT-file ...": v7.3 is HDF5 behind it, and matio reads both.
  if (n >= 19 && std::memcmp(head, "MATLAB ", 7) == 0 && std::string_view(head, n).find("MAT-file") != std::string_view::npos)
    return BinaryKind::mat;
  return std::nullopt;
}

namespace {

// ---------------------------------------------------------------- HDF5 (C++ API)

// HDF5 prints its error stack to stderr by default; uicfit turns the exceptions into its own
// messages instead.
void quiet_hdf5() {
  H5::Exception::dontPrint();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

std::string string_attribute(const H5::DataSet& ds) {
  for (const char* key : {"unit", "units", "Unit", "Units", "UNIT"}) {
    if (!ds.attrExists(key)) continue;
    const H5::Attribute a = ds.openAttribute(key);
    if (a.getTypeClass() != H5T_STRING) continue;
    std::string v;
    a.read(a.getStrType(), v);
    while (!v.empty() && (v.back() == '\0' || v.back() == ' ')) v.pop_back();
    return v;
  }
  return "";
}

// Samples of a dataset that is a vector (rank 1, or rank 2 with one dimension 1), 0 otherwise.
size_t vector_length(const H5::DataSet& ds, std::string& note) {
  const H5::DataSpace sp = ds.getSpace();
  const int rank = sp.getSimpleExtentNdims();
  if (rank < 1 || rank > 2) return note = "rank " + std::to_string(rank), 0;
  hsize_t d[2] = {1, 1};
  sp.getSimpleExtentDims(d);
  if (rank == 2 && d[0] != 1 && d[1] != 1)
    return note = "a " + std::to_string(d[0]) + " x " + std::to_string(d[1]) + " matrix, not a vector", 0;
  const H5T_class_t c = ds.getTypeClass();
  if (c != H5T_FLOAT && c != H5T_INTEGER) return note = "not numeric", 0;
  return static_cast<size_t>(d[0] * d[1]);
}

herr_t visit(hid_t, const char* name, const H5O_info_t* info, void* data) {
  if (info->type == H5O_TYPE_DATASET) static_cast<std::vector<std::string>*>(data)->push_back(std::string("/") + name);
  return 0;
}

std::vector<ChannelInfo> list_hdf5(const fs::path& file) {
  quiet_hdf5();
  std::vector<ChannelInfo> out;
  try {
    const H5::H5File f(file.string(), H5F_ACC_RDONLY);
    std::vector<std::string> names;
    if (H5Ovisit(f.getId(), H5_INDEX_NAME, H5_ITER_INC, visit, &names) < 0)
      throw Error(Location{file.string()}, "HDF5: cannot walk the file's groups");
    for (const auto& n : names) {
      const H5::DataSet ds = f.openDataSet(n);
      ChannelInfo c;
      c.name = n;
      c.length = vector_length(ds, c.note);
      c.unit = string_attribute(ds);
      out.push_back(std::move(c));
    }
  } catch (const H5::Exception& e) {
    throw Error(Location{file.string()}, "HDF5: " + e.getDetailMsg() + ": expected a readable HDF5 file");
  }
  return out;
}

ChannelData read_hdf5(const fs::path& file, const std::string& name) {
  quiet_hdf5();
  ChannelData out;
  try {
    const H5::H5File f(file.string(), H5F_ACC_RDONLY);
    if (!f.nameExists(name))
      throw Error(Location{file.string(), std::nullopt, name, std::nullopt, Named::dataset}, "no such dataset in the HDF5 file (named in the sidecar's [channels])");
    const H5::DataSet ds = f.openDataSet(name);
    std::string note;
    const size_t n = vector_length(ds, note);
    if (n == 0) throw Error(Location{file.string(), std::nullopt, name, std::nullopt, Named::dataset}, "dataset is " + note + ": expected a numeric vector");
    out.values.resize(n);
    ds.read(out.values.data(), H5::PredType::NATIVE_DOUBLE);
    out.unit = string_attribute(ds);
  } catch (const H5::Exception& e) {
    throw Error(Location{file.string(), std::nullopt, name, std::nullopt, Named::dataset}, "HDF5: " + e.getDetailMsg());
  }
  return out;
}

// ---------------------------------------------------------------- MATLAB (matio)

struct MatClose {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatClose>;
using MatVar = std::unique_ptr<matvar_t, VarFree>;

// matio trusts a v5 file's element tags: a damaged tag that claims gigabytes is allocated before
// anything is read (found by fuzzing). The top-level elements are walked first: each must fit in
// what is left of the file. (v7.3 files are HDF5, which checks its own sizes.)
void check_mat5_elements(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  if (bytes.size() < 128) throw Error(Location{file.string()}, "MAT-file shorter than its 128-byte header: truncated");
  if (bytes.compare(0, 10, "MATLAB 7.3") == 0) return;
  const bool swap = bytes[126] == 'M' && bytes[127] == 'I';
  auto u32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return swap ? __builtin_bswap32(v) : v;
  };
  for (size_t at = 128; at + 8 <= bytes.size();) {
    const uint32_t type = u32(at), n = u32(at + 4);
    if (type >> 16) {  // a small data element: its 4 bytes of data sit in the tag
      at += 8;
      continue;
    }
    if (n > bytes.size() - at - 8)
      throw Error(Location{file.string()}, "MAT-file damaged or truncated: the element at byte " + std::to_string(at) + " claims " +
                                               std::to_string(n) + " bytes, " + std::to_string(bytes.size() - at - 8) + " are left");
    at += 8 + n + (type == 15 ? 0 : (8 - n % 8) % 8);  // uncompressed elements are padded to 8 bytes
  }
}

// A v7.3 file is HDF5 behind its MAT header: HDF5 opens it first (and closes it, RAII), so that a
// damaged one is refused before matio, whose failure path leaves HDF5's buffers behind.
void check_mat73_opens(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char head[10] = {};
  in.read(head, sizeof head);
  if (std::string_view(head, 10) != "MATLAB 7.3") return;
  try {
    const H5::H5File f(file.string(), H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    throw Error(Location{file.string()}, "MAT-file (v7.3, HDF5) damaged or truncated: " + e.getDetailMsg());
  }
}

MatFile open_mat(const fs::path& file) {
  quiet_hdf5();  // v7.3 files go through HDF5's C library
  check_mat5_elements(file);
  check_mat73_opens(file);
  MatFile m(Mat_Open(file.string().c_str(), MAT_ACC_RDONLY));
  if (!m) throw Error(Location{file.string()}, "matio cannot open the file: expected a MATLAB v5 or v7.3 MAT-file");
  return m;
}

size_t mat_vector_length(const matvar_t* v, std::string& note) {
  if (v->rank != 2) return note = "rank " + std::to_string(v->rank), 0;
  if (v->isComplex) return note = "complex", 0;
  if (v->dims[0] != 1 && v->dims[1] != 1)
    return note = "a " + std::to_string(v->dims[0]) + " x " + std::to_string(v->dims[1]) + " matrix, not a vector", 0;
  switch (v->class_type) {
    case MAT_C_DOUBLE: case MAT_C_SINGLE: case MAT_C_INT8: case MAT_C_UINT8: case MAT_C_INT16: case MAT_C_UINT16:
    case MAT_C_INT32: case MAT_C_UINT32: case MAT_C_INT64: case MAT_C_UINT64: break;
    default: return note = "not a numeric array (MATLAB class " + std::to_string(static_cast<int>(v->class_type)) + ")", 0;
  }
  return v->dims[0] * v->dims[1];
}

template <class T>
void widen(const void* data, size_t n, std::vector<double>& out) {
  const T* p = static_cast<const T*>(data);
  out.assign(p, p + n);
}

std::vector<ChannelInfo> list_mat(const fs::path& file) {
  const MatFile m = open_mat(file);
  std::vector<ChannelInfo> out;
  while (MatVar v{Mat_VarReadNextInfo(m.get())}) {
    ChannelInfo c;
    c.name = v->name ? v->name : "";
    c.length = mat_vector_length(v.get(), c.note);
    out.push_back(std::move(c));
  }
  return out;
}

ChannelData read_mat(const fs::path& file, const std::string& name) {
  const MatFile m = open_mat(file);
  const MatVar v{Mat_VarRead(m.get(), name.c_str())};
  if (!v) throw Error(Location{file.string(), std::nullopt, name, std::nullopt, Named::dataset}, "no such variable in the MAT-file (named in the sidecar's [channels])");
  std::string note;
  const size_t n = mat_vector_length(v.get(), note);
  if (n == 0) throw Error(Location{file.string(), std::nullopt, name, std::nullopt, Named::dataset}, "variable is " + note + ": expected a numeric vector");
  if (!v->data) throw Error(Location{file.string(), std::nullopt, name, std::nullopt, Named::dataset}, "matio read no data for the variable");
  ChannelData out;
  switch (v->class_type) {
    case MAT_C_DOUBLE: widen<double>(v->data, n, out.values); break;
    case MAT_C_SINGLE: widen<float>(v->data, n, out.values); break;
    case MAT_C_INT8: widen<int8_t>(v->data, n, out.values); break;
    case MAT_C_UINT8: widen<uint8_t>(v->data, n, out.values); break;
    case MAT_C_INT16: widen<int16_t>(v->data, n, out.values); break;
    case MAT_C_UINT16: widen<uint16_t>(v->data, n, out.values); break;
    case MAT_C_INT32: widen<int32_t>(v->data, n, out.values); break;
    case MAT_C_UINT32: widen<uint32_t>(v->data, n, out.values); break;
    case MAT_C_INT64: widen<int64_t>(v->data, n, out.values); break;
    default: widen<uint64_t>(v->data, n, out.values); break;
  }
  return out;
}

}  // namespace

namespace {
// Only a file whose content is of the kind reaches its library (matio reads anything else as a
// MAT v4 file, with whatever sizes its bytes claim).
void check_kind(const fs::path& file, BinaryKind kind) {
  if (binary_kind(file) != kind)
    throw Error(Location{file.string()}, std::string("not ") + (kind == BinaryKind::hdf5 ? "an HDF5 file (no HDF5 signature)"
                                                                                        : "a MAT-file (no 'MATLAB 5.0 / 7.3 MAT-file' header)"));
}
}  // namespace

namespace {

// HDF5 1.10.8 and matio are not memory-safe on damaged files (fuzzing found a heap-buffer
// overflow in HDF5's attribute decoding, reached through matio's v7.3 reader). A lab file is
// therefore read in a child process: a library that crashes there becomes uicfit's error naming
// the file, never a crash of uicfit. The child returns its result through a pipe as bytes:
// 'E' + message for an Error, 'D' + payload otherwise.
std::string in_child(const fs::path& file, const std::function<std::string()>& work) {
  int fd[2];
  if (::pipe(fd) != 0) throw Error(Location{file.string()}, std::string("cannot create a pipe: ") + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd[0]), ::close(fd[1]);
    throw Error(Location{file.string()}, std::string("cannot fork the reader: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fd[0]);
    std::string out;
    try {
      out = "D" + work();
    } catch (const Error& e) {
      out = std::string("E") + e.what();
    } catch (const std::exception& e) {
      out = std::string("E") + file.string() + ": " + e.what();
    }
    for (size_t done = 0; done < out.size();) {
      const ssize_t w = ::write(fd[1], out.data() + done, out.size() - done);
      if (w <= 0) ::_exit(3);
      done += static_cast<size_t>(w);
    }
    ::_exit(0);
  }
  ::close(fd[1]);
  std::string got;
  char buf[65536];
  for (ssize_t r; (r = ::read(fd[0], buf, sizeof buf)) != 0;) {
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) break;
    got.append(buf, static_cast<size_t>(r));
  }
  ::close(fd[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || got.empty()) {
    const std::string how = WIFSIGNALED(status) ? "with signal " + std::to_string(WTERMSIG(status))
                                                : "with status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    throw Error(Location{file.string()}, "the HDF5 / MAT library failed reading the file (its reader ended " + how +
                                             "): the file is damaged or not what its header says");
  }
  if (got[0] == 'E') throw Error(got.substr(1));
  return got.substr(1);
}

void put_u64(std::string& s, uint64_t v) { s.append(reinterpret_cast<const char*>(&v), 8); }
void put_str(std::string& s, const std::string& v) { put_u64(s, v.size()), s += v; }
struct Reader {
  const std::string& s;
  size_t at = 0;
  uint64_t u64() {
    uint64_t v;
    std::memcpy(&v, s.data() + at, 8);
    at += 8;
    return v;
  }
  std::string str() {
    const size_t n = u64();
    std::string v = s.substr(at, n);
    at += n;
    return v;
  }
};

}  // namespace

std::vector<ChannelInfo> list_channels(const fs::path& file, BinaryKind kind) {
  check_kind(file, kind);
  const std::string bytes = in_child(file, [&] {
    std::string s;
    const auto v = kind == BinaryKind::hdf5 ? list_hdf5(file) : list_mat(file);
    put_u64(s, v.size());
    for (const auto& c : v) put_str(s, c.name), put_u64(s, c.length), put_str(s, c.unit), put_str(s, c.note);
    return s;
  });
  Reader r{bytes};
  std::vector<ChannelInfo> out(r.u64());
  for (auto& c : out) c.name = r.str(), c.length = r.u64(), c.unit = r.str(), c.note = r.str();
  return out;
}

std::vector<ChannelData> read_channels(const fs::path& file, BinaryKind kind, const std::vector<std::string>& names) {
  check_kind(file, kind);
  const std::string bytes = in_child(file, [&] {
    std::string s;
    for (const auto& name : names) {
      const ChannelData d = kind == BinaryKind::hdf5 ? read_hdf5(file, name) : read_mat(file, name);
      put_str(s, d.unit);
      put_u64(s, d.values.size());
      s.append(reinterpret_cast<const char*>(d.values.data()), d.values.size() * sizeof(double));
    }
    return s;
  });
  Reader r{bytes};
  std::vector<ChannelData> out(names.size());
  for (auto& d : out) {
    d.unit = r.str();
    d.values.resize(r.u64());
    std::memcpy(d.values.data(), bytes.data() + r.at, d.values.size() * sizeof(double));
    r.at += d.values.size() * sizeof(double);
  }
  return out;
}

ChannelData read_channel(const fs::path& file, BinaryKind kind, const std::string& name) {
  return std::move(read_channels(file, kind, {name}).front());
}

}  // namespace uicfit::io
