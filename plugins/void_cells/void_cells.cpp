#include "void_cells.hpp"

#include <granpipe/graph.hpp>
#include <granpipe/ports.hpp>
#include <granpipe/stats.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace granpipe::plugins {

MeasureSpec VoidCells::spec() {
  MeasureSpec s;
  s.id = "void_cells";
  s.version = "1.0.0";
  s.author = "granpipe";
  s.summary = "Void cells (2D): faces of the particle graph, valence m^i, area, centroid";
  s.doc =
      "The faces of the planar particle graph, traced from the rotation system (each "
      "particle's edges sorted by angle); in a periodic cell the graph lives on the torus and "
      "branch vectors use the image each contact joins. A face is a void cell when its walk "
      "closes without wrapping the cell and encloses a positive area; the outer face of a "
      "non-periodic cluster (negative area), faces that wrap a periodic axis and zero-area "
      "walks around trees are counted but left out. Valence m^i = edges on the walk (an edge "
      "walked twice counts twice). Cells and their vertices share one schema with "
      "delaunay_cells.";
  s.params = stats::bootstrap_params();
  s.inputs = {
      {"particles", RowKind::kParticle, {ports::position()}, "the frame's particles"},
      ports::graph(true),
  };
  s.outputs = {
      {"cells",
       RowKind::kCell,
       {{"valence", DType::kInt32, Shape::kScalar, "", "m^i, vertices (= edges) on the walk"},
        {"area", DType::kFloat64, Shape::kScalar, "length^2", "A^i (positive: walked ccw)"},
        {"centroid", DType::kFloat64, Shape::kVector, "length",
         "area centroid, wrapped into the cell"},
        {"first", DType::kInt64, Shape::kScalar, "", "the cell's first row in `vertices`"}},
       "one row per void cell"},
      {"vertices",
       RowKind::kVertex,
       {{"cell", DType::kInt64, Shape::kScalar, "", "row in `cells`"},
        {"particle", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"image", DType::kInt32, Shape::kVector, "",
         "periodic image of the particle that is this corner, relative to the stored "
         "positions: the corner is at x + h image, in one unwrapped copy of the cell"},
        {"edge", DType::kInt64, Shape::kScalar, "", "graph row from this corner to the next"}},
       "the corners of each cell counter-clockwise, cells in order (CSR)"},
      {"scalars",
       RowKind::kFrame,
       {{"cells", DType::kFloat64, Shape::kScalar, "", "void cells"},
        {"m_mean", DType::kFloat64, Shape::kScalar, "", "Mean(m^i)"},
        {"m_std", DType::kFloat64, Shape::kScalar, "", "Std(m^i), population"},
        {"m_cov", DType::kFloat64, Shape::kScalar, "1", "Cov(m^i) = Std/Mean"},
        {"area_sum", DType::kFloat64, Shape::kScalar, "length^2", "sum of A^i"},
        {"area_fraction", DType::kFloat64, Shape::kScalar, "1",
         "area_sum / cell area (1 when the graph tiles a periodic cell)"},
        {"faces", DType::kFloat64, Shape::kScalar, "", "faces traced, cells or not"},
        {"outer", DType::kFloat64, Shape::kScalar, "",
         "closed faces of negative area: outer boundaries of clusters"},
        {"wrapping", DType::kFloat64, Shape::kScalar, "", "faces that wrap a periodic axis"},
        {"degenerate", DType::kFloat64, Shape::kScalar, "",
         "closed faces of zero area (walks around a tree)"},
        {"euler", DType::kFloat64, Shape::kScalar, "",
         "V - E + F of the graph (0 for a single cellular embedding on the torus)"}},
       "per-frame statistics"},
      {"histogram",
       RowKind::kBin,
       {{"m", DType::kInt32, Shape::kScalar, "", "valence"},
        {"count", DType::kInt64, Shape::kScalar, "", "void cells with that valence"}},
       "histogram of m^i"},
  };
  s.figures = {
      {"valence",
       FigureKind::kSeries,
       "scalars",
       {"m_mean", "m_cov"},
       "strain",
       "Void-cell valence: Mean(mⁱ) and Cov(mⁱ)"},
      {"valence_hist", FigureKind::kHistogram, "cells", {"valence"}, "", "Void-cell valence mⁱ"},
      {"map", FigureKind::kCellMap, "cells", {"valence"}, "", "Void cells coloured by valence mⁱ"},
  };
  s.polygons = {{"cells", "vertices"}};
  // The bootstrap's intervals, blocks by cell centroid.
  for (auto& c : stats::interval_columns({"m_mean", "m_std"}, ""))
    s.outputs[2].columns.push_back(std::move(c));
  for (auto& c : stats::interval_columns({"m_cov"})) s.outputs[2].columns.push_back(std::move(c));
  return s;
}

VoidCells::VoidCells(const ParamValues& params)
    : bootstrap_(stats::BootstrapSettings::from(params)) {}

void VoidCells::compute(const FrameInfo& frame, const InputTables& inputs, OutputTables& outputs) {
  if (frame.dim != 2)
    throw InputError(
        "void_cells: void cells are faces of a planar graph and exist in 2D only "
        "(this frame is " +
        std::to_string(frame.dim) + "D); use delaunay_cells for 3D space cells");
  using V = Eigen::Vector2d;
  const Table& particles = inputs.get("particles");
  const std::size_t n = particles.rows();
  const GraphView g(inputs.get("graph"), n);
  const auto x = particles.column("position").values<double>();
  const auto E = static_cast<std::int64_t>(g.edges());

  // The rotation system: each particle's edges sorted counter-clockwise by angle.
  // Scratch in LargeVectors, freed when the frame's cells are done: their buffers serve the
  // nodes after this one, and this node again on the next frame.
  LargeVector<double> angle;
  LargeVector<std::int64_t> sorted, slot;
  angle.resize(E);
  sorted.resize(E);
  slot.resize(E);
  for (std::int64_t e = 0; e < E; ++e) {
    const V l = g.branch<2>(e, x, frame.cell);
    if (!(l.squaredNorm() > 0.0))
      throw InputError("void_cells: graph edge " + std::to_string(e) + " (particle rows " +
                       std::to_string(g.src(e)) + " -> " + std::to_string(g.dst(e)) +
                       ") has a zero branch vector: no direction to order it by");
    angle[e] = std::atan2(l[1], l[0]);
    sorted[e] = e;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const auto first = sorted.begin() + g.begin(k), last = sorted.begin() + g.end(k);
    std::sort(first, last, [&](std::int64_t a, std::int64_t b) {
      return angle[a] < angle[b] || (angle[a] == angle[b] && a < b);
    });
    for (auto it = first; it != last; ++it) slot[*it] = it - sorted.begin();
  }
  LargeVector<double>().swap(angle);

  // Each directed edge's reverse: the other edge of the same contact.
  LargeVector<std::int64_t> rev, walk;
  rev.assign(E, -1);
  {
    // Bucket the edges by contact (ids are rows of the contact table: dense, non-negative).
    std::int64_t max_id = -1;
    for (std::int64_t e = 0; e < E; ++e) {
      if (g.contact(e) < 0)
        throw InputError("void_cells: graph edge " + std::to_string(e) + " names contact " +
                         std::to_string(g.contact(e)));
      max_id = std::max(max_id, g.contact(e));
    }
    auto& first_of = walk;  // scratch: the first edge seen of each contact, -1 if none
    first_of.assign(static_cast<std::size_t>(max_id + 1), -1);
    for (std::int64_t e = 0; e < E; ++e) {
      std::int64_t& f = first_of[g.contact(e)];
      if (f == -1) {
        f = e;
      } else if (f >= 0 && rev[f] < 0) {
        rev[f] = e;
        rev[e] = f;
      } else {
        f = -2;  // a third edge: reported below
      }
    }
    for (std::int64_t e = 0; e < E; ++e)
      if (rev[e] < 0 || first_of[g.contact(e)] == -2)
        throw InputError("void_cells: contact " + std::to_string(g.contact(e)) +
                         " does not appear as exactly two directed graph edges");
  }

  // Trace every face: from edge u->v, continue with the edge before v->u in v's
  // counter-clockwise order, which keeps the face on the left (interior faces ccw).
  LargeVector<std::uint8_t> seen(static_cast<std::size_t>(E), 0);
  LargeVector<std::int32_t> valence;
  LargeVector<double> areas;
  LargeVector<V> centroids;
  LargeVector<std::int64_t> first;
  LargeVector<std::int64_t> v_particle, v_edge;
  LargeVector<Eigen::Vector2i> v_image;
  // Each directed edge is a corner of one face at most: reserved, so that the lists do not
  // hold an old and a new buffer while they grow.
  v_particle.reserve(static_cast<std::size_t>(E));
  v_edge.reserve(static_cast<std::size_t>(E));
  v_image.reserve(static_cast<std::size_t>(E));
  std::int64_t faces = 0, outer = 0, wrapping = 0, degenerate = 0;
  for (std::int64_t e0 = 0; e0 < E; ++e0) {
    if (seen[e0]) continue;
    ++faces;
    walk.clear();
    Eigen::Vector2i image = Eigen::Vector2i::Zero();  // of the current corner, from the first
    V p = V::Zero();                                  // the corner, from the first corner
    double twice_area = 0.0, perimeter = 0.0;
    V moment = V::Zero();
    const std::size_t vstart = v_particle.size();
    for (std::int64_t e = e0;;) {
      seen[e] = 1;
      walk.push_back(e);
      v_particle.push_back(g.src(e));
      v_image.push_back(image);
      v_edge.push_back(e);
      const V l = g.branch<2>(e, x, frame.cell);
      const V q = p + l;
      const double cross = p[0] * q[1] - p[1] * q[0];
      twice_area += cross;
      moment += cross * (p + q);
      perimeter += l.norm();
      image += g.shift<2>(e);
      p = q;
      const std::int64_t r = rev[e];
      const std::int64_t v = g.src(r);
      const std::int64_t at = slot[r] - g.begin(v);
      const std::int64_t deg = g.end(v) - g.begin(v);
      e = sorted[g.begin(v) + (at + deg - 1) % deg];
      if (e == e0) break;
    }
    const double area = 0.5 * twice_area;
    const bool closed = image.isZero();
    // A walk around a tree encloses nothing; rounding leaves |area| near eps * perimeter^2.
    const bool flat = std::abs(area) <= 1e-12 * perimeter * perimeter;
    if (!closed || flat || area < 0.0) {
      wrapping += !closed;
      degenerate += closed && flat;
      outer += closed && !flat && area < 0.0;
      v_particle.resize(vstart);
      v_image.resize(vstart);
      v_edge.resize(vstart);
      continue;
    }
    V c = moment / (3.0 * twice_area);
    const std::int64_t p0 = v_particle[vstart];
    c += Eigen::Map<const V>(x.data() + p0 * 2);
    frame.cell.wrap<2>(c);
    valence.push_back(static_cast<std::int32_t>(walk.size()));
    areas.push_back(area);
    centroids.push_back(c);
    first.push_back(static_cast<std::int64_t>(vstart));
  }

  // The walk's scratch is freed before the output columns are made, which its buffers serve.
  for (auto* v : {&sorted, &slot, &rev, &walk}) LargeVector<std::int64_t>().swap(*v);
  LargeVector<std::uint8_t>().swap(seen);

  // Outputs.
  const std::size_t cells = valence.size();
  Table ct(RowKind::kCell, cells, 2);
  auto o_val = ct.add_values<std::int32_t>("valence");
  auto o_area = ct.add_values<double>("area");
  auto o_cen = ct.add_values<double>("centroid", Shape::kVector);
  auto o_first = ct.add_values<std::int64_t>("first");
  stats::RunningStats m;
  const stats::BlockBootstrap boot(bootstrap_, frame.cell, 2, n, frame.index);
  stats::BlockedMoments m_blocks;
  double area_sum = 0.0;
  for (std::size_t i = 0; i < cells; ++i) {
    o_val[i] = valence[i];
    o_area[i] = areas[i];
    o_cen[2 * i] = centroids[i][0];
    o_cen[2 * i + 1] = centroids[i][1];
    o_first[i] = first[i];
    m.add(valence[i]);
    m_blocks.add(valence[i], boot.block_of(centroids[i].data()));
    area_sum += areas[i];
  }
  // The vertex columns one at a time, each corner list freed once copied: at 10⁶ disks each
  // is 35 MB, and the lists and all four columns at once were the frame's peak.
  const std::size_t corners = v_particle.size();
  Table vt(RowKind::kVertex, corners, 2);
  auto o_cell = vt.add_values<std::int64_t>("cell");
  for (std::size_t i = 0; i < cells; ++i)
    for (std::int64_t r = first[i]; r < first[i] + valence[i]; ++r)
      o_cell[r] = static_cast<std::int64_t>(i);
  auto o_part = vt.add_values<std::int64_t>("particle");
  std::copy(v_particle.begin(), v_particle.end(), o_part.begin());
  LargeVector<std::int64_t>().swap(v_particle);
  auto o_img = vt.add_raw("image", DType::kInt32, Shape::kVector, 2).values<std::int32_t>();
  for (std::size_t r = 0; r < corners; ++r) {
    o_img[2 * r] = v_image[r][0];
    o_img[2 * r + 1] = v_image[r][1];
  }
  LargeVector<Eigen::Vector2i>().swap(v_image);
  auto o_edge = vt.add_values<std::int64_t>("edge");
  std::copy(v_edge.begin(), v_edge.end(), o_edge.begin());
  LargeVector<std::int64_t>().swap(v_edge);
  std::int64_t vertices_on_graph = 0;
  for (std::size_t k = 0; k < n; ++k) vertices_on_graph += g.degree(k) > 0;
  const double cell_area = frame.cell.volume();
  outputs.set("cells", std::move(ct));
  outputs.set("vertices", std::move(vt));
  std::vector<std::pair<std::string, double>> scalars = {
      {"cells", static_cast<double>(cells)},
      {"m_mean", m.mean()},
      {"m_std", m.std()},
      {"m_cov", m.cov()},
      {"area_sum", area_sum},
      {"area_fraction", area_sum / cell_area},
      {"faces", static_cast<double>(faces)},
      {"outer", static_cast<double>(outer)},
      {"wrapping", static_cast<double>(wrapping)},
      {"degenerate", static_cast<double>(degenerate)},
      {"euler", static_cast<double>(vertices_on_graph) - static_cast<double>(E) / 2.0 +
                    static_cast<double>(faces)},
  };
  if (boot.on()) {
    const auto i = boot.intervals(m_blocks);
    stats::append_interval(scalars, "m_mean", i.mean);
    stats::append_interval(scalars, "m_std", i.std);
    stats::append_interval(scalars, "m_cov", i.cov);
  }
  outputs.set("scalars", make_frame_scalars(scalars));
  const auto counts = stats::integer_histogram(valence);
  const std::size_t bins = cells > 0 ? counts.size() : 0;
  Table ht(RowKind::kBin, bins, 2);
  auto hm = ht.add_values<std::int32_t>("m");
  auto hc = ht.add_values<std::int64_t>("count");
  for (std::size_t b = 0; b < bins; ++b) {
    hm[b] = static_cast<std::int32_t>(b);
    hc[b] = counts[b];
  }
  outputs.set("histogram", std::move(ht));
}

}  // namespace granpipe::plugins
