#include "frame_record.hpp"

#include <array>
#include <cstring>
#include <optional>

namespace granpipe {

namespace {
// Version 2 added each node's build and failure, version 3 the whole FrameInfo (cell, rates,
// mean field: a reduction fed from a record on --resume or on the root of an MPI run sees
// what it saw when the frame was computed, and the assembly writes the cell and strain),
// version 4 the frame's read time and each node's cost. An older record is not a complete
// one for --resume, so that frame is computed again.
constexpr char kMagic[8] = {'G', 'P', 'F', 'R', 'A', 'M', 'E', '4'};
constexpr char kEnd[8] = {'G', 'P', 'F', 'R', 'E', 'N', 'D', '1'};

std::uint64_t fnv1a(const char* p, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t k = 0; k < n; ++k) {
    h ^= static_cast<unsigned char>(p[k]);
    h *= 1099511628211ull;
  }
  return h;
}

struct Writer {
  std::string s;
  template <class T>
  void put(T v) {
    s.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void mat(const Eigen::Matrix3d& m) {
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) put(m(p, q));
  }
  void opt_mat(const std::optional<Eigen::Matrix3d>& m) {
    put<std::uint8_t>(m ? 1 : 0);
    if (m) mat(*m);
  }
  void str(const std::string& v) {
    put<std::uint32_t>(static_cast<std::uint32_t>(v.size()));
    s += v;
  }
};

struct Reader {
  const std::string& s;
  const std::filesystem::path& file;
  std::size_t at = 0;
  void need(std::size_t n) {
    if (s.size() - at < n)
      throw FileIOError(file.string(), "truncated frame record at byte " + std::to_string(at));
  }
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, s.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  std::string str() {
    const auto n = get<std::uint32_t>();
    need(n);
    std::string v = s.substr(at, n);
    at += n;
    return v;
  }
  Eigen::Matrix3d mat() {
    Eigen::Matrix3d m;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) m(p, q) = get<double>();
    return m;
  }
  std::optional<Eigen::Matrix3d> opt_mat() {
    if (get<std::uint8_t>() == 0) return std::nullopt;
    return mat();
  }
};
}  // namespace

const NodeRecord* FrameRecordData::find(const std::string& node) const {
  for (const auto& n : nodes)
    if (n.node == node) return &n;
  return nullptr;
}

std::string encode_frame_record(std::int64_t position, const FrameInfo& info,
                                std::span<const std::int64_t> ids, double read_seconds,
                                const std::vector<NodeRecordView>& nodes) {
  Writer w;
  w.s.append(kMagic, 8);
  w.put(position);
  w.put(info.index);
  w.put(info.step);
  w.put(info.time);
  w.put<std::int32_t>(info.dim);
  w.put<std::int32_t>(info.cell.dim());
  w.mat(info.cell.h());
  for (int a = 0; a < 3; ++a) w.put(info.cell.origin()[a]);
  for (int a = 0; a < 3; ++a) w.put<std::uint8_t>(info.cell.periodic(a) ? 1 : 0);
  w.opt_mat(info.cell_velocity_gradient);
  w.put<std::uint8_t>(static_cast<std::uint8_t>(info.rates));
  w.put(info.rate_steps);
  w.opt_mat(info.mean_velocity_gradient);
  w.put<std::uint8_t>(static_cast<std::uint8_t>(info.mean_field));
  w.put<std::uint64_t>(ids.size());
  if (!ids.empty()) w.s.append(reinterpret_cast<const char*>(ids.data()), ids.size_bytes());
  w.put(read_seconds);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(nodes.size()));
  for (const NodeRecordView& n : nodes) {
    w.str(n.node);
    w.str(n.build);
    w.str(n.failure);
    w.put(n.cost.seconds);
    w.put(n.cost.peak_bytes);
    std::vector<std::pair<const std::string*, const Table*>> kept;
    if (n.tables)
      for (const auto& port : n.ports)
        if (const Table* t = n.tables->find(port)) kept.emplace_back(&port, t);
    w.put<std::uint32_t>(static_cast<std::uint32_t>(kept.size()));
    for (const auto& [port, t] : kept) {
      w.str(*port);
      w.put<std::int32_t>(static_cast<std::int32_t>(t->row_kind()));
      w.put<std::int32_t>(t->dim());
      w.put<std::uint64_t>(t->rows());
      w.put<std::uint32_t>(static_cast<std::uint32_t>(t->columns().size()));
      for (const auto& c : t->columns()) {
        w.str(c.name());
        w.put<std::int32_t>(static_cast<std::int32_t>(c.dtype()));
        w.put<std::int32_t>(static_cast<std::int32_t>(c.shape()));
        w.put<std::int32_t>(c.components());
        w.put<std::uint64_t>(c.size_bytes());
        w.s.append(static_cast<const char*>(c.data()), c.size_bytes());
      }
    }
  }
  const std::uint64_t sum = fnv1a(w.s.data(), w.s.size());
  w.s.append(kEnd, 8);
  w.put(sum);
  return std::move(w.s);
}

FrameRecordData decode_frame_record(const std::string& bytes, const std::filesystem::path& file) {
  if (bytes.size() < 32 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    throw FileIOError(file.string(), "not a granpipe frame record");
  const std::size_t body = bytes.size() - 16;
  std::uint64_t sum;
  std::memcpy(&sum, bytes.data() + body + 8, 8);
  if (std::memcmp(bytes.data() + body, kEnd, 8) != 0 || fnv1a(bytes.data(), body) != sum)
    throw FileIOError(file.string(), "damaged frame record (checksum mismatch)");
  Reader r{bytes, file, 8};
  FrameRecordData d;
  d.position = r.get<std::int64_t>();
  d.info.index = r.get<std::int64_t>();
  d.info.step = r.get<std::int64_t>();
  d.info.time = r.get<double>();
  d.info.dim = r.get<std::int32_t>();
  const auto cell_dim = r.get<std::int32_t>();
  const Eigen::Matrix3d h = r.mat();
  Eigen::Vector3d origin;
  for (int a = 0; a < 3; ++a) origin[a] = r.get<double>();
  std::array<bool, 3> periodic{};
  for (int a = 0; a < 3; ++a) periodic[a] = r.get<std::uint8_t>() != 0;
  try {  // every stored cell was a valid one (a default Cell included)
    d.info.cell = Cell(cell_dim, h, origin, periodic);
  } catch (const std::exception& e) {
    throw FileIOError(file.string(), std::string("damaged frame record: ") + e.what());
  }
  d.info.cell_velocity_gradient = r.opt_mat();
  d.info.rates = static_cast<RateSource>(r.get<std::uint8_t>());
  d.info.rate_steps = r.get<std::int64_t>();
  d.info.mean_velocity_gradient = r.opt_mat();
  d.info.mean_field = static_cast<MeanFieldSource>(r.get<std::uint8_t>());
  const auto nid = r.get<std::uint64_t>();
  if (nid > (bytes.size() - r.at) / sizeof(std::int64_t))
    throw FileIOError(file.string(), "truncated frame record at byte " + std::to_string(r.at));
  d.ids.resize(nid);
  if (nid) std::memcpy(d.ids.data(), bytes.data() + r.at, nid * sizeof(std::int64_t));
  r.at += nid * sizeof(std::int64_t);
  d.read_seconds = r.get<double>();
  const auto nn = r.get<std::uint32_t>();
  for (std::uint32_t n = 0; n < nn; ++n) {
    NodeRecord& nr = d.nodes.emplace_back();
    nr.node = r.str();
    nr.build = r.str();
    nr.failure = r.str();
    nr.cost.seconds = r.get<double>();
    nr.cost.peak_bytes = r.get<std::int64_t>();
    const auto nt = r.get<std::uint32_t>();
    for (std::uint32_t t = 0; t < nt; ++t) {
      const std::string port = r.str();
      const auto kind = static_cast<RowKind>(r.get<std::int32_t>());
      const auto dim = r.get<std::int32_t>();
      const auto rows = r.get<std::uint64_t>();
      Table table(kind, rows, dim);
      const auto nc = r.get<std::uint32_t>();
      for (std::uint32_t c = 0; c < nc; ++c) {
        const std::string cname = r.str();
        const auto dtype = static_cast<DType>(r.get<std::int32_t>());
        const auto shape = static_cast<Shape>(r.get<std::int32_t>());
        const auto comps = r.get<std::int32_t>();
        const auto nbytes = r.get<std::uint64_t>();
        Column& col = table.add_raw(cname, dtype, shape, comps);
        if (nbytes != col.size_bytes())
          throw FileIOError(file.string(), "frame record: column '" + cname + "' has " +
                                               std::to_string(nbytes) + " bytes, expected " +
                                               std::to_string(col.size_bytes()));
        r.need(nbytes);
        if (nbytes) std::memcpy(col.data(), bytes.data() + r.at, nbytes);
        r.at += nbytes;
      }
      nr.tables.set(port, std::move(table));
    }
  }
  return d;
}

}  // namespace granpipe
