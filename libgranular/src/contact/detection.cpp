// Cell-list detection and space ordering: see contact/detection.hpp.
#include "granular/contact/detection.hpp"
#include "granular/contact/parallel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace granular::contact {
namespace {
/// Make room for m elements with headroom: resize() or assign() beyond the capacity of a
/// cleared vector allocates exactly m, so a list that grows by one element per rebuild
/// would reallocate at every rebuild.
template <class V> void make_room(V& v, std::size_t m) {
  if (v.capacity() < m) v.reserve(m + m / 2 + 16);
}
} // namespace

void Detector::sort_in_space_order(Disks& d, int strips) {
  const std::size_t n = d.size();
  make_room(codes_, n);
  codes_.resize(n);
  const auto sn = static_cast<std::ptrdiff_t>(n);
  for_each_index(sn, sn >= parallel_min_, [&](std::size_t k) {
    const auto [cx, cy] = cell_xy(d.x[k], d.y[k]);
    codes_[k] = (std::uint64_t{morton2(cx, cy)} << 32) | static_cast<std::uint64_t>(k);
  });
  // the keys are unique (they carry the index), so the order does not depend on the sort
  std::sort(codes_.begin(), codes_.end());
  strip_of_.clear();
  if (strips >= 2) {
    // a stable counting pass: strip by strip, each in Morton order
    const auto strip = [&](std::uint64_t code) {
      const std::size_t k = code & 0xffffffffu;
      return static_cast<std::uint8_t>(std::uint64_t{cell_xy(d.x[k], d.y[k]).first} * strips / nx_);
    };
    std::array<std::size_t, max_strips + 1> start{};
    for (std::size_t k = 0; k < n; ++k) ++start[strip(codes_[k]) + 1];
    for (int s = 0; s < strips; ++s) start[s + 1] += start[s];
    make_room(by_strip_, n);
    make_room(strip_of_, n);
    by_strip_.resize(n);
    strip_of_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint8_t s = strip(codes_[k]);
      strip_of_[start[s]] = s;
      by_strip_[start[s]++] = codes_[k];
    }
    codes_.swap(by_strip_);
  }
  make_room(tmp_d_, n);
  make_room(tmp_u_, n);
  tmp_d_.resize(n);
  tmp_u_.resize(n);
  d.for_each_array([&](auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    auto& tmp = [&]() -> std::vector<T>& {
      if constexpr (std::is_same_v<T, double>)
        return tmp_d_;
      else
        return tmp_u_;
    }();
    for_each_index(sn, sn >= parallel_min_, [&](std::size_t k) { tmp[k] = v[codes_[k] & 0xffffffffu]; });
    v.swap(tmp);
  });
}

std::size_t Detector::search(const Disks& d, const std::vector<Segment>& walls, double alert, std::size_t k,
                             Contact* out) const {
  std::size_t found = 0;
  const double xk = d.x[k], yk = d.y[k], rk = d.r[k];
  for (std::size_t w = 0; w < walls.size(); ++w) {
    if (wall_gap(walls[w], xk, yk, rk).gap < alert) {
      if (out) {
        Contact& c = out[found];
        c = Contact{};
        c.i = static_cast<std::uint32_t>(k);
        c.j = static_cast<std::uint32_t>(d.size() + w);
        c.wall = static_cast<std::uint32_t>(w);
        c.key = wall_key(d.id[k], c.wall);
      }
      ++found;
    }
  }
  const std::uint32_t c0 = cell_of_[k];
  const auto cx = static_cast<std::int64_t>(c0 % nx_), cy = static_cast<std::int64_t>(c0 / nx_);
  for (std::int64_t jy = std::max<std::int64_t>(cy - 1, 0); jy <= std::min<std::int64_t>(cy + 1, ny_ - 1);
       ++jy)
    for (std::int64_t jx = std::max<std::int64_t>(cx - 1, 0); jx <= std::min<std::int64_t>(cx + 1, nx_ - 1);
         ++jx) {
      const auto cell = static_cast<std::size_t>(jy * nx_ + jx);
      const std::uint32_t b = first_[cell], e = b + count_[cell];
      for (std::uint32_t j = std::max<std::uint32_t>(b, static_cast<std::uint32_t>(k + 1)); j < e; ++j) {
        const double dx = d.x[j] - xk, dy = d.y[j] - yk, reach = rk + d.r[j] + alert;
        if (dx * dx + dy * dy < reach * reach) {
          if (out) {
            Contact& c = out[found];
            c = Contact{};
            c.i = static_cast<std::uint32_t>(k);
            c.j = j;
            c.wall = no_wall;
            c.key = contact_key(d.id[k], d.id[j]);
          }
          ++found;
        }
      }
    }
  return found;
}

void Detector::rebuild(Disks& d, const std::vector<Segment>& walls, double alert, std::vector<Contact>& out,
                       int strips) {
  const std::size_t n = d.size();
  out.clear();
  strip_of_.clear();
  if (strips > static_cast<int>(max_strips))
    throw std::invalid_argument("granular::contact: strips must be at most " + std::to_string(max_strips));
  if (n == 0) return;
  if (n >= 0xffffffffu) throw std::length_error("granular::contact: too many disks");
  // the grid: bounding box of the centres, cells of side >= 2 r_max + alert, at most
  // max(4n, 4096) cells and 2^16 per direction (coarser cells stay correct, only slower)
  double xmin = d.x[0], xmax = d.x[0], ymin = d.y[0], ymax = d.y[0], rmax = 0;
  for (std::size_t k = 0; k < n; ++k) {
    xmin = std::min(xmin, d.x[k]), xmax = std::max(xmax, d.x[k]);
    ymin = std::min(ymin, d.y[k]), ymax = std::max(ymax, d.y[k]);
    rmax = std::max(rmax, d.r[k]);
  }
  cell_ = 2 * rmax + alert;
  const double max_cells = std::max(4.0 * static_cast<double>(n), 4096.0);
  for (;;) {
    const double fx = std::floor((xmax - xmin) / cell_) + 1, fy = std::floor((ymax - ymin) / cell_) + 1;
    if (fx * fy <= max_cells && fx < 65536 && fy < 65536) {
      nx_ = static_cast<std::uint32_t>(fx), ny_ = static_cast<std::uint32_t>(fy);
      break;
    }
    cell_ *= 1.5;
  }
  x0_ = xmin, y0_ = ymin;
  sort_in_space_order(d, strips);

  // bin: after the sort the grains of a cell are contiguous
  make_room(cell_of_, n);
  cell_of_.resize(n);
  make_room(first_, static_cast<std::size_t>(nx_) * ny_);
  make_room(count_, static_cast<std::size_t>(nx_) * ny_);
  first_.assign(static_cast<std::size_t>(nx_) * ny_, 0);
  count_.assign(first_.size(), 0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto [cx, cy] = cell_xy(d.x[k], d.y[k]);
    const std::uint32_t c = cy * nx_ + cx;
    cell_of_[k] = c;
    if (count_[c]++ == 0) first_[c] = static_cast<std::uint32_t>(k);
  }

  // two passes: count, prefix sum, fill
  make_room(offset_, n + 1);
  offset_.resize(n + 1);
  const auto sn = static_cast<std::ptrdiff_t>(n);
  for_each_index(sn, sn >= parallel_min_, [&](std::size_t k) {
    offset_[k + 1] = search(d, walls, alert, static_cast<std::size_t>(k), nullptr);
  });
  offset_[0] = 0;
  for (std::size_t k = 0; k < n; ++k) offset_[k + 1] += offset_[k];
  make_room(out, offset_[n]);
  out.resize(offset_[n]);
  for_each_index(sn, sn >= parallel_min_, [&](std::size_t k) {
    search(d, walls, alert, static_cast<std::size_t>(k), out.data() + offset_[k]);
  });
}

} // namespace granular::contact
