#pragma once
#include <filesystem>
#include <string>

namespace uicfit::io {

// Reads a whole text file. Rejects (with file and line) a file that cannot be opened, holds a
// NUL byte (binary) or is not valid UTF-8, so that no parser ever sees such bytes.
std::string read_text_file(const std::filesystem::path& path);
// Offset of the first byte that is not part of a valid UTF-8 sequence, npos when all are.
size_t first_invalid_utf8(const std::string& s);

// The file's bytes as they are (for readers that decode dialects themselves, io/dialect.hpp).
std::string read_text_file_bytes(const std::filesystem::path& path);

// Writes `content` atomically: a temporary file in the same folder, flushed, then renamed over
// the target. An interrupted or failing write never leaves a half-written target; the old file
// stays intact until the new one is complete.
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

// Test hook: the writer fails after this many bytes of the temporary file (simulated crash).
struct AtomicWriteFault {
  long fail_after_bytes = -1;  // -1: no fault
};
void write_file_atomic(const std::filesystem::path& path, const std::string& content,
                       const AtomicWriteFault& fault);

// Hex SHA-256 of a file's bytes, for provenance.
std::string sha256_file(const std::filesystem::path& path);
std::string sha256_hex(const std::string& bytes);

}  // namespace uicfit::io
