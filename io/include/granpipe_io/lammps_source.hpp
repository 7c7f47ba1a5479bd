// Reading LAMMPS and LIGGGHTS text dumps (dump custom / dump atom, dump local contacts).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "granpipe_io/source.hpp"

namespace granpipe::io {

/// How a contact dump's columns become granpipe's contact columns. Each entry is a dump
/// column name; a vector is a list (one per component); "a+b" sums columns.
struct ContactColumns {
  std::string id1, id2;
  std::vector<std::string> force;  ///< empty: no force
  std::string force_on = "id1";    ///< the listed force acts on id1 (LAMMPS pair/local) or id2
  std::vector<std::string> point;
  std::string overlap;
  /// LIGGGHTS's periodicity flag (1 when the pair meets through a periodic boundary): when
  /// given, the image resolved from geometry is checked against it.
  std::string periodic;
};

/// The columns of a LIGGGHTS `compute pair/gran/local KEYWORDS` dumped whole
/// (`dump local ... c_ID[1] ... c_ID[N]`). LIGGGHTS writes its values in one fixed order
/// whatever order the keywords are given in (checked with Debian's LIGGGHTS 3.8.0): pos (6),
/// vel (6), id (3: id1 id2 periodic), force (3), force_normal (3), force_tangential (3),
/// torque (3), history (3 for tangential history; "history:N" for other models),
/// contactArea (1), delta (1), contactPoint (3). `force` is the force on id1.
/// @param prefix  the dump's column name before "[k]", e.g. "c_cp"
/// @throws InputError for an unknown keyword.
ContactColumns liggghts_contact_columns(const std::vector<std::string>& keywords,
                                        const std::string& prefix, std::size_t& columns);

struct LammpsSourceOptions {
  std::string format = "lammps";      ///< "lammps" or "liggghts"
  std::vector<std::string> atoms;     ///< files, globs or LAMMPS '*' patterns; ordered by timestep
  std::vector<std::string> contacts;  ///< dump local files (same forms), joined by timestep
  int dimension = 0;                  ///< 2, 3, or 0 = detect from the first frame
  double timestep = 0.0;              ///< time per step; 0 = unknown (time is then the step)
  std::string velocity = "total";     ///< "total" or "peculiar" (affine part added back)
  /// "velocity" (the velocity columns) or "finite_difference" (positions of frame pairs
  /// rate_interval steps apart; only frames with such a partner are source frames)
  std::string rates = "velocity";
  std::int64_t rate_interval = 100;
  /// finite_difference: "start" (positions and cell of the pair's first frame, first-order
  /// in the interval) or "mid" (of its middle, second-order; exact for affine motion).
  std::string rate_geometry = "start";
  std::map<std::string, std::vector<std::string>> columns;  ///< granpipe name -> dump column(s)
  bool has_contact_columns = false;
  ContactColumns contact_columns;
  /// LIGGGHTS: the keywords of the compute pair/gran/local whose columns the contact dump
  /// holds (instead of contact_columns); see liggghts_contact_columns.
  std::vector<std::string> contact_keywords;
  double contact_tolerance = 0.0;  ///< for contacts detected from geometry, x mean diameter
  bool detect_contacts = true;     ///< detect contacts when no contact dump is given
  /// A step that does not come after the one before it (a dump appended after a restart
  /// from an earlier step): "refuse" (an error naming file, step and byte) or "keep_later"
  /// (the earlier copies of the repeated steps are dropped, with a warning).
  std::string repeated_steps = "refuse";
  std::string base_dir;            ///< relative paths resolve against it
};

/// @throws FileIOError / InputError naming the file, frame, line and what was expected.
std::unique_ptr<TrajectorySource> open_lammps(const LammpsSourceOptions& options);

}  // namespace granpipe::io
