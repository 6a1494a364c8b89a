// The C++ package: `cmake --install` into a scratch prefix, then a small project outside uicfit
// (tests/package) finds it with find_package(uicfit 0.1), links uicfit::uicfit, simulates a
// decay, fits it and recovers the link within 2 %.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "test_util.hpp"

namespace uicfit::test {
namespace {

int run(const std::string& cmd, const std::filesystem::path& log) {
  const int rc = std::system((cmd + " > '" + log.string() + "' 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(Package, AnInstalledUicfitBuildsAndRunsAConsumer) {
  const auto dir = scratch_dir("package");
  const std::string cmake = UICFIT_CMAKE, prefix = (dir / "prefix").string(), build = (dir / "build").string();
  ASSERT_EQ(run(cmake + " --install '" + UICFIT_BUILD_DIR + "' --prefix '" + prefix + "'", dir / "install.log"), 0)
      << slurp(dir / "install.log");
  for (const char* f : {"bin/uicfit", "include/uicfit/fit/fit.hpp", "include/uicfit/version.hpp", "lib/cmake/uicfit/uicfitConfig.cmake",
                        "lib/cmake/uicfit/uicfitConfigVersion.cmake", "lib/libuicfit.a"})
    EXPECT_TRUE(std::filesystem::exists(dir / "prefix" / f)) << f;
  EXPECT_FALSE(std::filesystem::exists(dir / "prefix/include/uicfit/cli")) << "the CLI's headers are not part of the API";
  ASSERT_EQ(run(cmake + " -S '" + (source_dir() / "tests/package").string() + "' -B '" + build + "' -DCMAKE_PREFIX_PATH='" + prefix +
                    "' -DCMAKE_BUILD_TYPE=Release",
                dir / "configure.log"),
            0)
      << slurp(dir / "configure.log");
  ASSERT_EQ(run(cmake + " --build '" + build + "' -j2", dir / "build.log"), 0) << slurp(dir / "build.log");
  EXPECT_EQ(run("'" + build + "/consumer' '" + dir.string() + "'", dir / "run.log"), 0) << slurp(dir / "run.log");
  EXPECT_NE(slurp(dir / "run.log").find("T0 "), std::string::npos) << slurp(dir / "run.log");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace uicfit::test
