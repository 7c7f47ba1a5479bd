// libFuzzer target for the H5MD reader. HDF5's byte-level parser is libhdf5's, not ours, so
// the bytes drive a generator instead: a well-formed HDF5 file whose H5MD content is
// arbitrary (which elements exist; their ranks, extents and dtypes; step lists short, long,
// unsorted, scalar with an offset, or missing; box attributes; NaN, inf, 1e300, negative
// radii, duplicate and -1 ids, contacts naming absent ids; time-independent elements).
// Opening it and reading every frame, with and without contacts, must either succeed or
// throw granpipe::Error: never crash, hang or misbehave under ASan/UBSan.
//   build: see tests/fuzz/CMakeLists.txt (clang, -DGRANPIPE_FUZZ=ON)
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "granpipe/error.hpp"
#include "granpipe_io/h5md_reader.hpp"

namespace {

struct Generator {
  FuzzedDataProvider& in;
  hid_t file;
  int T, N, M, d;

  double value() {
    switch (in.ConsumeIntegralInRange<int>(0, 11)) {
      case 0:
        return std::numeric_limits<double>::quiet_NaN();
      case 1:
        return std::numeric_limits<double>::infinity();
      case 2:
        return -std::numeric_limits<double>::infinity();
      case 3:
        return 1e300;
      case 4:
        return -1;
      case 5:
        return 0;
      case 6:
        return 1e-300;
      default:
        return in.ConsumeFloatingPointInRange<double>(-10, 10);
    }
  }
  /// The extents an element should have, perturbed now and then (a dimension or the rank).
  std::vector<hsize_t> dims(std::vector<hsize_t> want) {
    if (in.ConsumeIntegralInRange<int>(0, 9) == 0) {
      if (want.size() > 1 && in.ConsumeBool())
        want.pop_back();
      else
        want.push_back(in.ConsumeIntegralInRange<hsize_t>(0, 4));
    }
    for (auto& e : want)
      if (in.ConsumeIntegralInRange<int>(0, 7) == 0) e = in.ConsumeIntegralInRange<hsize_t>(0, 5);
    return want;
  }
  void attr_int(hid_t obj, const char* name, std::vector<std::int32_t> v) {
    const hsize_t n = v.size();
    const hid_t sp = H5Screate_simple(1, &n, nullptr);
    const hid_t a = H5Acreate2(obj, name, H5T_NATIVE_INT32, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT32, v.data());
    H5Aclose(a);
    H5Sclose(sp);
  }
  /// A dataset of `dims` filled by `fill`, stored as one of the types a file may use.
  void dataset(hid_t loc, const char* name, const std::vector<hsize_t>& dims, bool integer,
               const std::function<double(std::size_t)>& fill) {
    std::size_t count = 1;
    for (auto e : dims) count *= e;
    std::vector<double> v(count);
    for (std::size_t k = 0; k < count; ++k) v[k] = fill(k);
    static const hid_t types[] = {H5T_NATIVE_DOUBLE, H5T_NATIVE_FLOAT, H5T_NATIVE_INT64,
                                  H5T_NATIVE_INT32, H5T_NATIVE_UINT8};
    hid_t stored = integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
    if (in.ConsumeIntegralInRange<int>(0, 5) == 0) stored = types[in.ConsumeIntegralInRange(0, 4)];
    const hid_t sp = dims.empty()
                         ? H5Screate(H5S_SCALAR)
                         : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t ds = H5Dcreate2(loc, name, stored, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (ds >= 0) {
      if (count > 0) {
        // Through double: HDF5 converts (and clips NaN and inf to an integer type's range).
        const hid_t plist = H5Pcreate(H5P_DATASET_XFER);
        H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, plist, v.data());
        H5Pclose(plist);
      }
      H5Dclose(ds);
    }
    H5Sclose(sp);
  }
  /// An H5MD time-dependent element {step, time, value} (or now and then a plain dataset:
  /// time-independent), at `path` below the file's root.
  void element(const std::string& path, std::vector<hsize_t> value_dims, bool integer,
               const std::function<double(std::size_t)>& fill) {
    if (in.ConsumeIntegralInRange<int>(0, 9) == 0) return;  // absent
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    if (in.ConsumeIntegralInRange<int>(0, 11) == 0) {  // time-independent
      value_dims.erase(value_dims.begin());
      const std::string parent = path.substr(0, path.rfind('/'));
      const hid_t g = H5Gcreate2(file, (parent + "/.tmp").c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
      if (g >= 0) H5Gclose(g);
      H5Ldelete(file, (parent + "/.tmp").c_str(), H5P_DEFAULT);
      const hid_t loc = H5Gopen2(file, parent.c_str(), H5P_DEFAULT);
      if (loc >= 0) {
        dataset(loc, path.substr(path.rfind('/') + 1).c_str(), dims(value_dims), integer, fill);
        H5Gclose(loc);
      }
      H5Pclose(lcpl);
      return;
    }
    const hid_t g = H5Gcreate2(file, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    if (g < 0) return;
    dataset(g, "value", dims(value_dims), integer, fill);
    switch (in.ConsumeIntegralInRange<int>(0, 7)) {
      case 0:  // no step
        break;
      case 1: {  // H5MD 1.1 fixed interval: a scalar step with an offset attribute
        const hid_t sp = H5Screate(H5S_SCALAR);
        const hid_t ds =
            H5Dcreate2(g, "step", H5T_NATIVE_INT64, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        const std::int64_t every = in.ConsumeIntegralInRange<std::int64_t>(-2, 200);
        H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &every);
        const hid_t a = H5Acreate2(ds, "offset", H5T_NATIVE_INT64, sp, H5P_DEFAULT, H5P_DEFAULT);
        const std::int64_t offset = in.ConsumeIntegralInRange<std::int64_t>(-5, 5);
        H5Awrite(a, H5T_NATIVE_INT64, &offset);
        H5Aclose(a);
        H5Dclose(ds);
        H5Sclose(sp);
        break;
      }
      case 2:  // arbitrary steps
        dataset(g, "step", dims({static_cast<hsize_t>(T)}), true,
                [&](std::size_t) { return in.ConsumeIntegralInRange<int>(-3, 400); });
        break;
      default:  // 0, 100, 200, ... as written
        dataset(g, "step", {static_cast<hsize_t>(T)}, true,
                [](std::size_t k) { return 100.0 * static_cast<double>(k); });
    }
    if (in.ConsumeBool())
      dataset(g, "time", dims({static_cast<hsize_t>(T)}), false,
              [&](std::size_t k) { return in.ConsumeBool() ? 0.5 * k : value(); });
    H5Gclose(g);
  }
  double id(std::size_t k) {
    switch (in.ConsumeIntegralInRange<int>(0, 9)) {
      case 0:
        return -1;  // an empty slot
      case 1:
        return in.ConsumeIntegralInRange<int>(-3, N + 3);  // duplicates, strangers
      default:
        return static_cast<double>(k % static_cast<std::size_t>(std::max(N, 1)));
    }
  }
  void write() {
    const hsize_t t = T, n = N, m = M, dd = d;
    {
      const hid_t h = H5Gcreate2(file, "h5md", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (in.ConsumeIntegralInRange<int>(0, 9)) attr_int(h, "version", {1, 1});
      H5Gclose(h);
    }
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    const hid_t box = H5Gcreate2(file, "particles/all/box", lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    if (in.ConsumeIntegralInRange<int>(0, 9))
      attr_int(box, "dimension",
               {in.ConsumeIntegralInRange<int>(0, 5) ? d : in.ConsumeIntegralInRange<int>(0, 4)});
    if (in.ConsumeIntegralInRange<int>(0, 9)) {
      const hid_t st = H5Tcopy(H5T_C_S1);
      H5Tset_size(st, 9);
      const hsize_t nb =
          in.ConsumeIntegralInRange<int>(0, 5) ? dd : in.ConsumeIntegralInRange(0, 4);
      std::string buf;
      for (hsize_t k = 0; k < nb; ++k) {
        std::string s = in.ConsumeBool() ? "periodic" : (in.ConsumeBool() ? "none" : "bogus");
        s.resize(9, '\0');
        buf += s;
      }
      const hid_t sp = H5Screate_simple(1, &nb, nullptr);
      const hid_t a = H5Acreate2(box, "boundary", st, sp, H5P_DEFAULT, H5P_DEFAULT);
      if (nb) H5Awrite(a, st, buf.data());
      H5Aclose(a);
      H5Sclose(sp);
      H5Tclose(st);
    }
    H5Gclose(box);
    auto diag = [&](std::size_t k) {  // mostly a sensible box, now and then anything
      const std::size_t r = (k / dd) % dd, c = k % dd;
      if (in.ConsumeIntegralInRange<int>(0, 7) == 0) return value();
      return r == c ? 10.0 : 0.0;
    };
    element("particles/all/box/edges", {t, dd, dd}, false, diag);
    element("particles/all/box/offset", {t, dd}, false, [&](std::size_t) { return value(); });
    element("particles/all/id", {t, n}, true, [&](std::size_t k) { return id(n ? k % n : 0); });
    auto coordinate = [&](std::size_t) {
      return in.ConsumeIntegralInRange<int>(0, 5) ? in.ConsumeFloatingPointInRange<double>(0, 10)
                                                  : value();
    };
    element("particles/all/position", {t, n, dd}, false, coordinate);
    element("particles/all/velocity", {t, n, dd}, false, [&](std::size_t) { return value(); });
    element("particles/all/force", {t, n, dd}, false, [&](std::size_t) { return value(); });
    element("particles/all/radius", {t, n}, false,
            [&](std::size_t) { return in.ConsumeIntegralInRange<int>(0, 3) ? 0.5 : value(); });
    element("particles/all/angular_velocity",
            d == 2 ? std::vector<hsize_t>{t, n} : std::vector<hsize_t>{t, n, 3}, false,
            [&](std::size_t) { return value(); });
    element("connectivity/contacts", {t, m, 2}, true, [&](std::size_t k) { return id(k); });
    element("connectivity/contacts_shift", {t, m, dd}, true,
            [&](std::size_t) { return in.ConsumeIntegralInRange<int>(-2, 2); });
    element("connectivity/contacts_force", {t, m, dd}, false, [&](std::size_t) { return value(); });
    element("observables/cell_velocity_gradient", {t, dd, dd}, false,
            [&](std::size_t) { return value(); });
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // In memory-backed /dev/shm where there is one: a file per input is the cost of the target.
  static const std::string path =
      std::string(access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp") + "/fuzz_h5md_" +
      std::to_string(getpid()) + ".h5";
  static const bool quiet = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)quiet;
  FuzzedDataProvider in(data, size);
  {
    const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0) return 0;
    Generator g{in,
                f,
                in.ConsumeIntegralInRange<int>(1, 4),
                in.ConsumeIntegralInRange<int>(0, 12),
                in.ConsumeIntegralInRange<int>(0, 12),
                in.ConsumeBool() ? 2 : 3};
    g.write();
    H5Fclose(f);
  }
  try {
    granpipe::io::H5mdReader reader(path);
    granpipe::io::ColumnRequest with_contacts;
    with_contacts.contacts = true;
    for (std::int64_t k = 0; k < std::min<std::int64_t>(reader.info().frames, 8); ++k) {
      try {
        reader.read_info(k);
        reader.read(k, {});
        reader.read(k, with_contacts);
      } catch (const granpipe::Error&) {
      }
    }
  } catch (const granpipe::Error&) {
  }
  return 0;
}
