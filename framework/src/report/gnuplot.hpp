// Figures drawn by gnuplot (Debian's gnuplot-nox, its pngcairo and svg terminals). Each
// figure is a self-contained script, FIGURE.gp, with its data inline: a reader can rerun or
// restyle it (`gnuplot -e "fmt='svg'" FIGURE.gp`).
#pragma once

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "report/number_text.hpp"

namespace granpipe::report {

/// A gnuplot script under construction.
class GnuplotScript {
 public:
  /// A named data block ($name) of rows; NaN is written as NaN (gnuplot skips it).
  void data(const std::string& name, const std::vector<std::vector<double>>& columns);
  /// One command line.
  GnuplotScript& operator<<(const std::string& line);
  std::string text() const { return body_.str(); }

 private:
  std::ostringstream body_;
};

/// Writes DIR/STEM.gp and renders it to STEM.png and STEM.svg (the formats asked for).
/// @throws FileIOError naming the script and gnuplot's message when it fails, or naming the
/// package when gnuplot is not installed.
void render(const GnuplotScript& script, const std::filesystem::path& dir, const std::string& stem,
            const std::vector<std::string>& formats, int width = 900, int height = 620);

/// A gnuplot string literal: "...", with quotes and backslashes escaped.
std::string gp_string(const std::string& s);

}  // namespace granpipe::report
