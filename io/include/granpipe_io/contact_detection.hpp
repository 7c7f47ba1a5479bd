// Contacts from geometry, for trajectories that carry none: pairs with
// r_i + r_j - |x_j + h s - x_i| > -tolerance, found with a cell list in fractional
// coordinates (periodic and triclinic cells, tiny cells included), never all pairs.
#pragma once

#include "granpipe/frame.hpp"

namespace granpipe::io {

/// @param particles  needs `radius` and `position`
/// @param tolerance  absolute gap still counted as a contact (length units; >= 0 catches
///                   contacts that low-precision dumps round open)
/// @return a contact table (i, j, shift, overlap) with i < j, or i == j through an image;
///         shift is relative to the positions as stored (wrapped or not).
/// @throws InputError when a column is missing or a radius is negative.
Table detect_contacts(const Table& particles, const Cell& cell, double tolerance);

}  // namespace granpipe::io
