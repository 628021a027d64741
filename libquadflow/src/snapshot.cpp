// Snapshots in HDF5 with an XDMF sidecar. The layout and its reasons are in io/snapshot.hpp.
#include "quadflow/io/snapshot.hpp"

#include "quadflow/version.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace qf {

namespace {

constexpr const char* format_name = "quadflow-snapshot";

// ---- HDF5 plumbing -----------------------------------------------------------------------

/// An HDF5 identifier closed by its own close function when the handle goes, so every
/// path out of a function (exceptions included) releases what it opened.
class H5Handle {
public:
  using Closer = herr_t (*)(hid_t);
  H5Handle() = default;
  H5Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  H5Handle(H5Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  H5Handle& operator=(H5Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, -1);
      close_ = o.close_;
    }
    return *this;
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  ~H5Handle() { reset(); }

  hid_t get() const { return id_; }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }

private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

/// Turns HDF5's automatic error printing off for the lifetime of the guard and restores
/// whatever the program had: our failures surface as one exception, not a stack dump on
/// stderr, and a program that wants HDF5's messages elsewhere keeps them.
class SilenceHdf5Errors {
public:
  SilenceHdf5Errors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  SilenceHdf5Errors(const SilenceHdf5Errors&) = delete;
  SilenceHdf5Errors& operator=(const SilenceHdf5Errors&) = delete;
  ~SilenceHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// The file being read or written, for error messages.
struct Context {
  std::string file;
  std::string verb; // "read_snapshot" or "write_snapshot"

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(verb + ": '" + file + "': " + what);
  }
  H5Handle check(hid_t id, H5Handle::Closer close, const std::string& what) const {
    if (id < 0) fail(what);
    return H5Handle(id, close);
  }
  void check(herr_t status, const std::string& what) const {
    if (status < 0) fail(what);
  }
};

/// A link name for a field or state entry: HDF5 would read '/' as a path and "." as the
/// group itself, so both would write somewhere else than the reader looks.
void check_link_name(const Context& cx, const std::string& kind, const std::string& name) {
  if (name.empty() || name == "." || name.find('/') != std::string::npos)
    cx.fail(kind + " name '" + name + "' cannot be stored (empty, \".\" or containing '/')");
}

/// Dataset creation without modification times (HDF5 stores them by default): the same
/// data make the same file, byte for byte, so that two runs' snapshots compare with cmp.
H5Handle untimed_dataset(const Context& cx) {
  H5Handle dcpl = cx.check(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "cannot create a property list");
  cx.check(H5Pset_obj_track_times(dcpl.get(), false), "cannot turn off the datasets' times");
  return dcpl;
}

H5Handle create_group(const Context& cx, hid_t loc, const std::string& name, bool ordered) {
  H5Handle gcpl = cx.check(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "cannot create a property list");
  cx.check(H5Pset_obj_track_times(gcpl.get(), false), "cannot turn off the times of /" + name);
  if (ordered)
    cx.check(H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
             "cannot track creation order of /" + name);
  return cx.check(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
                  "cannot create group /" + name);
}

H5Handle open_group(const Context& cx, hid_t loc, const std::string& name) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0) cx.fail("missing group /" + name);
  return cx.check(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group /" + name);
}

H5Handle simple_space(const Context& cx, std::initializer_list<hsize_t> dims, const std::string& what) {
  const std::vector<hsize_t> d(dims);
  return cx.check(H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr), H5Sclose,
                  "cannot create the dataspace of " + what);
}

/// A fixed-length string type of exactly s.size() bytes plus the terminator, so the reader
/// gets the exact bytes back (embedded NULs included) from the type's size.
H5Handle string_type(const Context& cx, const std::string& s, const std::string& what) {
  H5Handle t = cx.check(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create the string type of " + what);
  cx.check(H5Tset_size(t.get(), s.size() + 1), "cannot size the string type of " + what);
  cx.check(H5Tset_strpad(t.get(), H5T_STR_NULLTERM), "cannot set the string padding of " + what);
  return t;
}

/// Write a dataset of `dims` from memory of type `mem` (stored as `file_type`).
void write_dataset(const Context& cx, hid_t loc, const std::string& name, hid_t file_type, hid_t mem,
                   std::initializer_list<hsize_t> dims, const void* data, const std::string& what) {
  H5Handle space = simple_space(cx, dims, what);
  H5Handle ds = cx.check(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                    untimed_dataset(cx).get(), H5P_DEFAULT),
                         H5Dclose, "cannot create dataset " + what);
  hsize_t count = 1;
  for (auto d : dims) count *= d;
  if (count > 0)
    cx.check(H5Dwrite(ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "cannot write " + what);
}

void write_scalar_attribute(const Context& cx, hid_t loc, const char* name, hid_t file_type, hid_t mem,
                            const void* value) {
  H5Handle space = cx.check(H5Screate(H5S_SCALAR), H5Sclose, "cannot create a scalar dataspace");
  H5Handle a = cx.check(H5Acreate2(loc, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                        std::string("cannot create attribute ") + name);
  cx.check(H5Awrite(a.get(), mem, value), std::string("cannot write attribute ") + name);
}

void write_int_attribute(const Context& cx, hid_t loc, const char* name, std::int32_t v) {
  write_scalar_attribute(cx, loc, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &v);
}
void write_double_attribute(const Context& cx, hid_t loc, const char* name, double v) {
  write_scalar_attribute(cx, loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
}
void write_string_attribute(const Context& cx, hid_t loc, const char* name, const std::string& v) {
  H5Handle t = string_type(cx, v, std::string("attribute ") + name);
  write_scalar_attribute(cx, loc, name, t.get(), t.get(), v.c_str());
}

/// The string held by an attribute or a scalar dataset (`is_attribute` tells which), fixed-
/// length or variable-length (files touched by other tools may hold either). Attributes
/// are read as C strings; datasets give back exactly the bytes write_snapshot stored.
std::string read_string(const Context& cx, hid_t obj, bool is_attribute, const std::string& what) {
  H5Handle t = cx.check(is_attribute ? H5Aget_type(obj) : H5Dget_type(obj), H5Tclose,
                        "cannot get the type of " + what);
  if (H5Tget_class(t.get()) != H5T_STRING) cx.fail(what + " is not a string");
  auto read = [&](hid_t mem, void* buf) {
    const herr_t s =
        is_attribute ? H5Aread(obj, mem, buf) : H5Dread(obj, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
    cx.check(s, "cannot read " + what);
  };
  const htri_t variable = H5Tis_variable_str(t.get());
  if (variable < 0) cx.fail("cannot inspect the string type of " + what);
  if (variable > 0) {
    H5Handle mem = cx.check(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create a string type");
    cx.check(H5Tset_size(mem.get(), H5T_VARIABLE), "cannot create a string type");
    char* p = nullptr;
    read(mem.get(), &p);
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  const std::size_t size = H5Tget_size(t.get());
  if (size == 0) cx.fail("cannot get the size of " + what);
  std::string buf(size, '\0');
  read(t.get(), buf.data());
  const H5T_str_t pad = H5Tget_strpad(t.get());
  if (pad == H5T_STR_SPACEPAD) {
    buf.erase(buf.find_last_not_of(' ') + 1);
  } else if (is_attribute) {
    // attributes hold names, C strings: other writers may pad them or fill the type exactly
    buf.erase(std::min(buf.find('\0'), buf.size()));
  } else if (pad == H5T_STR_NULLTERM && !buf.empty() && buf.back() == '\0') {
    // a state string as written here: its bytes, embedded NULs included, then the one
    // terminator counted in the type's size
    buf.pop_back();
  } else {
    buf.erase(buf.find_last_not_of('\0') + 1);
  }
  return buf;
}

H5Handle open_attribute(const Context& cx, hid_t loc, const std::string& name, const std::string& where) {
  const htri_t e = H5Aexists(loc, name.c_str());
  if (e <= 0) cx.fail("missing attribute '" + name + "'" + where);
  return cx.check(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose,
                  "cannot open attribute '" + name + "'" + where);
}

/// A scalar numeric attribute read as T (HDF5 converts from the stored width).
template <class T> T read_number_attribute(const Context& cx, hid_t loc, const std::string& name) {
  H5Handle a = open_attribute(cx, loc, name, "");
  H5Handle t = cx.check(H5Aget_type(a.get()), H5Tclose, "cannot get the type of attribute '" + name + "'");
  const H5T_class_t c = H5Tget_class(t.get());
  if (c != H5T_INTEGER && c != H5T_FLOAT) cx.fail("attribute '" + name + "' is not a number");
  H5Handle s =
      cx.check(H5Aget_space(a.get()), H5Sclose, "cannot get the dataspace of attribute '" + name + "'");
  if (H5Sget_simple_extent_npoints(s.get()) != 1) cx.fail("attribute '" + name + "' is not a single value");
  T v{};
  const hid_t mem = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT32;
  cx.check(H5Aread(a.get(), mem, &v), "cannot read attribute '" + name + "'");
  return v;
}

/// The dimensions of an open dataset.
std::vector<hsize_t> dims_of(const Context& cx, hid_t ds, const std::string& what) {
  H5Handle s = cx.check(H5Dget_space(ds), H5Sclose, "cannot get the dataspace of " + what);
  const int rank = H5Sget_simple_extent_ndims(s.get());
  if (rank < 0) cx.fail("cannot get the rank of " + what);
  std::vector<hsize_t> d(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(s.get(), d.data(), nullptr);
  return d;
}

H5Handle open_dataset(const Context& cx, hid_t loc, const std::string& name, const std::string& what) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0) cx.fail("missing dataset " + what);
  return cx.check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, "cannot open dataset " + what);
}

/// Read dataset `name` of class `cls` and exactly `expected` dimensions into `out`.
template <class T>
void read_dataset(const Context& cx, hid_t loc, const std::string& name, H5T_class_t cls,
                  const std::vector<hsize_t>& expected, T* out, const std::string& what) {
  H5Handle ds = open_dataset(cx, loc, name, what);
  H5Handle t = cx.check(H5Dget_type(ds.get()), H5Tclose, "cannot get the type of " + what);
  if (H5Tget_class(t.get()) != cls) cx.fail(what + " has the wrong type");
  const auto d = dims_of(cx, ds.get(), what);
  if (d != expected) {
    std::string s;
    for (auto x : d) s += (s.empty() ? "" : " x ") + std::to_string(x);
    std::string e;
    for (auto x : expected) e += (e.empty() ? "" : " x ") + std::to_string(x);
    cx.fail(what + " has dimensions " + (s.empty() ? "scalar" : s) + ", expected " + e);
  }
  hsize_t count = 1;
  for (auto x : d) count *= x;
  const hid_t mem = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT32;
  if (count > 0) cx.check(H5Dread(ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, out), "cannot read " + what);
}

/// The link names of a group, in creation order where the group tracks it (ours do), by
/// name otherwise.
std::vector<std::string> link_names(const Context& cx, hid_t group, const std::string& where) {
  H5G_info_t info;
  cx.check(H5Gget_info(group, &info), "cannot list " + where);
  H5_index_t index = H5_INDEX_NAME;
  {
    H5Handle gcpl = cx.check(H5Gget_create_plist(group), H5Pclose, "cannot inspect " + where);
    unsigned flags = 0;
    if (H5Pget_link_creation_order(gcpl.get(), &flags) >= 0 && (flags & H5P_CRT_ORDER_INDEXED))
      index = H5_INDEX_CRT_ORDER;
  }
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t n = H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (n < 0) cx.fail("cannot list " + where);
    std::string s(static_cast<std::size_t>(n) + 1, '\0');
    if (H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, i, s.data(), s.size(), H5P_DEFAULT) < 0)
      cx.fail("cannot list " + where);
    s.resize(static_cast<std::size_t>(n));
    names.push_back(std::move(s));
  }
  return names;
}

// ---- XDMF --------------------------------------------------------------------------------

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
    case '&':
      out += "&amp;";
      break;
    case '<':
      out += "&lt;";
      break;
    case '>':
      out += "&gt;";
      break;
    case '"':
      out += "&quot;";
      break;
    case '\'':
      out += "&apos;";
      break;
    default:
      out += c;
    }
  }
  return out;
}

/// The shortest decimal that reads back as the same double.
std::string exact_decimal(double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

void write_xdmf(const Context& cx, const std::string& xmf, const std::string& h5_name, const Tree& tree,
                const State& state, std::int64_t points, std::int64_t quads) {
  std::ofstream out(xmf, std::ios::binary | std::ios::trunc);
  if (!out) cx.fail("cannot create '" + xmf + "'");
  const std::string file = xml_escape(h5_name);
  auto item = [&](const std::string& dims, const char* type, const std::string& dataset) {
    return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type +
           "\" Precision=\"8\" Format=\"HDF\">" + file + ":/xdmf/" + xml_escape(dataset) + "</DataItem>";
  };
  const std::string n = std::to_string(quads);
  out << "<?xml version=\"1.0\" ?>\n"
      << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      << "<Xdmf Version=\"3.0\">\n"
      << "  <Domain>\n"
      << "    <Grid Name=\"leaves\" GridType=\"Uniform\">\n";
  if (state.has("time")) {
    const auto& v = state.values().at("time");
    if (const double* t = std::get_if<double>(&v))
      out << "      <Time Value=\"" << exact_decimal(*t) << "\"/>\n";
    else if (const std::int64_t* i = std::get_if<std::int64_t>(&v))
      out << "      <Time Value=\"" << *i << "\"/>\n";
  }
  out << "      <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"" << n << "\">\n"
      << "        " << item(n + " 4", "Int", "quads") << "\n"
      << "      </Topology>\n"
      << "      <Geometry GeometryType=\"XY\">\n"
      << "        " << item(std::to_string(points) + " 2", "Float", "points") << "\n"
      << "      </Geometry>\n";
  for (int f = 0; f < tree.scalar_count(); ++f) {
    const std::string& name = tree.name(Scalar{f});
    out << "      <Attribute Name=\"" << xml_escape(name) << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
        << "        " << item(n, "Float", name) << "\n"
        << "      </Attribute>\n";
  }
  out << "    </Grid>\n"
      << "  </Domain>\n"
      << "</Xdmf>\n";
  out.flush();
  if (!out) cx.fail("cannot write '" + xmf + "'");
}

// ---- writing -----------------------------------------------------------------------------

void write_h5(const Context& cx, const std::string& file, const Tree& tree, const State& state,
              std::int64_t& points_out, std::int64_t& quads_out) {
  H5Handle f = cx.check(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                        "cannot create '" + file + "'");
  const hid_t root = f.get();
  const Domain& d = tree.domain();
  write_string_attribute(cx, root, "format", format_name);
  write_int_attribute(cx, root, "version", snapshot_format_version);
  write_string_attribute(cx, root, "quadflow_version", version());
  write_double_attribute(cx, root, "x0", d.x0);
  write_double_attribute(cx, root, "y0", d.y0);
  write_double_attribute(cx, root, "box", d.box);
  write_int_attribute(cx, root, "nx", d.nx);
  write_int_attribute(cx, root, "ny", d.ny);
  write_int_attribute(cx, root, "periodic_x", d.periodic_x ? 1 : 0);
  write_int_attribute(cx, root, "periodic_y", d.periodic_y ? 1 : 0);
  write_int_attribute(cx, root, "block_size", tree.block_size());
  write_int_attribute(cx, root, "max_level", tree.max_level());

  const auto nblocks = static_cast<hsize_t>(tree.blocks());
  {
    H5Handle g = create_group(cx, root, "tree", false);
    std::vector<std::int32_t> level, x, y;
    for (const auto& k : tree.topology().keys()) {
      level.push_back(k.level);
      x.push_back(k.x[0]);
      y.push_back(k.x[1]);
    }
    write_dataset(cx, g.get(), "level", H5T_STD_I32LE, H5T_NATIVE_INT32, {nblocks}, level.data(),
                  "/tree/level");
    write_dataset(cx, g.get(), "x", H5T_STD_I32LE, H5T_NATIVE_INT32, {nblocks}, x.data(), "/tree/x");
    write_dataset(cx, g.get(), "y", H5T_STD_I32LE, H5T_NATIVE_INT32, {nblocks}, y.data(), "/tree/y");
  }
  {
    H5Handle g = create_group(cx, root, "cells", true);
    for (int i = 0; i < tree.scalar_count(); ++i) {
      const Scalar s{i};
      const std::string what = "/cells/" + tree.name(s);
      write_dataset(cx, g.get(), tree.name(s), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                    {nblocks, static_cast<hsize_t>(tree.block_doubles())}, tree.data(s).data(), what);
      H5Handle ds = cx.check(H5Dopen2(g.get(), tree.name(s).c_str(), H5P_DEFAULT), H5Dclose,
                             "cannot open dataset " + what);
      write_string_attribute(cx, ds.get(), "intergrid", tree.intergrid(s).name);
    }
  }
  {
    H5Handle g = create_group(cx, root, "faces", true);
    for (int i = 0; i < tree.face_count(); ++i) {
      const FaceVector fv{i};
      write_dataset(cx, g.get(), tree.name(fv), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                    {nblocks, static_cast<hsize_t>(tree.face_block_doubles())}, tree.data(fv).data(),
                    "/faces/" + tree.name(fv));
    }
  }
  {
    H5Handle g = create_group(cx, root, "state", false);
    for (const auto& [name, value] : state.values()) {
      const std::string what = "/state/" + name;
      std::visit(
          [&](const auto& v) {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, std::vector<double>>) {
              write_dataset(cx, g.get(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {v.size()}, v.data(), what);
            } else {
              // scalars get a scalar dataspace, so a vector of one element stays a vector
              H5Handle space =
                  cx.check(H5Screate(H5S_SCALAR), H5Sclose, "cannot create the dataspace of " + what);
              H5Handle t;
              hid_t file_type, mem;
              const void* data;
              if constexpr (std::is_same_v<T, std::string>) {
                t = string_type(cx, v, what);
                file_type = mem = t.get();
                data = v.c_str();
              } else if constexpr (std::is_same_v<T, double>) {
                file_type = H5T_IEEE_F64LE;
                mem = H5T_NATIVE_DOUBLE;
                data = &v;
              } else {
                file_type = H5T_STD_I64LE;
                mem = H5T_NATIVE_INT64;
                data = &v;
              }
              H5Handle ds = cx.check(H5Dcreate2(g.get(), name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                                untimed_dataset(cx).get(), H5P_DEFAULT),
                                     H5Dclose, "cannot create dataset " + what);
              cx.check(H5Dwrite(ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "cannot write " + what);
            }
          },
          value);
    }
  }

  // the viewer's copy: leaf cells only, as unstructured quads
  {
    const int B = tree.block_size();
    const auto leaves = tree.leaves();
    const auto nleaf = static_cast<std::int64_t>(leaves.size());
    const std::int64_t per_block = std::int64_t(B + 1) * (B + 1);
    const std::int64_t npoints = nleaf * per_block, ncells = tree.leaf_cells();
    std::vector<double> points(static_cast<std::size_t>(2 * npoints));
    std::vector<std::int64_t> quads(static_cast<std::size_t>(4 * ncells));
    const Domain& dom = tree.domain();
    std::size_t p = 0, q = 0;
    for (std::int64_t l = 0; l < nleaf; ++l) {
      const auto b = leaves[static_cast<std::size_t>(l)];
      const auto& k = tree.topology().key(b);
      const double hb = tree.h(b);
      for (int j = 0; j <= B; ++j)
        for (int i = 0; i <= B; ++i) {
          // the same expression as Tree::x less half a cell, so corners and centres agree
          points[p++] = dom.x0 + (k.x[0] * B + i) * hb;
          points[p++] = dom.y0 + (k.x[1] * B + j) * hb;
        }
      const std::int64_t base = l * per_block;
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const std::int64_t c = base + i + std::int64_t(j) * (B + 1);
          quads[q++] = c;
          quads[q++] = c + 1;
          quads[q++] = c + 1 + (B + 1);
          quads[q++] = c + (B + 1);
        }
    }
    H5Handle g = create_group(cx, root, "xdmf", false);
    write_dataset(cx, g.get(), "points", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                  {static_cast<hsize_t>(npoints), 2}, points.data(), "/xdmf/points");
    write_dataset(cx, g.get(), "quads", H5T_STD_I64LE, H5T_NATIVE_INT64, {static_cast<hsize_t>(ncells), 4},
                  quads.data(), "/xdmf/quads");
    std::vector<double> values(static_cast<std::size_t>(ncells));
    for (int fi = 0; fi < tree.scalar_count(); ++fi) {
      const Scalar s{fi};
      std::size_t v = 0;
      for (const auto b : leaves) {
        const double* a = tree.cells(s, b);
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i) values[v++] = a[i + j * tree.stride()];
      }
      write_dataset(cx, g.get(), tree.name(s), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                    {static_cast<hsize_t>(ncells)}, values.data(), "/xdmf/" + tree.name(s));
    }
    points_out = npoints;
    quads_out = ncells;
  }
  cx.check(H5Fflush(root, H5F_SCOPE_LOCAL), "cannot flush '" + file + "'");
}

// ---- reading -----------------------------------------------------------------------------

State read_state(const Context& cx, hid_t root) {
  State state;
  H5Handle g = open_group(cx, root, "state");
  for (const auto& name : link_names(cx, g.get(), "/state")) {
    const std::string what = "/state/" + name;
    H5Handle ds = open_dataset(cx, g.get(), name, what);
    H5Handle t = cx.check(H5Dget_type(ds.get()), H5Tclose, "cannot get the type of " + what);
    const auto d = dims_of(cx, ds.get(), what);
    const H5T_class_t c = H5Tget_class(t.get());
    if (c == H5T_STRING && d.empty()) {
      state.set(name, read_string(cx, ds.get(), false, what));
    } else if (c == H5T_INTEGER && d.empty()) {
      std::int64_t v = 0;
      cx.check(H5Dread(ds.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v), "cannot read " + what);
      state.set(name, v);
    } else if (c == H5T_FLOAT && d.empty()) {
      double v = 0;
      cx.check(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v),
               "cannot read " + what);
      state.set(name, v);
    } else if (c == H5T_FLOAT && d.size() == 1) {
      std::vector<double> v(static_cast<std::size_t>(d[0]));
      if (!v.empty())
        cx.check(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
                 "cannot read " + what);
      state.set(name, std::move(v));
    } else {
      cx.fail(what + " is neither an int64, a double, a string nor a vector of doubles");
    }
  }
  return state;
}

Snapshot read_file(const Context& cx, const InterGridResolver& resolve) {
  if (!std::filesystem::exists(cx.file)) cx.fail("no such file");
  H5Handle f = cx.check(H5Fopen(cx.file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
                        "cannot open (not an HDF5 file?)");
  const hid_t root = f.get();

  if (H5Aexists(root, "format") <= 0) cx.fail("not a quadflow snapshot (no 'format' attribute)");
  {
    H5Handle a = open_attribute(cx, root, "format", "");
    const std::string format = read_string(cx, a.get(), true, "attribute 'format'");
    if (format != format_name) cx.fail("not a quadflow snapshot (format '" + format + "')");
  }
  const int version = read_number_attribute<std::int32_t>(cx, root, "version");
  if (version != snapshot_format_version)
    cx.fail("format version " + std::to_string(version) + " is not supported (this library reads version " +
            std::to_string(snapshot_format_version) + ")");

  Domain d;
  d.x0 = read_number_attribute<double>(cx, root, "x0");
  d.y0 = read_number_attribute<double>(cx, root, "y0");
  d.box = read_number_attribute<double>(cx, root, "box");
  d.nx = read_number_attribute<std::int32_t>(cx, root, "nx");
  d.ny = read_number_attribute<std::int32_t>(cx, root, "ny");
  d.periodic_x = read_number_attribute<std::int32_t>(cx, root, "periodic_x") != 0;
  d.periodic_y = read_number_attribute<std::int32_t>(cx, root, "periodic_y") != 0;
  TreeOptions options;
  options.block_size = read_number_attribute<std::int32_t>(cx, root, "block_size");
  options.max_level = read_number_attribute<std::int32_t>(cx, root, "max_level");

  // The Tree starts as the root forest; with no fields yet, rebuilding it to the stored
  // block set costs only the topology.
  auto tree = [&] {
    try {
      return Tree(d, options);
    } catch (const std::exception& e) {
      cx.fail(std::string("invalid domain or tree options: ") + e.what());
    }
  }();

  std::vector<Key<2>> keys;
  {
    H5Handle g = open_group(cx, root, "tree");
    H5Handle ds = open_dataset(cx, g.get(), "level", "/tree/level");
    const auto dl = dims_of(cx, ds.get(), "/tree/level");
    if (dl.size() != 1 || dl[0] == 0) cx.fail("/tree/level is not a non-empty list");
    const std::vector<hsize_t> dims{dl[0]};
    const auto n = static_cast<std::size_t>(dl[0]);
    std::vector<std::int32_t> level(n), x(n), y(n);
    read_dataset(cx, g.get(), "level", H5T_INTEGER, dims, level.data(), "/tree/level");
    read_dataset(cx, g.get(), "x", H5T_INTEGER, dims, x.data(), "/tree/x");
    read_dataset(cx, g.get(), "y", H5T_INTEGER, dims, y.data(), "/tree/y");
    // Topology::build checks parents and families; what it assumes (keys inside the
    // domain, no duplicates, every root present) is checked here.
    const auto& topo = tree.topology();
    std::int64_t roots = 0;
    for (std::size_t b = 0; b < n; ++b) {
      const Key<2> k{level[b], {x[b], y[b]}};
      if (k.level < 0 || k.level > topo.max_level() || k.x[0] < 0 || k.x[0] >= topo.extent(k.level, 0) ||
          k.x[1] < 0 || k.x[1] >= topo.extent(k.level, 1))
        cx.fail("/tree: block " + std::to_string(b) + " (level " + std::to_string(k.level) + ", x " +
                std::to_string(k.x[0]) + ", y " + std::to_string(k.x[1]) + ") lies outside the tree");
      roots += k.level == 0;
      keys.push_back(k);
    }
    std::vector<Key<2>> sorted = keys;
    std::sort(sorted.begin(), sorted.end(), storage_less<2>);
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) cx.fail("/tree: duplicate blocks");
    if (roots != topo.root_count()) cx.fail("/tree: root blocks missing");
  }
  try {
    tree.rebuild(keys);
  } catch (const std::exception& e) {
    cx.fail(std::string("/tree: invalid block set: ") + e.what());
  }
  // the stored order is the storage order; anything else would misplace every block's data
  for (std::size_t b = 0; b < keys.size(); ++b)
    if (!(tree.topology().key(static_cast<std::int32_t>(b)) == keys[b]))
      cx.fail("/tree: blocks are not in storage order");

  const auto nblocks = static_cast<hsize_t>(tree.blocks());
  {
    H5Handle g = open_group(cx, root, "cells");
    const std::vector<hsize_t> dims{nblocks, static_cast<hsize_t>(tree.block_doubles())};
    for (const auto& name : link_names(cx, g.get(), "/cells")) {
      const std::string what = "/cells/" + name;
      std::string ig_name;
      {
        H5Handle ds = open_dataset(cx, g.get(), name, what);
        H5Handle a = open_attribute(cx, ds.get(), "intergrid", " of " + what);
        ig_name = read_string(cx, a.get(), true, "attribute 'intergrid' of " + what);
      }
      InterGrid ops;
      if (!resolve(ig_name, ops)) cx.fail("unknown intergrid '" + ig_name + "' of " + what);
      const Scalar s = tree.add_scalar(name, std::move(ops));
      read_dataset(cx, g.get(), name, H5T_FLOAT, dims, tree.data(s).data(), what);
    }
  }
  {
    H5Handle g = open_group(cx, root, "faces");
    const std::vector<hsize_t> dims{nblocks, static_cast<hsize_t>(tree.face_block_doubles())};
    for (const auto& name : link_names(cx, g.get(), "/faces")) {
      const FaceVector fv = tree.add_face_vector(name);
      read_dataset(cx, g.get(), name, H5T_FLOAT, dims, tree.data(fv).data(), "/faces/" + name);
    }
  }
  State state = read_state(cx, root);
  return Snapshot{std::move(tree), std::move(state)};
}

} // namespace

void write_snapshot(const std::string& path, const Tree& tree, const State& state, SnapshotFields fields) {
  if (fields == SnapshotFields::all) return write_snapshot(path, tree, state);
  const auto names = [&](const char* entry) {
    if (!state.has(entry))
      throw std::runtime_error("write_snapshot: " + path + ": a restart's fields need the State entry '" +
                               std::string(entry) + "' (NavierStokes::checkpoint)");
    std::vector<std::string> list;
    std::istringstream in(state.get<std::string>(entry));
    for (std::string w; in >> w;) list.push_back(w);
    return list;
  };
  Tree kept = tree;
  kept.retain_fields(names("restart.cells"), names("restart.faces"));
  write_snapshot(path, kept, state);
}

std::string xdmf_path(const std::string& path) {
  return std::filesystem::path(path).replace_extension(".xmf").string();
}

void write_snapshot(const std::string& path, const Tree& tree, const State& state) {
  const Context cx{path, "write_snapshot"};
  const std::string xmf = xdmf_path(path);
  if (xmf == path) cx.fail("a snapshot path may not end in .xmf (the sidecar's name)");
  for (int i = 0; i < tree.scalar_count(); ++i) {
    const auto& name = tree.name(Scalar{i});
    check_link_name(cx, "cell field", name);
    if (name == "points" || name == "quads") cx.fail("cell field name '" + name + "' is reserved in /xdmf");
  }
  for (int i = 0; i < tree.face_count(); ++i) check_link_name(cx, "face field", tree.name(FaceVector{i}));
  for (const auto& [name, value] : state.values()) check_link_name(cx, "state entry", name);

  const std::string h5_tmp = path + ".tmp", xmf_tmp = xmf + ".tmp";
  auto discard = [&] {
    std::error_code ec;
    std::filesystem::remove(h5_tmp, ec);
    std::filesystem::remove(xmf_tmp, ec);
  };
  try {
    const SilenceHdf5Errors quiet;
    std::int64_t points = 0, quads = 0;
    write_h5(cx, h5_tmp, tree, state, points, quads); // closes the file before returning
    write_xdmf(cx, xmf_tmp, std::filesystem::path(path).filename().string(), tree, state, points, quads);
    std::error_code ec;
    std::filesystem::rename(h5_tmp, path, ec);
    if (ec) cx.fail("cannot rename '" + h5_tmp + "': " + ec.message());
    std::filesystem::rename(xmf_tmp, xmf, ec);
    if (ec) cx.fail("cannot rename '" + xmf_tmp + "': " + ec.message());
  } catch (...) {
    discard();
    throw;
  }
}

Snapshot read_snapshot(const std::string& path, const InterGridResolver& resolve) {
  const Context cx{path, "read_snapshot"};
  const SilenceHdf5Errors quiet;
  return read_file(cx, resolve);
}

} // namespace qf
