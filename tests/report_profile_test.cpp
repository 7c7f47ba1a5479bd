// A report profile's errors name the file, line and column, and what was expected; the
// paper's profile reads whole.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "granpipe/error.hpp"
#include "report/report_profile.hpp"

namespace fs = std::filesystem;
using granpipe::report::load_profile;

namespace {

std::string error_of(const std::string& text) {
  const fs::path p =
      fs::temp_directory_path() / ("granpipe_profile_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(p) << text;
  try {
    load_profile(p);
  } catch (const granpipe::PipelineError& e) {
    fs::remove(p);
    return std::string(e.what()).substr(p.string().size());
  }
  fs::remove(p);
  return "(no error)";
}

}  // namespace

TEST(ReportProfile, ThePapersProfileReadsWhole) {
  const auto r = load_profile(fs::path(GRANPIPE_SOURCE_DIR) / "examples/paper/report_profile.yaml");
  EXPECT_EQ(r.figures.size(), 11u);
  EXPECT_EQ(r.numbers.size(), 20u);  // the paper's 17, the decile ratio's two parts, the area share
  EXPECT_EQ(r.strain.component, 1);
  EXPECT_TRUE(r.strain.negate);
  EXPECT_EQ(r.figures[0].stem, "fig01_stress_strain");
  ASSERT_EQ(r.figures[0].panels.size(), 1u);
  const auto& l = r.figures[0].panels[0].lines.at(0);
  EXPECT_EQ(l.y.text(), "stress.scalars.contact_stress.yy");
  EXPECT_TRUE(l.relative_to_first);
  ASSERT_TRUE(l.divide_by_first);
  EXPECT_EQ(l.divide_by_first->component, "mean_diagonal");
  EXPECT_EQ(r.figures[6].panels.size(), 2u);  // Fig. 7: normal and tangential
}

TEST(ReportProfile, ErrorsNameTheLineAndWhatWasExpected) {
  EXPECT_EQ(error_of("title: t\nfigurs: []\n"),
            ":2:1: unknown key 'figurs' in the profile (did you mean 'figures'?); expected one "
            "of: title, text, strain, numbers, numbers_text, reference_sets, figures");
  EXPECT_EQ(error_of("text: t\n"), ":1:1: missing required key 'title'");
  EXPECT_EQ(error_of("title: t\nfigures:\n  - {name: a, kind: series, lines: [{y: stress.p}]}\n"),
            ":3:41: figures[0].lines[0].y: 'stress.p' is not NODE.TABLE.COLUMN or "
            "NODE.TABLE.COLUMN.COMPONENT");
  EXPECT_EQ(error_of("title: t\nfigures:\n  - {name: a, kind: pie, value: a.b.c}\n"),
            ":3:21: figures[0].kind: 'pie' is not one of series, curve, bars, histogram, "
            "particle_map, cell_map");
  EXPECT_EQ(error_of("title: t\nfigures:\n  - {name: a, kind: curve, at: soon, value: a.b.c}\n"),
            ":3:32: figures[0].at (first, middle, last or a strain) must be a number (got "
            "'soon')");
  EXPECT_EQ(error_of("title: t\nfigures:\n  - {name: a, kind: series}\n"),
            ":3:5: figures[0]: give 'lines' (or 'value' for a map or histogram)");
  EXPECT_EQ(error_of("title: t\nnumbers:\n  - {quantity: q, theirs: '1', value: a.b.c, at: "
                     "[first, middle, last]}\n"),
            ":3:50: numbers[0].at: one frame, or two (shown as a → b)");
  EXPECT_EQ(error_of("title: t\nfigures:\n  - {name: a, kind: series, value: a.b.c}\n  - {name: "
                     "a, kind: series, value: a.b.c}\n"),
            ":4:12: figures[1]: the name 'a' is used twice");
  EXPECT_EQ(error_of("title: [\n"), ":2:1: YAML syntax error: end of sequence flow not found");
}
