#include "io/param_file.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>

#include "io/rig_params.hpp"
#include "io/text_file.hpp"
#include "test_util.hpp"

namespace uicfit {
namespace {
namespace fs = std::filesystem;

TEST(ParamFile, RoundTripIsBitExact) {
  const auto sch = rig_schema();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto d = test::scratch_dir("params");
  for (int rep = 0; rep < 200; ++rep) {
    io::ParamFile f;
    f.meta["description"] = "round \"trip\"\ttest";
    f.set("rig", "mass", 1000 + 9000 * u(rng));
    f.set("rig", "x0", (u(rng) - 0.5) * 0.1);
    f.set("link.lateral", "k", std::exp(std::log(1e5) + 2 * u(rng)));
    f.set("link.lateral", "k1", 1e6 * (1 + 3 * u(rng)));
    f.set("link.lateral", "T0", 1000 + 5000 * u(rng));
    f.set("link.lateral", "c", rep == 0 ? 0.0 : 3000 * u(rng));
    io::write_param_file(d / "p.toml", f, sch);
    const io::ParamFile g = io::read_param_file(d / "p.toml", sch);
    ASSERT_EQ(f.meta, g.meta);
    for (const auto& [sec, vals] : f.values)
      for (const auto& [k, v] : vals)
        ASSERT_EQ(std::bit_cast<uint64_t>(v), std::bit_cast<uint64_t>(*g.get(sec, k))) << sec << "." << k;
  }
  fs::remove_all(d);
}

TEST(ParamFile, WrittenFileCarriesUnits) {
  io::ParamFile f;
  f.set("link", "T0", 2500.0);
  const std::string s = io::format_param_file(f, rig_schema());
  EXPECT_NE(s.find("T0 = 2500.0"), std::string::npos) << s;
  EXPECT_NE(s.find("# N, slider limit"), std::string::npos) << s;
}

void expect_read_error(const std::string& text, const std::vector<std::string>& needles) {
  auto d = test::scratch_dir("perr");
  test::write(d / "p.toml", text);
  try {
    io::read_param_file(d / "p.toml", rig_schema());
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const Error& e) {
    for (const auto& n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(ParamFile, UnknownKeysAndTablesAreErrors) {
  expect_read_error("[link]\nk = 1e5\nT_0 = 3000\n", {"p.toml:3", "unknown key 'T_0'", "T0"});
  expect_read_error("[lnk]\nk = 1e5\n", {"p.toml:1", "unknown table [lnk]"});
  expect_read_error("[link.vertical]\nk = 1e5\n", {"unknown table [link.vertical]"});
  expect_read_error("[meta]\nauthor = \"x\"\n", {"unknown key 'author' in [meta]"});
}

TEST(ParamFile, ValuesAreValidated) {
  expect_read_error("[link]\nk = -1e5\n", {"p.toml:2", "'k' = -1e+05 N/m is out of range", "> 0.0"});
  expect_read_error("[rig]\nmass = \"heavy\"\n", {"p.toml:2", "expected a number in kg"});
  expect_read_error("[link]\nc = nan\n", {"p.toml:2", "out of range"});
}

TEST(AtomicWrite, FailureMidwayLeavesTheOldFileIntact) {
  auto d = test::scratch_dir("atomic");
  const fs::path p = d / "out.toml";
  io::write_file_atomic(p, "old complete content\n");
  const std::string big(100000, 'x');
  EXPECT_THROW(io::write_file_atomic(p, big, io::AtomicWriteFault{5000}), Error);
  EXPECT_EQ(test::slurp(p), "old complete content\n");
  // No temporary file is left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++files;
  EXPECT_EQ(files, 1);
  io::write_file_atomic(p, big);
  EXPECT_EQ(test::slurp(p), big);
  fs::remove_all(d);
}

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(io::sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(io::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace uicfit
