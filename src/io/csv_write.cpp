#include "io/csv_write.hpp"

#include "common/param_spec.hpp"
#include "io/text_file.hpp"

namespace uicfit::io {

std::string format_rig_trace(const RigTrace& tr) {
  std::string s = "t,x,v,F,f,phase\n";
  s.reserve(tr.t.size() * 80);
  for (size_t i = 0; i < tr.t.size(); ++i) {
    s += format_double(tr.t[i]) + "," + format_double(tr.x[i]) + "," + format_double(tr.v[i]) + "," +
         format_double(tr.F[i]) + "," + format_double(tr.f[i]) + "," + to_string(tr.phase[i]) + "\n";
  }
  return s;
}

void write_rig_trace(const std::filesystem::path& path, const RigTrace& tr) {
  write_file_atomic(path, format_rig_trace(tr));
}

}  // namespace uicfit::io
