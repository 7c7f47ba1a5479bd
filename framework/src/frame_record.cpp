#include "frame_record.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <optional>

#include "xxh64.hpp"

namespace granpipe {

namespace fs = std::filesystem;

namespace {
// Version 2 added each node's build and failure, version 3 the whole FrameInfo (cell, rates,
// mean field: a reduction fed from a record on --resume or on the root of an MPI run sees
// what it saw when the frame was computed, and the assembly writes the cell and strain),
// version 4 the frame's read time and each node's cost, version 5 the XXH64 checksum in place
// of FNV-1a and, after the nodes, the time the record took to write. An older record is not a
// complete one for --resume, so that frame is computed again.
constexpr char kMagic[8] = {'G', 'P', 'F', 'R', 'A', 'M', 'E', '5'};
constexpr char kEnd[8] = {'G', 'P', 'F', 'R', 'E', 'N', 'D', '1'};
constexpr std::size_t kTrailer = 16;  // kEnd and the checksum of everything before it

// Records are streamed: small fields through a buffer, a column's bytes straight between its
// memory and the file. A record is as large as the frame's outputs (about 900 MB at 10⁶
// particles); building it in one string first cost a copy, the string's page faults and up to
// twice its size in memory as it grew.
constexpr std::size_t kBuffer = 1 << 20;
constexpr std::size_t kDirect = 1 << 16;  // pieces this large skip the buffer

std::string errno_text() {
  return std::strerror(errno);
}

class RecordWriter {
 public:
  explicit RecordWriter(const fs::path& file)
      : file_(file), fd_(::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)) {
    if (fd_ < 0) throw FileIOError(file.string(), "cannot create frame record: " + errno_text());
    buf_.reserve(kBuffer);
  }
  RecordWriter(const RecordWriter&) = delete;
  RecordWriter& operator=(const RecordWriter&) = delete;
  ~RecordWriter() {
    if (fd_ >= 0) ::close(fd_);
  }

  void bytes(const void* p, std::size_t n) {
    if (n == 0) return;  // (p may be null then)
    if (n >= kDirect) {
      flush();
      emit(p, n);
      return;
    }
    buf_.append(static_cast<const char*>(p), n);
    if (buf_.size() >= kBuffer) flush();
  }
  template <class T>
  void put(T v) {
    bytes(&v, sizeof v);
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
    bytes(v.data(), v.size());
  }
  /// Writes out what the buffer holds.
  void flush() {
    if (buf_.empty()) return;
    emit(buf_.data(), buf_.size());
    buf_.clear();
  }
  /// The trailer, then the file closed.
  void finish() {
    flush();
    const std::uint64_t sum = hash_.digest();
    write_all(kEnd, sizeof kEnd);
    write_all(&sum, sizeof sum);
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0)
      throw FileIOError(file_.string(), "cannot write frame record: " + errno_text());
  }

 private:
  void emit(const void* p, std::size_t n) {
    hash_.update(p, n);
    write_all(p, n);
  }
  void write_all(const void* p, std::size_t n) {
    auto c = static_cast<const char*>(p);
    while (n > 0) {
      const ssize_t w = ::write(fd_, c, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0)
        throw FileIOError(file_.string(),
                          "cannot write frame record (disk full?): " + errno_text());
      c += w;
      n -= static_cast<std::size_t>(w);
    }
  }

  fs::path file_;
  int fd_;
  std::string buf_;
  Xxh64 hash_;
};

// Reads while checking: every length is bounded by the bytes left before the trailer before
// anything is allocated for it, so a damaged length fails as truncation, and the checksum,
// known only at the end, rejects any other damage before a record is returned.
class RecordReader {
 public:
  explicit RecordReader(const fs::path& file)
      : file_(file), fd_(::open(file.c_str(), O_RDONLY | O_CLOEXEC)) {
    if (fd_ < 0) throw FileIOError(file.string(), "cannot read finished frame: " + errno_text());
    struct stat st {};
    const bool stated = ::fstat(fd_, &st) == 0;
    const std::string why = stated ? "" : "cannot read finished frame: " + errno_text();
    size_ = stated ? static_cast<std::size_t>(st.st_size) : 0;
    if (!stated || size_ < sizeof kMagic + kTrailer) {
      ::close(fd_);  // no destructor runs for a constructor that throws
      throw FileIOError(file.string(), stated ? "not a granpipe frame record" : why);
    }
    body_ = size_ - kTrailer;
    buf_.resize(kBuffer);
  }
  RecordReader(const RecordReader&) = delete;
  RecordReader& operator=(const RecordReader&) = delete;
  ~RecordReader() { ::close(fd_); }

  std::size_t at() const { return at_; }
  std::size_t left() const { return body_ - at_; }
  [[noreturn]] void damaged(const std::string& what) const {
    throw FileIOError(file_.string(),
                      "damaged frame record: " + what + " at byte " + std::to_string(at_));
  }
  void need(std::size_t n) const {
    if (left() < n)
      throw FileIOError(file_.string(), "truncated frame record at byte " + std::to_string(at_));
  }
  void bytes(void* dst, std::size_t n) {
    need(n);
    if (n == 0) return;  // (dst may be null then)
    auto d = static_cast<char*>(dst);
    const std::size_t from_buf = std::min(n, have_ - used_);
    std::memcpy(d, buf_.data() + used_, from_buf);
    hash_.update(d, from_buf);
    used_ += from_buf;
    at_ += from_buf;
    d += from_buf;
    n -= from_buf;
    if (n >= kDirect) {  // a column: straight into its memory
      read_all(d, n);
      hash_.update(d, n);
      at_ += n;
      return;
    }
    if (n > 0) {
      refill();
      bytes(d, n);
    }
  }
  template <class T>
  T get() {
    T v;
    bytes(&v, sizeof v);
    return v;
  }
  std::string str() {
    const auto n = get<std::uint32_t>();
    need(n);
    std::string v(n, '\0');
    bytes(v.data(), n);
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
  /// The record ends here: its trailer matches what was read.
  void finish() {
    if (left() != 0)
      throw FileIOError(file_.string(), "damaged frame record: " + std::to_string(left()) +
                                            " bytes after its last node");
    const std::uint64_t sum = hash_.digest();
    char trailer[kTrailer];
    const std::size_t from_buf = std::min(kTrailer, have_ - used_);
    std::memcpy(trailer, buf_.data() + used_, from_buf);
    read_all(trailer + from_buf, kTrailer - from_buf);
    std::uint64_t stored;
    std::memcpy(&stored, trailer + 8, 8);
    if (std::memcmp(trailer, kEnd, 8) != 0 || stored != sum)
      throw FileIOError(file_.string(), "damaged frame record (checksum mismatch)");
  }

 private:
  // The buffer never reads into the trailer: finish() takes it from the file's end.
  void refill() {
    const std::size_t want = std::min(buf_.size(), body_ - at_);
    used_ = 0;
    have_ = 0;
    read_all(buf_.data(), want);
    have_ = want;
  }
  void read_all(char* d, std::size_t n) {
    while (n > 0) {
      const ssize_t r = ::read(fd_, d, n);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) throw FileIOError(file_.string(), "cannot read finished frame: " + errno_text());
      if (r == 0)
        throw FileIOError(file_.string(), "truncated frame record (the file shrank while read)");
      d += r;
      n -= static_cast<std::size_t>(r);
    }
  }

  fs::path file_;
  int fd_;
  std::size_t size_ = 0, body_ = 0, at_ = 0;
  std::vector<char> buf_;
  std::size_t have_ = 0, used_ = 0;
  Xxh64 hash_;
};

bool valid_dtype(std::int32_t v) {
  return v >= 0 && v <= static_cast<std::int32_t>(DType::kUInt8);
}
bool valid_shape(std::int32_t v) {
  return v >= 0 && v <= static_cast<std::int32_t>(Shape::kAxial);
}
}  // namespace

const NodeRecord* FrameRecordData::find(const std::string& node) const {
  for (const auto& n : nodes)
    if (n.node == node) return &n;
  return nullptr;
}

struct FrameRecordWriter::Impl {
  RecordWriter w;
  std::size_t nodes_left;
  double seconds = 0;
  Impl(const fs::path& file, std::size_t nodes) : w(file), nodes_left(nodes) {}
};

namespace {
// Times what it wraps into `seconds` (the writer's own share of a frame).
template <class F>
void timed(double& seconds, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

FrameRecordWriter::FrameRecordWriter(const fs::path& file, std::int64_t position,
                                     const FrameInfo& info, std::span<const std::int64_t> ids,
                                     double read_seconds, std::size_t nodes) {
  double seconds = 0;
  timed(seconds, [&] {
    impl_ = std::make_unique<Impl>(file, nodes);
    RecordWriter& w = impl_->w;
    w.bytes(kMagic, 8);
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
    w.bytes(ids.data(), ids.size_bytes());
    w.put(read_seconds);
    w.put<std::uint32_t>(static_cast<std::uint32_t>(nodes));
  });
  impl_->seconds = seconds;
}

FrameRecordWriter::~FrameRecordWriter() = default;

void FrameRecordWriter::node(const NodeRecordView& n) {
  if (impl_->nodes_left == 0) throw InternalError("frame record: more nodes than announced");
  --impl_->nodes_left;
  timed(impl_->seconds, [&] {
    RecordWriter& w = impl_->w;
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
        w.bytes(c.data(), c.size_bytes());
      }
    }
  });
}

void FrameRecordWriter::finish() {
  if (impl_->nodes_left != 0)
    throw InternalError("frame record: " + std::to_string(impl_->nodes_left) +
                        " announced node(s) not written");
  timed(impl_->seconds, [&] { impl_->w.flush(); });  // all but the time and the trailer
  timed(impl_->seconds, [&] {
    impl_->w.put(impl_->seconds);
    impl_->w.finish();
  });
}

double FrameRecordWriter::seconds() const {
  return impl_->seconds;
}

void write_frame_record(const fs::path& file, std::int64_t position, const FrameInfo& info,
                        std::span<const std::int64_t> ids, double read_seconds,
                        const std::vector<NodeRecordView>& nodes) {
  FrameRecordWriter w(file, position, info, ids, read_seconds, nodes.size());
  for (const NodeRecordView& n : nodes) w.node(n);
  w.finish();
}

FrameRecordData read_frame_record(const fs::path& file) {
  RecordReader r(file);
  char magic[8];
  r.bytes(magic, 8);
  if (std::memcmp(magic, kMagic, 8) != 0)
    throw FileIOError(file.string(), "not a granpipe frame record (or one of another version)");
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
    r.damaged(e.what());
  }
  d.info.cell_velocity_gradient = r.opt_mat();
  d.info.rates = static_cast<RateSource>(r.get<std::uint8_t>());
  d.info.rate_steps = r.get<std::int64_t>();
  d.info.mean_velocity_gradient = r.opt_mat();
  d.info.mean_field = static_cast<MeanFieldSource>(r.get<std::uint8_t>());
  const auto nid = r.get<std::uint64_t>();
  if (nid > r.left() / sizeof(std::int64_t))
    throw FileIOError(file.string(), "truncated frame record at byte " + std::to_string(r.at()));
  d.ids.resize(nid);
  r.bytes(d.ids.data(), nid * sizeof(std::int64_t));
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
      const auto kind = r.get<std::int32_t>();
      if (kind < 0 || kind > kLastRowKind) r.damaged("row kind " + std::to_string(kind));
      const auto dim = r.get<std::int32_t>();
      const auto rows = r.get<std::uint64_t>();
      Table table(static_cast<RowKind>(kind), rows, dim);
      const auto nc = r.get<std::uint32_t>();
      for (std::uint32_t c = 0; c < nc; ++c) {
        const std::string cname = r.str();
        const auto dtype = r.get<std::int32_t>();
        const auto shape = r.get<std::int32_t>();
        const auto comps = r.get<std::int32_t>();
        const auto nbytes = r.get<std::uint64_t>();
        if (!valid_dtype(dtype) || !valid_shape(shape) || comps < 0)
          r.damaged("column '" + cname + "' of type " + std::to_string(dtype) + ", shape " +
                    std::to_string(shape) + ", " + std::to_string(comps) + " components");
        r.need(nbytes);  // before anything is allocated for it
        const std::size_t row_bytes =
            static_cast<std::size_t>(comps) * dtype_size(static_cast<DType>(dtype));
        if (row_bytes ? nbytes != rows * row_bytes || rows > nbytes / row_bytes : nbytes != 0)
          throw FileIOError(file.string(), "frame record: column '" + cname + "' has " +
                                               std::to_string(nbytes) + " bytes, expected " +
                                               std::to_string(rows) + " rows of " +
                                               std::to_string(row_bytes));
        Column& col = table.add_uninitialized(cname, static_cast<DType>(dtype),
                                              static_cast<Shape>(shape), comps);
        r.bytes(col.data(), nbytes);
      }
      nr.tables.set(port, std::move(table));
    }
  }
  d.write_seconds = r.get<double>();
  r.finish();
  return d;
}

}  // namespace granpipe
