// Draws a Plot (plot_spec.hpp) from a finished run's results through gnuplot: the one
// renderer behind the measures' declared figures and a report profile's figures.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "granpipe_io/source.hpp"
#include "pipeline_graph.hpp"
#include "report/figure_set.hpp"
#include "report/plot_spec.hpp"
#include "report/results_file.hpp"
#include "report/snapshot.hpp"

namespace granpipe::report {

/// The strain that series are drawn against and frames are chosen by: a diagonal component
/// of results.h5's /frames/strain (engineering, since the first frame analysed).
struct StrainAxis {
  int component = -1;   ///< 0 = xx, 1 = yy, 2 = zz; -1: the one that moved most by the last frame
  bool negate = false;  ///< draw -strain (compression to the right)
  std::string label;    ///< the x label; empty: "strain ε_yy since the first frame"
};

/// The strain of each frame as chosen: values (not negated), the component, the x label.
/// A cell that does not deform (or a results file without /frames/strain) gives no values.
struct FrameStrains {
  std::vector<double> values;
  int component = -1;
  std::string label;
  /// The frame nearest `target` among those strained at least half as much; the nearest of
  /// all when none is; without strains, the last frame.
  std::size_t near(double target) const;
};
FrameStrains frame_strains(const ResultsFile& results, const StrainAxis& axis);

struct PlotContext {
  const Dag& dag;
  const ResultsFile& results;
  io::TrajectorySource& source;
  FrameStrains strains;
  bool negate = false;
  /// The frames' particles the maps drew, by position: read from the source once however
  /// many maps show the same frame.
  std::shared_ptr<std::map<std::int64_t, Particles>> particles =
      std::make_shared<std::map<std::int64_t, Particles>>();
};

/// Draws `plot` into `dir` (STEM.gp and STEM.<format>) and fills `figure`; false, with
/// `why`, when the results lack what it reads (a node the pipeline does not have, a table it
/// did not write, a map in 3D). @throws FileIOError when gnuplot fails.
bool render_plot(const Plot& plot, const PlotContext& c, const std::filesystem::path& dir,
                 const std::vector<std::string>& formats, Figure& figure, std::string& why);

/// A frame series' values (one a frame; a component as the reference names it), or empty
/// with `why` when the results lack it.
std::vector<double> series_of(const PlotContext& c, const ValueRef& r, std::string& why);
/// The frame a choice picks, and how a caption names it ("ε_yy = -0.005 (step 4200)").
std::size_t frame_of(const PlotContext& c, const FrameChoice& f);
std::string frame_text(const PlotContext& c, std::size_t k);

/// Histogram bins over the finite values: integers spanning at most 60 values get a bin each;
/// otherwise 30 equal bins over the 0.5th..99.5th percentiles, the values beyond counted in
/// the end bins. Returns the bin edges (size bins + 1).
std::vector<double> histogram_edges(const std::vector<double>& values, bool integers);

}  // namespace granpipe::report
