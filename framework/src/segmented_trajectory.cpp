#include "segmented_trajectory.hpp"

#include <cstdio>
#include <map>

#include "granpipe/error.hpp"
#include "granpipe_io/h5md_reader.hpp"

namespace fs = std::filesystem;

namespace granpipe {

namespace {

// The DEM's numbers are reduced (a consistent set with no unit): H5MD's units module says lj.
const io::H5mdWriterOptions kWriterOptions{"granpipe", "granpipe simulate", "", "lj"};

/// The sealed segments of `dir`, by the index of their first frame.
std::map<std::int64_t, fs::path> sealed_segments(const fs::path& dir) {
  std::map<std::int64_t, fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    long long first = -1;
    char tail[8] = {};
    if (std::sscanf(name.c_str(), "frames-%lld.%7s", &first, tail) == 2 &&
        std::string(tail) == "h5" && first >= 0)
      out[first] = e.path();
  }
  return out;
}

}  // namespace

SegmentedTrajectory::SegmentedTrajectory(fs::path final_path, int dim, bool fresh)
    : final_(std::move(final_path)), dir_(final_.string() + ".parts"), dim_(dim) {
  if (fresh) fs::remove_all(dir_);
  fs::create_directories(dir_);
}

SegmentedTrajectory::~SegmentedTrajectory() = default;

fs::path SegmentedTrajectory::segment_path(std::int64_t first, bool partial) const {
  char name[64];
  std::snprintf(name, sizeof name, "frames-%08lld.h5%s", static_cast<long long>(first),
                partial ? ".partial" : "");
  return dir_ / name;
}

void SegmentedTrajectory::append(const Frame& frame) {
  if (!open_) {
    open_first_ = frames_;
    open_ = std::make_unique<io::H5mdWriter>(segment_path(open_first_, true).string(), dim_,
                                             kWriterOptions);
  }
  open_->append(frame);
  ++frames_;
}

void SegmentedTrajectory::seal() {
  if (!open_) return;
  open_.reset();  // closes the file
  fs::rename(segment_path(open_first_, true), segment_path(open_first_, false));
}

void SegmentedTrajectory::keep_first(std::int64_t frames) {
  open_.reset();
  for (const auto& e : fs::directory_iterator(dir_))
    if (e.path().extension() == ".partial") fs::remove(e.path());
  std::int64_t kept = 0;
  for (const auto& [first, path] : sealed_segments(dir_)) {
    if (first >= frames) {
      fs::remove(path);  // sealed after the checkpoint was taken: it is emitted again
      continue;
    }
    const std::int64_t n = io::H5mdReader(path.string()).info().frames;
    if (first != kept)
      throw FileIOError(path.string(), "segment starts at frame " + std::to_string(first) +
                                           " but the segments before it hold " +
                                           std::to_string(kept));
    kept += n;
  }
  if (kept != frames)
    throw FileIOError(dir_.string(), "the segments hold " + std::to_string(kept) +
                                         " frames; the checkpoint accounts for " +
                                         std::to_string(frames));
  frames_ = frames;
}

std::int64_t SegmentedTrajectory::finish() {
  seal();
  const auto segments = sealed_segments(dir_);
  const fs::path tmp = final_.string() + ".partial";
  if (segments.size() == 1) {
    fs::rename(segments.begin()->second, tmp);
  } else {
    // One frame in memory at a time; every column and the contacts, bit for bit.
    io::H5mdWriter out(tmp.string(), dim_, kWriterOptions);
    io::ColumnRequest all;
    all.all = true;
    for (const auto& [first, path] : segments) {
      io::H5mdReader in(path.string());
      for (std::int64_t k = 0; k < in.info().frames; ++k) out.append(in.read(k, all));
    }
  }
  if (segments.empty()) io::H5mdWriter(tmp.string(), dim_, kWriterOptions);  // no frames
  fs::rename(tmp, final_);
  fs::remove_all(dir_);
  return frames_;
}

}  // namespace granpipe
