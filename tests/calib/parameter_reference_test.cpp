// The guide against what it documents: the parameter-file reference is the declarations' own
// text, every relative link and figure of the manual exists, and the README stays a front page.
#include <gtest/gtest.h>

#include <regex>
#include <sstream>

#include "calib/parameter_reference.hpp"
#include "io/param_file.hpp"
#include "io/rig_params.hpp"
#include "test_util.hpp"
#include "wagon/parameters.hpp"

namespace uicfit {
namespace {

TEST(ParameterReference, TheCommittedPageIsTheDeclarations) {
  const std::string page = test::slurp(test::source_dir() / "docs" / "parameters.md");
  EXPECT_EQ(page, calib::parameter_reference_markdown())
      << "docs/parameters.md differs from the declarations: run `uicfit params > docs/parameters.md`";
}

// Every key of both schemas appears in its section's table with its unit and default, as the
// reader declares them (a second walk over the schema, independent of the page's layout code).
TEST(ParameterReference, EveryDeclaredKeyIsListedUnderItsSection) {
  const std::string page = calib::parameter_reference_markdown();
  for (const auto& schema : {wagon::wagon_schema(), rig_schema()}) {
    for (const auto& sec : schema.sections) {
      const auto at = page.find("### `[" + sec.path + "]`");
      ASSERT_NE(at, std::string::npos) << sec.path;
      const auto end = page.find("### ", at + 4);
      const std::string table = page.substr(at, end - at);
      if (!sec.falls_back_to.empty()) {  // one axle box's section: the common section's keys
        EXPECT_NE(table.find("the keys of `[" + sec.falls_back_to + "]`"), std::string::npos) << sec.path;
        continue;
      }
      for (const auto& p : sec.params) {
        const std::string row = "| `" + std::string(p.name) + "` | " + std::string(p.unit) + " | " +
                                format_double(p.default_value) + " | ";
        EXPECT_NE(table.find(row), std::string::npos) << sec.path << "." << p.name;
      }
      for (const auto& c : sec.choices)
        EXPECT_NE(table.find("| `" + std::string(c.name) + "` | choice | \"" + std::string(c.default_value) + "\""),
                  std::string::npos)
            << sec.path << "." << c.name;
    }
  }
}

TEST(Manual, EveryRelativeLinkAndFigureExists) {
  const std::regex link(R"(\]\(([^)#:]+)(#[^)]*)?\))");
  auto pages = test::manual_pages();
  pages.push_back(test::source_dir() / "CHANGELOG.md");
  int links = 0;
  for (const auto& page : pages) {
    const std::string text = test::slurp(page);
    for (auto it = std::sregex_iterator(text.begin(), text.end(), link); it != std::sregex_iterator(); ++it, ++links) {
      const auto target = page.parent_path() / (*it)[1].str();
      EXPECT_TRUE(std::filesystem::exists(target)) << page.filename() << " links " << (*it)[1].str();
    }
  }
  EXPECT_GT(links, 20);
}

TEST(Manual, TheReadmeIsAFrontPageOfAtMost200Lines) {
  std::istringstream in(test::slurp(test::source_dir() / "README.md"));
  int lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_LE(lines, 200);
  // The two commands come first, as the brief asks.
  const std::string readme = test::slurp(test::source_dir() / "README.md");
  EXPECT_EQ(readme.find("bash scripts/demo"), readme.find("```sh\nbash scripts/demo") + 6);
  EXPECT_LT(readme.find("bash scripts/demo"), readme.find("bash scripts/test"));
  EXPECT_LT(readme.find("bash scripts/test"), 400u);
}

}  // namespace
}  // namespace uicfit
