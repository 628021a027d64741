// Snapshots: a bitwise round trip of an adaptive tree with every field kind and every State
// value type, the XDMF sidecar as a viewer reads it, and the errors a reader can meet.
#include <quadflow/io/snapshot.hpp>

#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

/// A directory of its own per test (ctest may run the cases side by side), removed after.
class TempDir {
public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("quadflow_snapshot_" + std::string(info->name()) + "_" +
                                         std::to_string(::getpid()) + "_" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

private:
  fs::path path_;
};

/// Finite doubles with arbitrary bits (sign, subnormals, -0 included): any conversion on
/// the way through the file would change some of them.
double finite_bits(std::uint64_t& s) {
  s += 0x9E3779B97F4A7C15ull; // splitmix64
  std::uint64_t z = s;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  if (((z >> 52) & 0x7FF) == 0x7FF) z &= ~(1ull << 62); // no Inf or NaN
  double d;
  std::memcpy(&d, &z, sizeof d);
  return d;
}

/// Two root boxes, refined three times around a circle, then coarsened on the right.
qf::Tree make_tree() {
  qf::Tree tree(qf::Domain{0.0, 0.0, 1.0, 2, 1}, qf::TreeOptions{8, 7});
  for (int pass = 0; pass < 3; ++pass)
    tree.adapt_cells([&](std::int32_t b, int i, int j) {
      const double r = std::hypot(tree.x(b, i) - 1.0, tree.y(b, j) - 0.5);
      return std::abs(r - 0.3) < 1.5 * tree.h(b) ? qf::Decision::refine : qf::Decision::keep;
    });
  const auto st = tree.adapt_cells([&](std::int32_t b, int i, int) {
    return tree.x(b, i) > 1.15 ? qf::Decision::coarsen : qf::Decision::keep;
  });
  EXPECT_GT(st.coarsened, 0);
  EXPECT_GE(tree.topology().depth(), 3);
  return tree;
}

/// Fields of every kind, every double of every block (ghosts included) set.
void add_fields(qf::Tree& tree) {
  const auto phi = tree.add_scalar("phi");
  const auto u = tree.add_vector("u", qf::intergrid_injection());
  const auto flux = tree.add_face_vector("flux");
  auto& a = tree.data(phi);
  for (std::size_t k = 0; k < a.size(); ++k)
    a[k] = std::sin(0.7071067811865476 * double(k) + 0.1) * std::cos(1.4142135623730951 * double(k));
  std::uint64_t s = 12345;
  for (auto& v : tree.data(u.x)) v = finite_bits(s);
  auto& uy = tree.data(u.y);
  for (std::size_t k = 0; k < uy.size(); ++k) uy[k] = std::exp(-1e-3 * double(k)) * 2.718281828459045;
  uy[0] = -0.0;
  uy[1] = std::numeric_limits<double>::denorm_min();
  uy[2] = std::numeric_limits<double>::max();
  uy[3] = -std::numeric_limits<double>::min();
  auto& f = tree.data(flux);
  for (std::size_t k = 0; k < f.size(); ++k)
    f[k] = 3.141592653589793 + 1e-3 * std::cos(1.7320508075688772 * double(k));
}

qf::State make_state() {
  qf::State st;
  st.set("time", 1.0 / 3.0);
  st.set("step", std::int64_t{-(std::int64_t{1} << 53) - 7});
  st.set("label", std::string("run \"a\" & <b>\0tail", 18));
  st.set("empty", std::string());
  st.set("history", std::vector<double>{0.1, -2.5e-300, 1e300, std::numeric_limits<double>::denorm_min()});
  st.set("one", std::vector<double>{2.5});
  st.set("none", std::vector<double>{});
  return st;
}

bool bitwise_equal(const qf::Array& a, const qf::Array& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void expect_same_tree(const qf::Tree& a, const qf::Tree& b) {
  EXPECT_EQ(a.domain().x0, b.domain().x0);
  EXPECT_EQ(a.domain().y0, b.domain().y0);
  EXPECT_EQ(a.domain().box, b.domain().box);
  EXPECT_EQ(a.domain().nx, b.domain().nx);
  EXPECT_EQ(a.domain().ny, b.domain().ny);
  EXPECT_EQ(a.domain().periodic_x, b.domain().periodic_x);
  EXPECT_EQ(a.domain().periodic_y, b.domain().periodic_y);
  EXPECT_EQ(a.block_size(), b.block_size());
  EXPECT_EQ(a.max_level(), b.max_level());
  ASSERT_EQ(a.blocks(), b.blocks());
  const auto ka = a.topology().keys(), kb = b.topology().keys();
  EXPECT_TRUE(std::equal(ka.begin(), ka.end(), kb.begin(), kb.end()));
  const auto la = a.leaves(), lb = b.leaves();
  EXPECT_TRUE(std::equal(la.begin(), la.end(), lb.begin(), lb.end()));
  ASSERT_EQ(a.scalar_count(), b.scalar_count());
  for (int f = 0; f < a.scalar_count(); ++f) {
    const qf::Scalar s{f};
    EXPECT_EQ(a.name(s), b.name(s));
    EXPECT_EQ(a.intergrid(s).name, b.intergrid(s).name);
    EXPECT_EQ(a.intergrid(s).restriction, b.intergrid(s).restriction);
    EXPECT_EQ(a.intergrid(s).prolongation, b.intergrid(s).prolongation);
    EXPECT_TRUE(bitwise_equal(a.data(s), b.data(s))) << "cell field " << a.name(s);
  }
  ASSERT_EQ(a.face_count(), b.face_count());
  for (int f = 0; f < a.face_count(); ++f) {
    const qf::FaceVector v{f};
    EXPECT_EQ(a.name(v), b.name(v));
    EXPECT_TRUE(bitwise_equal(a.data(v), b.data(v))) << "face field " << a.name(v);
  }
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  } catch (...) {
    return "<not a runtime_error>";
  }
  return "<no exception>";
}

// ---- a minimal XML reader: enough to tell a well-formed sidecar and walk it ---------------

struct Element {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::vector<Element> children;
  std::string text;

  std::vector<const Element*> all(const std::string& n) const {
    std::vector<const Element*> out;
    for (const auto& c : children)
      if (c.name == n) out.push_back(&c);
    return out;
  }
  const Element& one(const std::string& n) const {
    const auto v = all(n);
    if (v.size() != 1) throw std::runtime_error("expected one <" + n + "> in <" + name + ">");
    return *v[0];
  }
};

class XmlReader {
public:
  explicit XmlReader(std::string s) : s_(std::move(s)) {}

  Element document() {
    skip_prolog();
    Element root = element();
    skip_misc();
    if (p_ != s_.size()) fail("content after the root element");
    return root;
  }

private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("XML: " + what + " at offset " + std::to_string(p_));
  }
  bool starts(const char* t) const { return s_.compare(p_, std::strlen(t), t) == 0; }
  void space() {
    while (p_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[p_]))) ++p_;
  }
  void skip_past(const char* t) {
    const auto e = s_.find(t, p_);
    if (e == std::string::npos) fail(std::string("missing '") + t + "'");
    p_ = e + std::strlen(t);
  }
  void skip_misc() {
    for (;;) {
      space();
      if (starts("<?"))
        skip_past("?>");
      else if (starts("<!--"))
        skip_past("-->");
      else
        return;
    }
  }
  void skip_prolog() {
    skip_misc();
    if (starts("<!DOCTYPE")) {
      const auto b = s_.find_first_of("[>", p_);
      if (b == std::string::npos) fail("unterminated DOCTYPE");
      p_ = b;
      if (s_[p_] == '[') skip_past("]");
      space();
      if (!starts(">")) fail("unterminated DOCTYPE");
      ++p_;
    }
    skip_misc();
  }
  std::string name() {
    const auto b = p_;
    while (p_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[p_])) || s_[p_] == '_' ||
                              s_[p_] == '-' || s_[p_] == '.' || s_[p_] == ':'))
      ++p_;
    if (p_ == b) fail("expected a name");
    return s_.substr(b, p_ - b);
  }
  std::string decode(const std::string& t) const {
    static const std::map<std::string, char> entities{
        {"amp", '&'}, {"lt", '<'}, {"gt", '>'}, {"quot", '"'}, {"apos", '\''}};
    std::string out;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] == '<') throw std::runtime_error("XML: '<' in text");
      if (t[i] != '&') {
        out += t[i];
        continue;
      }
      const auto e = t.find(';', i);
      if (e == std::string::npos) throw std::runtime_error("XML: unterminated entity");
      const auto it = entities.find(t.substr(i + 1, e - i - 1));
      if (it == entities.end()) throw std::runtime_error("XML: unknown entity");
      out += it->second;
      i = e;
    }
    return out;
  }
  Element element() {
    if (!starts("<")) fail("expected '<'");
    ++p_;
    Element e;
    e.name = name();
    for (;;) {
      space();
      if (starts("/>")) {
        p_ += 2;
        return e;
      }
      if (starts(">")) {
        ++p_;
        break;
      }
      const std::string a = name();
      space();
      if (!starts("=")) fail("expected '=' after attribute " + a);
      ++p_;
      space();
      if (!starts("\"")) fail("expected '\"'");
      const auto end = s_.find('"', ++p_);
      if (end == std::string::npos) fail("unterminated attribute");
      if (!e.attributes.emplace(a, decode(s_.substr(p_, end - p_))).second) fail("duplicate attribute " + a);
      p_ = end + 1;
    }
    for (;;) {
      const auto lt = s_.find('<', p_);
      if (lt == std::string::npos) fail("unterminated <" + e.name + ">");
      e.text += decode(s_.substr(p_, lt - p_));
      p_ = lt;
      if (starts("<!--")) {
        skip_past("-->");
      } else if (starts("</")) {
        p_ += 2;
        if (name() != e.name) fail("mismatched end tag of <" + e.name + ">");
        space();
        if (!starts(">")) fail("expected '>'");
        ++p_;
        return e;
      } else {
        e.children.push_back(element());
      }
    }
  }

  std::string s_;
  std::size_t p_ = 0;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

std::vector<hsize_t> parse_dims(const std::string& s) {
  std::istringstream in(s);
  std::vector<hsize_t> d;
  for (hsize_t x; in >> x;) d.push_back(x);
  return d;
}

/// An open HDF5 file, closed on every path out of a test.
class H5File {
public:
  H5File(const std::string& path, unsigned flags) : id_(H5Fopen(path.c_str(), flags, H5P_DEFAULT)) {}
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  ~H5File() {
    if (id_ >= 0) H5Fclose(id_);
  }
  hid_t get() const { return id_; }

private:
  hid_t id_;
};

/// Dimensions of dataset `path` in `file` (empty if it does not exist).
std::vector<hsize_t> dataset_dims(hid_t file, const std::string& path) {
  // H5Lexists needs every intermediate group to exist
  for (auto slash = path.find('/', 1); slash != std::string::npos; slash = path.find('/', slash + 1))
    if (H5Lexists(file, path.substr(0, slash).c_str(), H5P_DEFAULT) <= 0) return {};
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0) return {};
  const hid_t ds = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (ds < 0) return {};
  const hid_t sp = H5Dget_space(ds);
  std::vector<hsize_t> d(static_cast<std::size_t>(H5Sget_simple_extent_ndims(sp)));
  H5Sget_simple_extent_dims(sp, d.data(), nullptr);
  H5Sclose(sp);
  H5Dclose(ds);
  return d;
}

template <class T> std::vector<T> read_all(hid_t file, const std::string& path, hid_t mem) {
  std::size_t n = 1;
  for (auto x : dataset_dims(file, path)) n *= static_cast<std::size_t>(x);
  std::vector<T> v(n);
  const hid_t ds = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  EXPECT_GE(H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0) << path;
  H5Dclose(ds);
  return v;
}

} // namespace

TEST(Snapshot, RoundTripIsBitwiseExact) {
  const TempDir dir;
  qf::Tree tree = make_tree();
  add_fields(tree);
  const qf::State state = make_state();
  const std::string path = dir.file("snap.h5");
  qf::write_snapshot(path, tree, state);
  EXPECT_TRUE(fs::exists(path));
  EXPECT_TRUE(fs::exists(dir.file("snap.xmf")));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_FALSE(fs::exists(dir.file("snap.xmf.tmp")));

  const qf::Snapshot snap = qf::read_snapshot(path);
  expect_same_tree(tree, snap.tree);
  EXPECT_TRUE(snap.state == state);
  EXPECT_EQ(snap.state.get<std::string>("label").size(), 18u); // the embedded NUL survives
  EXPECT_EQ(snap.state.get<std::vector<double>>("one").size(), 1u);
  EXPECT_TRUE(snap.state.get<std::vector<double>>("none").empty());

  // a second write of what was read is the same snapshot again
  const std::string again = dir.file("again.h5");
  qf::write_snapshot(again, snap.tree, snap.state);
  expect_same_tree(tree, qf::read_snapshot(again).tree);
}

// The same tree and State make the same bytes (no HDF5 modification times), written
// twice a second apart; with SnapshotFields::restart only the fields the State lists as a
// restart's (NavierStokes::checkpoint's "restart.cells" and "restart.faces") are stored,
// in their order, and a State without those lists is refused.
TEST(Snapshot, SameDataSameBytesAndARestartsFieldsOnly) {
  const TempDir dir;
  qf::Tree tree = make_tree();
  add_fields(tree);
  qf::State state = make_state();
  qf::write_snapshot(dir.file("a.h5"), tree, state);
  ::sleep(1);
  qf::write_snapshot(dir.file("b.h5"), tree, state);
  const auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(bytes(dir.file("a.h5")), bytes(dir.file("b.h5")));

  EXPECT_THROW(qf::write_snapshot(dir.file("c.h5"), tree, state, qf::SnapshotFields::restart),
               std::runtime_error);
  state.set("restart.cells", std::string("u.y phi"));
  state.set("restart.faces", std::string(""));
  qf::write_snapshot(dir.file("c.h5"), tree, state, qf::SnapshotFields::restart);
  const qf::Snapshot snap = qf::read_snapshot(dir.file("c.h5"));
  ASSERT_EQ(snap.tree.scalar_count(), 2);
  EXPECT_EQ(snap.tree.face_count(), 0);
  EXPECT_EQ(snap.tree.name(qf::Scalar{0}), "phi"); // the tree's order, not the list's
  EXPECT_EQ(snap.tree.name(qf::Scalar{1}), "u.y");
  const auto& a = tree.data(tree.find_scalar("u.y"));
  const auto& b = snap.tree.data(snap.tree.find_scalar("u.y"));
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

TEST(Snapshot, ReadTreeBehavesLikeTheOriginal) {
  // The reader's tree has the derived topology (neighbours, fill order, face ownership) of
  // the writer's: once the program sets the boundary conditions again, ghost filling,
  // face synchronisation and adaptation give the same bits.
  const TempDir dir;
  qf::Tree tree = make_tree();
  add_fields(tree);
  const std::string path = dir.file("snap.h5");
  qf::write_snapshot(path, tree, qf::State{});
  qf::Snapshot snap = qf::read_snapshot(path);
  EXPECT_TRUE(snap.state.values().empty());
  for (qf::Tree* t : {&tree, &snap.tree}) {
    const auto phi = t->find_scalar("phi");
    t->set_bc(phi, qf::Side::left, qf::dirichlet([](double, double y) { return y * y; }));
    t->set_bc(phi, qf::Side::bottom, qf::neumann(0.5));
    for (int f = 0; f < t->scalar_count(); ++f) t->fill_ghosts(qf::Scalar{f});
    t->sync_faces(t->find_face_vector("flux"));
    t->adapt_cells([&](std::int32_t b, int i, int j) {
      return t->x(b, i) < 0.4 && t->y(b, j) < 0.4 ? qf::Decision::refine : qf::Decision::keep;
    });
  }
  expect_same_tree(tree, snap.tree);
}

TEST(Snapshot, XdmfSidecarIsWellFormed) {
  const TempDir dir;
  qf::Tree tree = make_tree();
  add_fields(tree);
  const qf::State state = make_state();
  const std::string path = dir.file("view.h5");
  qf::write_snapshot(path, tree, state);
  EXPECT_EQ(qf::xdmf_path(path), dir.file("view.xmf"));

  std::ifstream in(dir.file("view.xmf"), std::ios::binary);
  ASSERT_TRUE(in);
  std::string text(static_cast<std::size_t>(fs::file_size(dir.file("view.xmf"))), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  ASSERT_TRUE(in);
  Element root;
  ASSERT_NO_THROW(root = XmlReader(text).document());
  EXPECT_EQ(root.name, "Xdmf");
  EXPECT_TRUE(root.attributes.count("Version"));
  const Element& grid = root.one("Domain").one("Grid");

  const Element& time = grid.one("Time");
  EXPECT_EQ(std::strtod(time.attributes.at("Value").c_str(), nullptr), state.get<double>("time"));

  const auto ncells = static_cast<hsize_t>(tree.leaf_cells());
  const Element& topology = grid.one("Topology");
  EXPECT_EQ(topology.attributes.at("TopologyType"), "Quadrilateral");
  EXPECT_EQ(topology.attributes.at("NumberOfElements"), std::to_string(ncells));
  const Element& geometry = grid.one("Geometry");
  EXPECT_EQ(geometry.attributes.at("GeometryType"), "XY");

  const auto attributes = grid.all("Attribute");
  ASSERT_EQ(attributes.size(), static_cast<std::size_t>(tree.scalar_count()));
  std::vector<std::string> names;
  for (const auto* a : attributes) {
    names.push_back(a->attributes.at("Name"));
    EXPECT_EQ(a->attributes.at("Center"), "Cell");
  }
  for (int f = 0; f < tree.scalar_count(); ++f)
    EXPECT_NE(std::find(names.begin(), names.end(), tree.name(qf::Scalar{f})), names.end());

  // every DataItem names a dataset of the .h5 beside it, with the dimensions it states
  const H5File file(path, H5F_ACC_RDONLY);
  ASSERT_GE(file.get(), 0);
  std::map<std::string, std::string> dataset_of; // element -> dataset path
  auto check_item = [&](const Element& e, const std::string& key, std::vector<hsize_t> expected) {
    const Element& item = e.one("DataItem");
    EXPECT_EQ(item.attributes.at("Format"), "HDF");
    const std::string ref = trim(item.text);
    const auto colon = ref.find(':');
    ASSERT_NE(colon, std::string::npos) << ref;
    EXPECT_EQ(ref.substr(0, colon), "view.h5"); // relative: the pair can be moved together
    const std::string ds = ref.substr(colon + 1);
    EXPECT_EQ(parse_dims(item.attributes.at("Dimensions")), expected) << ref;
    EXPECT_EQ(dataset_dims(file.get(), ds), expected) << ref;
    dataset_of[key] = ds;
  };
  check_item(topology, "quads", {ncells, 4});
  const auto points_dims = dataset_dims(file.get(), "/xdmf/points");
  ASSERT_EQ(points_dims.size(), 2u);
  check_item(geometry, "points", {points_dims[0], 2});
  for (const auto* a : attributes) check_item(*a, a->attributes.at("Name"), {ncells});

  // the quads are the leaf cells, counter-clockwise, in the order of the values
  const auto quads = read_all<std::int64_t>(file.get(), dataset_of["quads"], H5T_NATIVE_INT64);
  const auto points = read_all<double>(file.get(), dataset_of["points"], H5T_NATIVE_DOUBLE);
  const auto phi = read_all<double>(file.get(), dataset_of["phi"], H5T_NATIVE_DOUBLE);
  ASSERT_EQ(quads.size(), 4 * ncells);
  const int B = tree.block_size();
  std::size_t c = 0;
  double total_area = 0.0;
  for (const auto b : tree.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i, ++c) {
        double area = 0.0, cx = 0.0, cy = 0.0;
        for (int k = 0; k < 4; ++k) {
          const auto p = quads[4 * c + k], q = quads[4 * c + (k + 1) % 4];
          ASSERT_GE(p, 0);
          ASSERT_LT(static_cast<hsize_t>(p), points_dims[0]);
          area += points[2 * p] * points[2 * q + 1] - points[2 * q] * points[2 * p + 1];
          cx += 0.25 * points[2 * p];
          cy += 0.25 * points[2 * p + 1];
        }
        area *= 0.5;
        const double h = tree.h(b);
        EXPECT_NEAR(area, h * h, 1e-12 * h * h); // positive: counter-clockwise
        EXPECT_NEAR(cx, tree.x(b, i), 1e-12);
        EXPECT_NEAR(cy, tree.y(b, j), 1e-12);
        EXPECT_EQ(phi[c], tree.at(tree.find_scalar("phi"), b, i, j));
        total_area += area;
      }
  EXPECT_NEAR(total_area, tree.domain().width() * tree.domain().height(), 1e-12);
}

TEST(Snapshot, MissingFileThrows) {
  const TempDir dir;
  const std::string path = dir.file("nothing-here.h5");
  const auto msg = message_of([&] { qf::read_snapshot(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
}

TEST(Snapshot, NonHdf5FileThrows) {
  const TempDir dir;
  const std::string path = dir.file("text.h5");
  std::ofstream(path) << "not hdf5\n";
  const auto msg = message_of([&] { qf::read_snapshot(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
}

TEST(Snapshot, FileWithoutFormatAttributeThrows) {
  const TempDir dir;
  const std::string path = dir.file("plain.h5");
  {
    const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hsize_t n = 3;
    const double v[3] = {1, 2, 3};
    const hid_t sp = H5Screate_simple(1, &n, nullptr);
    const hid_t ds = H5Dcreate2(f, "data", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(ds);
    H5Sclose(sp);
    H5Fclose(f);
  }
  const auto msg = message_of([&] { qf::read_snapshot(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("format"), std::string::npos) << msg;
}

namespace {

/// A small snapshot to damage.
std::string small_snapshot(const TempDir& dir) {
  qf::Tree tree(qf::Domain{}, qf::TreeOptions{4, 5});
  tree.adapt_cells([](std::int32_t, int, int) { return qf::Decision::refine; });
  tree.add_scalar("phi");
  tree.add_face_vector("flux");
  const std::string path = dir.file("small.h5");
  qf::State st;
  st.set("time", 0.5);
  qf::write_snapshot(path, tree, st);
  return path;
}

} // namespace

TEST(Snapshot, WrongFormatVersionThrows) {
  const TempDir dir;
  const std::string path = small_snapshot(dir);
  {
    const H5File f(path, H5F_ACC_RDWR);
    ASSERT_GE(f.get(), 0);
    ASSERT_GE(H5Adelete(f.get(), "version"), 0);
    const hid_t sp = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(f.get(), "version", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    const std::int32_t v = qf::snapshot_format_version + 98;
    H5Awrite(a, H5T_NATIVE_INT32, &v);
    H5Aclose(a);
    H5Sclose(sp);
  }
  const auto msg = message_of([&] { qf::read_snapshot(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("version " + std::to_string(qf::snapshot_format_version + 98)), std::string::npos)
      << msg;
}

TEST(Snapshot, UnknownIntergridThrows) {
  const TempDir dir;
  const std::string path = small_snapshot(dir);
  {
    const H5File f(path, H5F_ACC_RDWR);
    ASSERT_GE(f.get(), 0);
    const hid_t ds = H5Dopen2(f.get(), "/cells/phi", H5P_DEFAULT);
    ASSERT_GE(ds, 0);
    ASSERT_GE(H5Adelete(ds, "intergrid"), 0);
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, 6);
    const hid_t sp = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(ds, "intergrid", t, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, "spline");
    H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
    H5Dclose(ds);
  }
  const auto msg = message_of([&] { qf::read_snapshot(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("spline"), std::string::npos) << msg;
  EXPECT_NE(msg.find("/cells/phi"), std::string::npos) << msg;

  // a program with its own operators resolves the name itself
  const auto snap = qf::read_snapshot(path, [](const std::string& name, qf::InterGrid& out) {
    if (name != "spline") return qf::intergrid_by_name(name, out);
    out = {"spline", qf::restrict_average, qf::prolong_injection};
    return true;
  });
  EXPECT_EQ(snap.tree.intergrid(snap.tree.find_scalar("phi")).name, "spline");
}

TEST(Snapshot, MissingDatasetThrows) {
  const TempDir dir;
  const std::string path = small_snapshot(dir);
  {
    const H5File f(path, H5F_ACC_RDWR);
    ASSERT_GE(f.get(), 0);
    ASSERT_GE(H5Ldelete(f.get(), "/tree/y", H5P_DEFAULT), 0);
  }
  const auto msg = message_of([&] { qf::read_snapshot(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("/tree/y"), std::string::npos) << msg;
}

TEST(Snapshot, UnstorableNameLeavesNoFile) {
  const TempDir dir;
  qf::Tree tree(qf::Domain{}, qf::TreeOptions{4, 5});
  tree.add_scalar("a/b");
  const std::string path = dir.file("bad.h5");
  const auto msg = message_of([&] { qf::write_snapshot(path, tree, qf::State{}); });
  EXPECT_NE(msg.find("a/b"), std::string::npos) << msg;
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(Snapshot, FailedWriteKeepsThePreviousFile) {
  // The sidecar cannot be created (a directory holds its temporary name): the write fails
  // after the HDF5 part, which must neither replace the previous snapshot nor stay behind.
  const TempDir dir;
  const std::string path = small_snapshot(dir);
  fs::create_directories(dir.file("small.xmf.tmp"));
  std::ofstream(dir.file("small.xmf.tmp/keep")) << "x";
  qf::Tree tree(qf::Domain{}, qf::TreeOptions{4, 5});
  qf::State st;
  st.set("time", 9.0);
  const auto msg = message_of([&] { qf::write_snapshot(path, tree, st); });
  EXPECT_NE(msg.find("small.xmf.tmp"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const auto snap = qf::read_snapshot(path);
  EXPECT_EQ(snap.state.get<double>("time"), 0.5);
  EXPECT_EQ(snap.tree.scalar_count(), 1);
}
