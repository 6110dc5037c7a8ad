#include "sim/backend/migration.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace icedem {

ParticlePacket pack(const StepperSnapshot& s, const std::vector<BondPair>& bonds, std::span<const int> ids) {
  const std::size_t n = s.state.size();
  if (bonds.size() != s.state.bond_state.size())
    throw std::invalid_argument("pack: " + std::to_string(bonds.size()) + " bond pairs for " +
                                std::to_string(s.state.bond_state.size()) + " bond states");
  std::vector<char> in(n, 0);
  ParticlePacket p;
  p.ids.assign(ids.begin(), ids.end());
  p.particles.resize(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const int i = ids[k];
    if (i < 0 || static_cast<std::size_t>(i) >= n)
      throw std::invalid_argument("pack: particle " + std::to_string(i) + " out of range");
    if (in[i]) throw std::invalid_argument("pack: particle " + std::to_string(i) + " given twice");
    in[i] = 1;
#define ICEDEM_PACK(name, T, init, use, rw, doc) \
  if constexpr (((use)&fields::kMigrate) != 0) p.particles.name[k] = s.state.name[i];
    ICEDEM_PARTICLE_FIELDS(ICEDEM_PACK)
#undef ICEDEM_PACK
    p.x_ref.push_back(s.x_ref.at(i));
  }
  for (std::size_t b = 0; b < bonds.size(); ++b)
    if (in[bonds[b].i] || in[bonds[b].j]) {
      p.bonds.push_back(bonds[b]);
      p.bond_state.push_back(s.state.bond_state[b]);
    }
  for (std::size_t k = 0; k < s.l_p.size(); ++k)
    if (in[s.l_p[k]] || in[s.l_n[k]]) {
      p.contacts.emplace_back(s.l_p[k], s.l_n[k]);
      p.springs.push_back(s.spring[k]);
    }
  return p;
}

Unpacked unpack(std::span<const ParticlePacket> packets) {
  std::unordered_map<int, int> index;  // source index -> new index
  std::size_t total = 0;
  for (const auto& p : packets) total += p.ids.size();
  Unpacked u;
  u.state.resize(total);
  u.x_ref.resize(total);
  int next = 0;
  for (const auto& p : packets)
    for (std::size_t k = 0; k < p.ids.size(); ++k) {
      if (!index.emplace(p.ids[k], next).second)
        throw std::invalid_argument("unpack: particle " + std::to_string(p.ids[k]) + " arrived twice");
#define ICEDEM_UNPACK(name, T, init, use, rw, doc) \
  if constexpr (((use)&fields::kMigrate) != 0) u.state.name[next] = p.particles.name[k];
      ICEDEM_PARTICLE_FIELDS(ICEDEM_UNPACK)
#undef ICEDEM_UNPACK
      u.x_ref[next] = p.x_ref[k];
      ++next;
    }
  auto to_new = [&](int i) {
    const auto it = index.find(i);
    return it == index.end() ? -1 : it->second;
  };
  // Bonds and contacts arrive with each packet that holds one of their ends: keep the first.
  struct Bond {
    int i, j;
    double rest;
    float strength;
    physics::BondState state;
  };
  std::vector<Bond> bonds;
  std::vector<std::pair<std::pair<int, int>, physics::Vec3f>> contacts;
  std::vector<std::pair<int, int>> seen_b, seen_c;
  for (const auto& p : packets) {
    for (std::size_t b = 0; b < p.bonds.size(); ++b) {
      int i = to_new(p.bonds[b].i), j = to_new(p.bonds[b].j);
      if (i < 0 || j < 0) continue;
      physics::BondState st = p.bond_state[b];
      if (i > j) {
        // Shear and bending are of j relative to i: they change sign with the pair's order;
        // the twist (a rotation about the axis from i to j, itself reversed) does not.
        std::swap(i, j);
        st.shear = physics::Vec3f{-st.shear.x, -st.shear.y, -st.shear.z};
        st.bend = physics::Vec3f{-st.bend.x, -st.bend.y, -st.bend.z};
      }
      bonds.push_back({i, j, p.bonds[b].rest, p.bonds[b].strength, st});
    }
    for (std::size_t c = 0; c < p.contacts.size(); ++c) {
      int i = to_new(p.contacts[c].first), j = to_new(p.contacts[c].second);
      if (i < 0 || j < 0) continue;
      physics::Vec3f h = p.springs[c];
      if (i > j) {
        std::swap(i, j);
        h = physics::Vec3f{-h.x, -h.y, -h.z};  // the history is the first particle's view of the pair
      }
      contacts.push_back({{i, j}, h});
    }
  }
  std::stable_sort(bonds.begin(), bonds.end(),
                   [](const Bond& a, const Bond& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
  bonds.erase(
      std::unique(bonds.begin(), bonds.end(), [](const Bond& a, const Bond& b) { return a.i == b.i && a.j == b.j; }),
      bonds.end());
  for (const Bond& b : bonds) {
    u.state.bonds.push_back({b.i, b.j, b.rest, b.strength});
    u.state.bond_state.push_back(b.state);
  }
  std::stable_sort(contacts.begin(), contacts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  contacts.erase(
      std::unique(contacts.begin(), contacts.end(), [](const auto& a, const auto& b) { return a.first == b.first; }),
      contacts.end());
  for (const auto& c : contacts) {
    u.contacts.push_back(c.first);
    u.springs.push_back(c.second);
  }
  return u;
}

}  // namespace icedem
