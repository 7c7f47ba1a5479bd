// Tables into HDF5 groups: one dataset per column, (rows[, components]) shaped, with the row
// kind and column shapes as attributes so that a reader can rebuild the table.
#pragma once

#include <hdf5.h>

#include <string>

#include "granpipe/table.hpp"

namespace granpipe {

void write_table(hid_t loc, const std::string& group_path, const Table& t);

}  // namespace granpipe
