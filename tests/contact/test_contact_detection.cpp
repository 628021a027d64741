// Contact detection, space order, removal and threads:
//   - the cell list finds exactly the candidates of a brute-force O(N^2) search (pairs and
//     disk-wall pairs with gap below the alert distance) on random polydisperse packings,
//     including a sparse one whose grid is coarsened;
//   - after a rebuild the grains are in Morton order of their cells (in strips: strip by
//     strip, Morton order within each), every id is kept and index_of finds each grain;
//   - remove_if drops the grains and their contacts, keeps the others' impulses;
//   - the contacts' colouring: no two contacts of a colour share a grain, every contact in
//     exactly one colour, within the greedy bound;
//   - a settling pile gives the same bits with 1 and 2 threads (every loop forced parallel),
//     with sequential and with coloured sweeps;
//   - once its arrays have grown, a step allocates nothing, rebuilds included (both sweeps).
#include <granular/contact/detection.hpp>
#include <granular/contact/system.hpp>

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <random>
#include <set>
#include <vector>

// Count the heap allocations of this program (the allocation test reads the count).
namespace {
std::atomic<long> allocations{0};
}
void* operator new(std::size_t n) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

using namespace granular::contact;

/// n disks uniform in [0, L]^2, but the first `cluster` of them in [0, 20]^2.
Disks random_disks(int n, double L, std::uint64_t seed, int cluster = 0) {
  Disks d;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < n; ++k) {
    const double dia = 0.8 + 0.4 * U(rng), side = k < cluster ? 20.0 : L;
    d.push_back(static_cast<std::uint32_t>(k), side * U(rng), side * U(rng), dia / 2, dia * dia);
  }
  return d;
}

std::set<std::uint64_t> brute_force(const Disks& d, const std::vector<Segment>& walls, double alert) {
  std::set<std::uint64_t> keys;
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (std::size_t w = 0; w < walls.size(); ++w)
      if (wall_gap(walls[w], d.x[i], d.y[i], d.r[i]).gap < alert)
        keys.insert(wall_key(d.id[i], static_cast<std::uint32_t>(w)));
    for (std::size_t j = i + 1; j < d.size(); ++j)
      if (std::hypot(d.x[j] - d.x[i], d.y[j] - d.y[i]) - d.r[i] - d.r[j] < alert)
        keys.insert(contact_key(d.id[i], d.id[j]));
  }
  return keys;
}

// 3000 disks in a 60 x 60 box (dense, with overlaps: detection does not care) and 500 in a
// 2000 x 2000 one, 400 of them in a 20 x 20 corner (sparse: the grid is coarsened to bound
// the number of cells), alert 0.1 and 0.3:
// the candidate sets are equal, no duplicates, and every contact's body indices match its key.
TEST(ContactDetection, CellListMatchesBruteForce) {
  struct Case {
    int n;
    double L, alert;
  };
  for (const Case cs : {Case{3000, 60.0, 0.1}, Case{3000, 60.0, 0.3}, Case{500, 2000.0, 0.1}}) {
    Disks d = random_disks(cs.n, cs.L, 11, cs.L > 1000 ? 400 : 0);
    const std::vector<Segment> walls = {
        {0, 0, cs.L, 0}, {0, 0, 0, cs.L}, {cs.L, cs.L, 0.3 * cs.L, 0.5 * cs.L}};
    const auto expect = brute_force(d, walls, cs.alert);
    Detector det;
    std::vector<Contact> found;
    det.rebuild(d, walls, cs.alert, found);
    std::set<std::uint64_t> keys;
    for (const Contact& c : found) {
      keys.insert(c.key);
      if (c.is_wall()) {
        EXPECT_EQ(c.j, d.size() + c.wall);
        EXPECT_EQ(c.key, wall_key(d.id[c.i], c.wall));
      } else {
        EXPECT_LT(c.i, c.j);
        EXPECT_EQ(c.key, contact_key(d.id[c.i], d.id[c.j]));
      }
    }
    EXPECT_EQ(keys.size(), found.size()) << "duplicates";
    EXPECT_EQ(keys, expect) << "n = " << cs.n << ", L = " << cs.L;
    EXPECT_GT(expect.size(), 0u);
    if (cs.L > 1000) {
      EXPECT_GT(det.cell_size(), 2 * 0.6 + cs.alert); // coarsened
    }
  }
}

// After the rebuild the Morton codes of the grains' cells never decrease, and the ids are a
// permutation of 0..n-1 carried with their data (radius and mass stay paired).
TEST(ContactDetection, SpaceOrderKeepsIds) {
  Disks d = random_disks(2000, 50.0, 5);
  std::vector<double> r_of_id(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) r_of_id[d.id[k]] = d.r[k];
  Detector det;
  std::vector<Contact> found;
  det.rebuild(d, {}, 0.1, found);
  double x0 = 1e300, y0 = 1e300;
  for (std::size_t k = 0; k < d.size(); ++k) x0 = std::min(x0, d.x[k]), y0 = std::min(y0, d.y[k]);
  std::uint32_t last = 0;
  std::vector<bool> seen(d.size(), false);
  for (std::size_t k = 0; k < d.size(); ++k) {
    const auto cx = static_cast<std::uint32_t>((d.x[k] - x0) / det.cell_size());
    const auto cy = static_cast<std::uint32_t>((d.y[k] - y0) / det.cell_size());
    const std::uint32_t code = morton2(std::min(cx, det.cells_x() - 1), std::min(cy, det.cells_y() - 1));
    EXPECT_GE(code, last);
    last = code;
    ASSERT_LT(d.id[k], d.size());
    EXPECT_FALSE(seen[d.id[k]]);
    seen[d.id[k]] = true;
    EXPECT_EQ(d.r[k], r_of_id[d.id[k]]);
    EXPECT_DOUBLE_EQ(d.m[k], 4 * d.r[k] * d.r[k]);
  }
}

/// A box with a settling polydisperse pile of n disks.
System pile(int n, std::ptrdiff_t parallel_min, bool coloured = false, int strips = 0) {
  Params p;
  p.dt = 1e-3;
  p.parallel_min = p.strips_parallel_min = parallel_min;
  p.solver.shuffle = true;
  p.solver.coloured = coloured;
  p.solver.strips = strips;
  System s(p);
  const double W = 30;
  s.add_wall(Segment{0, 0, W, 0});
  s.add_wall(Segment{0, 0, 0, 200});
  s.add_wall(Segment{W, 0, W, 200});
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < n; ++k) {
    const double d = 0.8 + 0.4 * U(rng);
    const auto id = s.add_disk(0.8 + 1.25 * (k % 23) + 0.1 * U(rng), 0.7 + 1.25 * (k / 23), d / 2, d * d);
    s.disks().vx[s.index_of(id)] = U(rng) - 0.5;
  }
  return s;
}

// remove_if: grains above y = 5 go after 1500 steps of settling; the others keep their
// index_of, their contacts keep their impulses, and no contact refers to a removed grain.
TEST(ContactDetection, RemoveIfDropsGrainsAndTheirContacts) {
  System s = pile(400, 2048);
  for (int k = 0; k < 1500; ++k) s.step();
  std::vector<std::pair<std::uint64_t, double>> before;
  std::set<std::uint32_t> gone;
  for (std::size_t k = 0; k < s.disks().size(); ++k)
    if (s.disks().y[k] > 5) gone.insert(s.disks().id[k]);
  auto id_of = [&](std::uint32_t b) { return b < s.disks().size() ? s.disks().id[b] : 0xffffffffu; };
  for (const Contact& c : s.contacts())
    if (!gone.count(id_of(c.i)) && (c.is_wall() || !gone.count(id_of(c.j)))) before.emplace_back(c.key, c.pn);
  const std::size_t n0 = s.disks().size();
  const std::size_t removed = s.remove_if([](const Grain& g) { return g.y > 5; });
  EXPECT_EQ(removed, gone.size());
  EXPECT_GT(removed, 0u);
  EXPECT_EQ(s.disks().size(), n0 - removed);
  for (std::uint32_t id : gone) EXPECT_EQ(s.index_of(id), System::npos);
  for (std::size_t k = 0; k < s.disks().size(); ++k) EXPECT_EQ(s.index_of(s.disks().id[k]), k);
  std::vector<std::pair<std::uint64_t, double>> after;
  for (const Contact& c : s.contacts()) {
    ASSERT_LT(c.i, s.disks().size());
    if (c.is_wall()) {
      EXPECT_EQ(c.j, s.disks().size() + c.wall);
    } else {
      ASSERT_LT(c.j, s.disks().size());
      EXPECT_EQ(c.key, contact_key(s.disks().id[c.i], s.disks().id[c.j]));
    }
    after.emplace_back(c.key, c.pn);
  }
  EXPECT_EQ(after, before);
  for (int k = 0; k < 100; ++k) EXPECT_LT(s.step().max_interpenetration, 1e-3);
}

// 700 disks falling into a 30 d wide box, 1500 steps with rebuilds, shuffled sweeps and a
// removal at step 1000, every loop parallel (parallel_min = 1): positions, velocities and
// impulses identical to the bit with 1 and 2 threads, for the sequential sweep, the
// coloured one, and the coloured one in 2 and 3 strips (3 strips on 2 threads: a thread
// takes two).
TEST(ContactDetection, OneAndTwoThreadsBitwiseIdentical) {
  for (const int strips : {-1, 0, 2, 3}) {
    const bool coloured = strips >= 0;
    auto run = [coloured, strips](int threads) {
      omp_set_num_threads(threads);
      System s = pile(700, 1, coloured, std::max(strips, 0));
      for (int k = 0; k < 1500; ++k) {
        s.step();
        if (k == 1000) s.remove_if([](const Grain& g) { return g.x < 3; });
      }
      std::vector<double> out;
      const Disks& d = s.disks();
      for (std::size_t k = 0; k < d.size(); ++k)
        out.insert(out.end(),
                   {d.x[k], d.y[k], d.phi[k], d.vx[k], d.vy[k], d.omega[k], static_cast<double>(d.id[k])});
      for (const Contact& c : s.contacts()) out.insert(out.end(), {c.pn, c.pt});
      out.push_back(static_cast<double>(s.rebuilds()));
      return out;
    };
    const int max_threads = omp_get_max_threads();
    const auto one = run(1);
    const auto two = run(2);
    omp_set_num_threads(max_threads);
    ASSERT_EQ(one.size(), two.size()) << "strips " << strips;
    EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0) << "strips " << strips;
    EXPECT_GT(one.back(), 5.0); // rebuilds happened
  }
}

// Sorted in 3 strips: the grains come strip by strip, each strip a third of the grid's
// columns (its cells whole), in Morton order within a strip; the candidates are still
// exactly the brute force's (a cell's grains stay contiguous).
TEST(ContactDetection, StripsSortGrainsStripByStrip) {
  Disks d = random_disks(2000, 50.0, 5);
  const auto expect = brute_force(d, {}, 0.1);
  Detector det;
  std::vector<Contact> found;
  det.rebuild(d, {}, 0.1, found, 3);
  ASSERT_EQ(det.strip_of().size(), d.size());
  double x0 = 1e300, y0 = 1e300;
  for (std::size_t k = 0; k < d.size(); ++k) x0 = std::min(x0, d.x[k]), y0 = std::min(y0, d.y[k]);
  std::uint32_t last_code = 0;
  int last_strip = 0;
  std::vector<std::size_t> per_strip(3, 0);
  for (std::size_t k = 0; k < d.size(); ++k) {
    const auto cx = std::min(static_cast<std::uint32_t>((d.x[k] - x0) / det.cell_size()), det.cells_x() - 1);
    const auto cy = std::min(static_cast<std::uint32_t>((d.y[k] - y0) / det.cell_size()), det.cells_y() - 1);
    const int strip = static_cast<int>(cx * 3 / det.cells_x());
    ASSERT_EQ(det.strip_of()[k], strip) << "grain " << k;
    ASSERT_GE(strip, last_strip) << "grain " << k;
    const std::uint32_t code = morton2(cx, cy);
    if (strip == last_strip) {
      EXPECT_GE(code, last_code) << "grain " << k;
    }
    last_strip = strip, last_code = code;
    ++per_strip[static_cast<std::size_t>(strip)];
  }
  for (const std::size_t count : per_strip) EXPECT_GT(count, d.size() / 4);
  std::set<std::uint64_t> keys;
  for (const Contact& c : found) keys.insert(c.key);
  EXPECT_EQ(keys.size(), found.size()) << "duplicates";
  EXPECT_EQ(keys, expect);
  det.rebuild(d, {}, 0.1, found); // without strips: none recorded
  EXPECT_TRUE(det.strip_of().empty());
}

// A 700-disk pile settled for 1500 steps (about 1700 candidates, walls included): the
// greedy colouring puts every contact in exactly one colour, in increasing index within
// it; no grain appears twice in a colour (walls may); there are at most 2 D - 1 colours, D
// the most candidates of one grain.
TEST(ContactDetection, ColouringSeparatesGrains) {
  System s = pile(700, 2048);
  for (int k = 0; k < 1500; ++k) s.step();
  const auto& contacts = s.contacts();
  const std::size_t n = s.disks().size();
  Colouring colouring;
  colouring.build(contacts, n);
  ASSERT_EQ(colouring.order.size(), contacts.size());
  ASSERT_GE(colouring.colours(), 2u);
  std::vector<int> seen(contacts.size(), 0), degree(n, 0);
  for (const Contact& c : contacts) {
    ++degree[c.i];
    if (!c.is_wall()) ++degree[c.j];
  }
  for (std::size_t q = 0; q < colouring.colours(); ++q) {
    std::set<std::uint32_t> grains;
    for (std::uint32_t m = colouring.start[q]; m < colouring.start[q + 1]; ++m) {
      const std::uint32_t k = colouring.order[m];
      ++seen[k];
      if (m > colouring.start[q]) {
        EXPECT_LT(colouring.order[m - 1], k);
      }
      const Contact& c = contacts[k];
      EXPECT_TRUE(grains.insert(c.i).second) << "colour " << q << ": grain " << c.i << " twice";
      if (!c.is_wall()) {
        EXPECT_TRUE(grains.insert(c.j).second) << "colour " << q << ": grain " << c.j << " twice";
      }
    }
  }
  for (std::size_t k = 0; k < contacts.size(); ++k) EXPECT_EQ(seen[k], 1) << "contact " << k;
  const int most = *std::max_element(degree.begin(), degree.end());
  EXPECT_LE(colouring.colours(), static_cast<std::size_t>(2 * most - 1));
  RecordProperty("colours", static_cast<int>(colouring.colours()));
  RecordProperty("most_candidates_of_a_grain", most);
}

// The same pile coloured in 3 strips of grains (by x): each contact in one colour of one
// group, no grain twice in a colour; the strips' groups hold the contacts whose grains lie
// in their strip, and no grain of one strip's group appears in another's, so that the
// strips can be swept at once; the interface's group holds the rest (grains of two strips).
TEST(ContactDetection, StripsSeparateGrains) {
  System s = pile(700, 2048);
  for (int k = 0; k < 1500; ++k) s.step();
  const auto& contacts = s.contacts();
  const Disks& d = s.disks();
  const std::size_t n = d.size();
  std::vector<std::uint8_t> strip_of(n);
  for (std::size_t k = 0; k < n; ++k) strip_of[k] = static_cast<std::uint8_t>(std::min(2.0, d.x[k] / 10.0));
  Colouring colouring;
  colouring.build(contacts, n, strip_of, 3);
  ASSERT_EQ(colouring.groups.size(), 5u);
  ASSERT_EQ(colouring.groups.front(), 0u);
  ASSERT_EQ(colouring.groups.back(), colouring.colours());
  std::vector<int> seen(contacts.size(), 0), group_of_grain(n, -1);
  std::size_t interface = 0;
  for (int g = 0; g < 4; ++g)
    for (std::uint32_t q = colouring.groups[g]; q < colouring.groups[g + 1]; ++q) {
      std::set<std::uint32_t> grains;
      for (std::uint32_t m = colouring.start[q]; m < colouring.start[q + 1]; ++m) {
        const std::uint32_t k = colouring.order[m];
        ++seen[k];
        const Contact& c = contacts[k];
        EXPECT_TRUE(grains.insert(c.i).second) << "colour " << q << ": grain " << c.i << " twice";
        if (!c.is_wall()) {
          EXPECT_TRUE(grains.insert(c.j).second) << "colour " << q << ": grain " << c.j << " twice";
        }
        const bool crosses = !c.is_wall() && strip_of[c.i] != strip_of[c.j];
        if (g == 3) {
          EXPECT_TRUE(crosses) << "contact " << k << " in the interface's group";
          ++interface;
          continue;
        }
        EXPECT_FALSE(crosses) << "contact " << k << " in strip " << g;
        EXPECT_EQ(strip_of[c.i], g);
        for (const std::uint32_t grain : {c.i, c.j}) {
          if (c.is_wall() && grain == c.j) continue;
          EXPECT_TRUE(group_of_grain[grain] < 0 || group_of_grain[grain] == g) << "grain " << grain;
          group_of_grain[grain] = g;
        }
      }
    }
  for (std::size_t k = 0; k < contacts.size(); ++k) EXPECT_EQ(seen[k], 1) << "contact " << k;
  EXPECT_GT(interface, 0u);
  RecordProperty("interface_contacts", static_cast<int>(interface));
}

// A settled 400-disk pile, shuffled sweeps: after 2000 steps, 200 more steps with a
// rebuild forced at each one (sort, cells, candidates, warm start by key) make no heap
// allocation at all; sequential (strips -1 below), coloured, in 2 strips, and in 2 strips
// with focused sweeps (formed on the steps that go past their first check).
TEST(ContactDetection, StepsAllocateNothing) {
  struct Sweep {
    int strips;
    float focus;
  };
  for (const auto [strips, focus] : {Sweep{-1, 0.0f}, Sweep{0, 0.0f}, Sweep{2, 0.0f}, Sweep{2, 1.0f}}) {
    const bool coloured = strips >= 0;
    System s = pile(400, 2048, coloured, std::max(strips, 0));
    s.params().solver.focus = focus;
    for (int k = 0; k < 2000; ++k) s.step();
    for (int k = 0; k < 5; ++k) s.invalidate(), s.step(); // grow the scratch to the settled pile's size
    const long before = allocations.load();
    std::size_t rebuilt = 0, unsettled = 0;
    for (int k = 0; k < 200; ++k) {
      s.invalidate();
      const ContactStats st = s.step();
      rebuilt += st.rebuilt ? 1 : 0;
      unsettled += st.sweeps > s.params().solver.check_every ? 1 : 0; // a focus was formed
    }
    const long during = allocations.load() - before;
    EXPECT_EQ(during, 0) << "strips " << strips << ", focus " << focus;
    EXPECT_EQ(rebuilt, 200u);
    // the focused variant forms its focus (199 of the 200 steps go past their first check)
    if (focus > 0.0f) {
      EXPECT_GT(unsettled, 100u);
    }
  }
}

} // namespace
