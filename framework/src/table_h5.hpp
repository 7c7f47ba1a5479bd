// Tables to and from HDF5 groups: one dataset per column, (rows[, components]) shaped, with
// the row kind and column shapes as attributes so that any table reads back losslessly.
#pragma once

#include <hdf5.h>

#include <string>

#include "granpipe/table.hpp"

namespace granpipe {

void write_table(hid_t loc, const std::string& group_path, const Table& t);
Table read_table(hid_t loc, const std::string& group_path);
RowKind row_kind_from_name(const std::string& s);

}  // namespace granpipe
