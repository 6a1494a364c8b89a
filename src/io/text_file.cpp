#include "io/text_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/error.hpp"

namespace uicfit::io {
namespace fs = std::filesystem;

namespace {

long line_of(const std::string& s, size_t pos) {
  long line = 1;
  for (size_t i = 0; i < pos; ++i)
    if (s[i] == '\n') ++line;
  return line;
}

// Length of the UTF-8 sequence starting at s[i], or 0 if it is malformed.
size_t utf8_sequence_length(const std::string& s, size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  size_t n;
  if (b < 0x80) return 1;
  if (b >= 0xC2 && b <= 0xDF) n = 2;
  else if (b >= 0xE0 && b <= 0xEF) n = 3;
  else if (b >= 0xF0 && b <= 0xF4) n = 4;
  else return 0;
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k)
    if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return 0;
  return n;
}

}  // namespace

size_t first_invalid_utf8(const std::string& s) {
  for (size_t i = 0; i < s.size();) {
    const size_t n = utf8_sequence_length(s, i);
    if (n == 0) return i;
    i += n;
  }
  return std::string::npos;
}

std::string read_text_file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(Location{path.string()}, std::string("cannot open file: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string read_text_file(const fs::path& path) {
  std::string s = read_text_file_bytes(path);
  for (size_t i = 0; i < s.size();) {
    if (s[i] == '\0')
      throw Error(Location{path.string(), line_of(s, i)},
                  "binary data (NUL byte at offset " + std::to_string(i) +
                      "): expected a UTF-8 text file");
    const size_t n = utf8_sequence_length(s, i);
    if (n == 0)
      throw Error(Location{path.string(), line_of(s, i)},
                  "invalid UTF-8 byte at offset " + std::to_string(i) +
                      ": expected a UTF-8 text file");
    i += n;
  }
  return s;
}

void write_file_atomic(const fs::path& path, const std::string& content) {
  write_file_atomic(path, content, AtomicWriteFault{});
}

void write_file_atomic(const fs::path& path, const std::string& content,
                       const AtomicWriteFault& fault) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(Location{dir.string()}, "cannot create folder: " + ec.message());
  std::string tmpl = (dir / ("." + path.filename().string() + ".tmp.XXXXXX")).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw Error(Location{path.string()}, std::string("cannot create temporary file: ") + std::strerror(errno));
  auto fail = [&](const std::string& why) {
    ::close(fd);
    ::unlink(tmpl.c_str());
    throw Error(Location{path.string()}, why);
  };
  size_t limit = content.size();
  if (fault.fail_after_bytes >= 0) limit = std::min(limit, static_cast<size_t>(fault.fail_after_bytes));
  for (size_t done = 0; done < limit;) {
    const ssize_t w = ::write(fd, content.data() + done, limit - done);
    if (w < 0) fail(std::string("write failed: ") + std::strerror(errno));
    done += static_cast<size_t>(w);
  }
  if (limit < content.size()) fail("write failed (simulated fault)");
  if (::fsync(fd) != 0) fail(std::string("fsync failed: ") + std::strerror(errno));
  ::fchmod(fd, 0644);
  if (::close(fd) != 0) {
    ::unlink(tmpl.c_str());
    throw Error(Location{path.string()}, std::string("close failed: ") + std::strerror(errno));
  }
  if (::rename(tmpl.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmpl.c_str());
    throw Error(Location{path.string()}, std::string("rename failed: ") + std::strerror(e));
  }
}

std::string sha256_hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &len, EVP_sha256(), nullptr) != 1)
    throw Error("SHA-256 computation failed (OpenSSL EVP_Digest)");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < len; ++i) {
    out.push_back(hex[md[i] >> 4]);
    out.push_back(hex[md[i] & 0xf]);
  }
  return out;
}

std::string sha256_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(Location{path.string()}, "cannot open file for hashing");
  std::ostringstream ss;
  ss << in.rdbuf();
  return sha256_hex(ss.str());
}

}  // namespace uicfit::io
