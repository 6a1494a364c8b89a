#pragma once
// Channels of binary lab files: HDF5 (datasets by their path inside the file, the unit from a
// "unit" or "units" attribute when the writer left one) and MATLAB .mat files, v5 and v7.3
// (variables by name; column or row vectors). Values come out as written (no unit conversion:
// that happens where the sidecar's units are applied). The libraries read in a child process
// (they are not memory-safe on damaged files): a crash there is an Error naming the file. Call
// these before starting threads (fork copies the calling thread only).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace uicfit::io {

enum class BinaryKind { hdf5, mat };
const char* to_string(BinaryKind k);  // "hdf5", "mat"

// From the file's first bytes (not the extension): the HDF5 signature, or a MAT-file's text
// header ("MATLAB 5.0 MAT-file", v7.3 being HDF5 behind a MAT header). nullopt: neither.
std::optional<BinaryKind> binary_kind(const std::filesystem::path& file);

struct ChannelInfo {
  std::string name;  // HDF5: the dataset's path ("/rig/x"); MAT: the variable's name
  size_t length = 0; // samples (0: not a numeric vector)
  std::string unit;  // from the dataset's unit attribute ("" when none; MAT files carry none)
  std::string note;  // why it is not a vector, when it is not
};

// Every dataset / variable of the file with its length: the sidecar writer picks channels from
// these. Errors (Error) name the file and what the library said.
std::vector<ChannelInfo> list_channels(const std::filesystem::path& file, BinaryKind kind);

struct ChannelData {
  std::vector<double> values;
  std::string unit;  // as ChannelInfo::unit
};
// One channel as doubles. A missing channel, a matrix that is not a vector, a non-numeric class
// or an unreadable file is an Error naming the file and the channel.
ChannelData read_channel(const std::filesystem::path& file, BinaryKind kind, const std::string& name);
// Several channels in one reading (one child process), in the order of `names`.
std::vector<ChannelData> read_channels(const std::filesystem::path& file, BinaryKind kind, const std::vector<std::string>& names);

}  // namespace uicfit::io
