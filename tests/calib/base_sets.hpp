#pragma once
// The critical-speed study of a bundled base set (params/hbbills311-SET.toml) with the default
// settings of `uicfit wagon critical-speed` (on 2 threads, the table from the cache).
#include <string>

#include "test_util.hpp"
#include "wagon/running.hpp"

namespace uicfit::test {

inline wagon::CriticalSpeedResult critical_speed_of_set(const std::string& set) {
  const auto P = wagon::Parameters::read(source_dir() / "params" / ("hbbills311-" + set + ".toml"));
  const wagon::FreightWagon w(P);
  const auto rs = wagon::running_settings(P.values(), wagon::contact_table_for(P.values(), {}, contact::contact_cache_dir(), 2));
  wagon::CriticalSpeedSettings cs;
  cs.threads = 2;
  return wagon::critical_speed(w, rs, cs);
}

}  // namespace uicfit::test
