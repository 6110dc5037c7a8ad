#include "sim/core/host_state.h"

#include <algorithm>
#include <stdexcept>

namespace icedem {

void HostState::resize(std::size_t n) {
#define ICEDEM_RESIZE(name, T, init, use, rw, doc) name.resize(n, T init);
  ICEDEM_PARTICLE_FIELDS(ICEDEM_RESIZE)
#undef ICEDEM_RESIZE
}

int HostState::add_particle(physics::Vec3 pos) {
  resize(size() + 1);
  x.back() = pos;
  return static_cast<int>(size() - 1);
}

void HostState::add_bond(int i, int j, double rest) {
  if (i == j) throw std::invalid_argument("bond of a particle with itself");
  if (i > j) std::swap(i, j);
  bonds.push_back({i, j, rest});
  bond_state.push_back(physics::BondState{});
}

BondColumns BondColumns::of(const std::vector<BondPair>& b) {
  BondColumns c;
  for (const BondPair& p : b) {
    c.i.push_back(p.i);
    c.j.push_back(p.j);
    c.rest.push_back(p.rest);
    c.strength.push_back(p.strength);
  }
  return c;
}

std::vector<BondPair> BondColumns::pairs() const {
  if (j.size() != i.size() || rest.size() != i.size() || strength.size() != i.size())
    throw std::invalid_argument("bond columns of unequal lengths");
  std::vector<BondPair> b(i.size());
  for (std::size_t k = 0; k < b.size(); ++k) b[k] = {i[k], j[k], rest[k], strength[k]};
  return b;
}

void HostState::finalize_bonds() {
  std::vector<std::size_t> order(bonds.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return bond_before(bonds[a], bonds[b]); });
  std::vector<BondPair> b2;
  std::vector<physics::BondState> s2;
  b2.reserve(bonds.size());
  s2.reserve(bonds.size());
  for (std::size_t k : order) {
    b2.push_back(bonds[k]);
    s2.push_back(bond_state[k]);
  }
  bonds.swap(b2);
  bond_state.swap(s2);
}

std::size_t HostState::count_bonds(physics::BondStatus s) const {
  return static_cast<std::size_t>(
      std::count_if(bond_state.begin(), bond_state.end(), [s](const physics::BondState& b) { return b.status == s; }));
}

}  // namespace icedem
