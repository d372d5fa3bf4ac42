// The HTML report's tables (issue 21): every row as many cells as its header whatever the cell
// text holds (escaped pipes, in a code span too, markup characters), the text escaped,
// every table in its scroll box, a contents list of the headings, and no raw JSON from Format.
#include "validation/report.h"

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>


namespace panoptes::validation {
namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t i = s.find(what); i != std::string::npos; i = s.find(what, i + what.size())) ++n;
  return n;
}

TEST(Report, TablesAreWellFormedWhateverTheirCellsHold) {
  report::Html html("t");
  html.Heading("Stage");
  html.Markdown({"## IMU", "| quantity | error |", "|---|---|", "| accel scale (\\|g\\| fit, full model) | 0.1 % |",
                 "| `a\\|b` code | x < y & z |", "| plain | 3 |"});
  const std::string path = (std::filesystem::temp_directory_path() / "panoptes_report_test.html").string();
  html.Write(path);
  const std::string out = Slurp(path);
  const std::regex row("<tr>(.*?)</tr>");
  int rows = 0;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), row); it != std::sregex_iterator(); ++it, ++rows) {
    const std::string r = (*it)[1];
    EXPECT_EQ(Count(r, "<td") + Count(r, "<th>"), 2) << r;
  }
  EXPECT_EQ(rows, 4);
  EXPECT_NE(out.find("<td>accel scale (|g| fit, full model)</td>"), std::string::npos) << out;
  EXPECT_NE(out.find("<td>`a|b` code</td>"), std::string::npos);
  EXPECT_NE(out.find("<td>x &lt; y &amp; z</td>"), std::string::npos);
  EXPECT_EQ(Count(out, "<div class=\"table\"><table>"), Count(out, "<table>"));
  EXPECT_NE(out.find("<a href=\"#s2\">IMU</a>"), std::string::npos) << "the contents link each heading";
  EXPECT_NE(out.find("<h3 id=\"s2\">IMU</h3>"), std::string::npos);
}

TEST(Report, FormatNeverGivesRawJson) {
  EXPECT_EQ(report::Format(nlohmann::json{{"sigma_px", 0.25}, {"views", 20}}), "sigma_px = 0.25; views = 20");
  EXPECT_EQ(report::Format(nlohmann::json::array({1.5, 2})), "[1.5, 2]");
  EXPECT_EQ(report::Format(nlohmann::json{{"a", {{"b", 1}}}}), "a = b = 1");
  EXPECT_EQ(report::Format(nlohmann::json(true)), "yes");
  EXPECT_EQ(report::Format(nlohmann::json()), "null");
}

}  // namespace
}  // namespace panoptes::validation
