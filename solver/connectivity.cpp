#include "solver/connectivity.hpp"

namespace granular {

Connectivity connectivity(const World& world, const std::vector<ContactRecord>& contacts) {
  const ContactorTable& c = world.contactors();
  std::vector<int> count(c.size(), 0);
  // Records are sorted by key, so the points of one pair are adjacent: count each pair once.
  auto same_pair = [](const ContactRecord& x, const ContactRecord& y) {
    return x.a == y.a && x.b == y.b;
  };
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    const ContactRecord& r = contacts[k];
    if (!(r.fn > 0.0)) continue;
    if (k > 0 && same_pair(contacts[k - 1], r) && contacts[k - 1].fn > 0.0) continue;
    ++count[r.a];
    ++count[r.b];
  }
  Connectivity out;
  for (ContactorId k = 0; k < c.size(); ++k) {
    if (c.kind[k] == ShapeKind::Wall) continue;
    ++out.grains;
    if (count[k] < 2) ++out.floating;
  }
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    const ContactRecord& r = contacts[k];
    if (!(r.fn > 0.0) || c.kind[r.b] == ShapeKind::Wall) continue;
    if (k > 0 && same_pair(contacts[k - 1], r) && contacts[k - 1].fn > 0.0) continue;
    if (count[r.a] >= 2 && count[r.b] >= 2) ++out.active_pairs;
  }
  const int carrying = out.grains - out.floating;
  out.coordination = carrying > 0 ? 2.0 * out.active_pairs / carrying : 0.0;
  return out;
}

}  // namespace granular
