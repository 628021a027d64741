// A System's whole state, written and read back for checkpoints (contact/system.hpp).
//
// What a continuation to the same bits needs, beyond the disks and walls: the candidate
// list in its current order (a rebuild would sort the grains anew and visit the contacts
// in another order), its colours, each grain's strip (set by the last rebuild's sort, and
// coloured again after removals), the positions of the last rebuild (when the next one
// happens), the step count (the shuffle's seed) and the flags. The detector and
// the solver's buffers are scratch, rebuilt or overwritten before use.
#include "granular/contact/system.hpp"

#include <stdexcept>

namespace granular::contact {
namespace {
constexpr std::uint64_t state_version = 3; // 2: the grains' strips; 3: SolverParams::focus
/// the sizes of the records written as bytes: a build whose records differ refuses the state
constexpr std::uint64_t record_sizes[] = {sizeof(Params), sizeof(Segment), sizeof(WallVelocity),
                                          sizeof(Contact), sizeof(ContactStats)};
} // namespace

void System::save(StateWriter& w) const {
  w.put(state_version);
  for (const std::uint64_t size : record_sizes) w.put(size);
  w.put(params_);
  disks_.for_each_array([&](const auto& v) { w.put(v); });
  w.put(walls_), w.put(walls_ref_), w.put(wall_v_);
  w.put(contacts_);
  w.put(x_ref_), w.put(y_ref_);
  w.put(colouring_.start), w.put(colouring_.groups);
  w.put(strip_of_), w.put(sorted_strips_);
  w.put(colouring_stale_), w.put(need_rebuild_);
  w.put(index_);
  w.put(time_), w.put(steps_), w.put(rebuilds_);
  w.put(last_);
  w.put(next_id_);
}

System System::load(StateReader& r) {
  const auto version = r.get<std::uint64_t>();
  if (version != state_version && version != 2)
    throw std::runtime_error("a contact System of another version");
  for (const std::uint64_t size : record_sizes)
    if (r.get<std::uint64_t>() != size)
      throw std::runtime_error("a contact System of another build's records");
  auto params = r.get<Params>();
  if (version == 2) params.solver.focus = 0.0f; // the bytes of its padding then: no focus
  System s(params);
  s.disks_.for_each_array([&](auto& v) { r.get(v); });
  const std::size_t n = s.disks_.size();
  bool same = true;
  s.disks_.for_each_array([&](const auto& v) { same = same && v.size() == n; });
  r.get(s.walls_), r.get(s.walls_ref_), r.get(s.wall_v_);
  r.get(s.contacts_);
  r.get(s.x_ref_), r.get(s.y_ref_);
  r.get(s.colouring_.start), r.get(s.colouring_.groups);
  r.get(s.strip_of_), r.get(s.sorted_strips_);
  r.get(s.colouring_stale_), r.get(s.need_rebuild_);
  r.get(s.index_);
  r.get(s.time_), r.get(s.steps_), r.get(s.rebuilds_);
  r.get(s.last_);
  r.get(s.next_id_);
  // what the steps index must be in range: a damaged file is refused, not read out of bounds
  same = same && s.wall_v_.size() == s.walls_.size() && s.walls_ref_.size() == s.walls_.size();
  same = same && (s.need_rebuild_ || (s.x_ref_.size() == n && s.y_ref_.size() == n));
  for (const Contact& c : s.contacts_)
    same = same && c.i < n && (c.is_wall() ? c.wall < s.walls_.size() && c.j == n + c.wall : c.j < n);
  for (std::uint32_t k : s.index_) same = same && (k == none || k < n);
  same = same && s.sorted_strips_ >= 0 && s.sorted_strips_ <= static_cast<int>(max_strips) &&
         (s.strip_of_.empty() || s.strip_of_.size() == n);
  for (const std::uint8_t strip : s.strip_of_) same = same && strip < s.sorted_strips_;
  const auto& start = s.colouring_.start;
  const auto& groups = s.colouring_.groups;
  if (!s.colouring_stale_ && s.params_.solver.coloured)
    same = same && !start.empty() && start.front() == 0 && start.back() == s.contacts_.size() &&
           (groups.empty() || (groups.front() == 0 && groups.back() == start.size() - 1));
  if (!same) throw std::runtime_error("an inconsistent contact System");
  return s;
}

} // namespace granular::contact
