#include "sim/core/ridge.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace icedem {

namespace {

std::string key(const char* k) { return std::string("key 'ridge.") + k + "': "; }

std::uint64_t mix(std::uint64_t z) {  // splitmix64's finaliser
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }  // [0, 1)

// Rubble blocks: the cells of a 3-D Voronoi tessellation whose seeds sit one in each cube of
// the block size, moved at random by up to 0.4 of it along each axis (a hash of the cube and
// the seed: no table). The nearest seed lies within two cubes.
struct BlockSeeds {
  double b;
  std::uint64_t seed;
  std::uint64_t cube_key(long long i, long long j, long long k) const {
    return mix(seed * 0x9E3779B97F4A7C15ull ^
               mix(static_cast<std::uint64_t>(i) * 0x632BE59BD9B4E019ull ^
                   static_cast<std::uint64_t>(j) * 0x85157AF5ull ^ static_cast<std::uint64_t>(k) * 0x1F1F1F1Full));
  }
  void seed_of(long long i, long long j, long long k, double& x, double& y, double& z) const {
    const std::uint64_t h = cube_key(i, j, k);
    x = (i + 0.5 + 0.8 * (unit(mix(h + 1)) - 0.5)) * b;
    y = (j + 0.5 + 0.8 * (unit(mix(h + 2)) - 0.5)) * b;
    z = (k + 0.5 + 0.8 * (unit(mix(h + 3)) - 0.5)) * b;
  }
  std::uint64_t nearest(double x, double y, double z) const {
    physics::Vec3 at;
    return nearest(x, y, z, at);
  }
  // The nearest seed's id, and its position in `at`.
  std::uint64_t nearest(double x, double y, double z, physics::Vec3& at) const {
    const long long ci = static_cast<long long>(std::floor(x / b)), cj = static_cast<long long>(std::floor(y / b)),
                    ck = static_cast<long long>(std::floor(z / b));
    double best = 1e300;
    std::uint64_t id = 0;
    for (long long i = ci - 2; i <= ci + 2; ++i)
      for (long long j = cj - 2; j <= cj + 2; ++j)
        for (long long k = ck - 2; k <= ck + 2; ++k) {
          double sx, sy, sz;
          seed_of(i, j, k, sx, sy, sz);
          const double d2 = (x - sx) * (x - sx) + (y - sy) * (y - sy) + (z - sz) * (z - sz);
          if (d2 < best) best = d2, id = cube_key(i, j, k), at = {sx, sy, sz};
        }
    return id;
  }
};

enum Part { kConsolidated = 0, kKeel = 1, kSail = 2 };  // RubbleSite::part

constexpr double kRelaxTolerance = 1e-3;  // of a diameter: the overlap left to the strict removal
constexpr int kRelaxSweeps = 400;
// A sweep moves a block by kRelaxGain times the sum of its n pushes over sqrt(n). On
// ridge-small's keel (10 deg tilt) 2.0 converges in 229 sweeps, 0.5-1.5 leave overlaps after
// 200 (so more particles are removed), 2.5 oscillates and 3 parts the blocks too far.
constexpr double kRelaxGain = 2.0;

// Points hashed into cubes of edge d: every pair closer than d lies in neighbouring cubes.
struct PointGrid {
  double d;
  std::unordered_map<std::uint64_t, std::vector<int>> cells;
  std::uint64_t key(const physics::Vec3& x, long long di, long long dj, long long dk) const {
    return mix(static_cast<std::uint64_t>(static_cast<long long>(std::floor(x.x / d)) + di) * 0x9E3779B97F4A7C15ull ^
               static_cast<std::uint64_t>(static_cast<long long>(std::floor(x.y / d)) + dj) * 0xC2B2AE3D27D4EB4Full ^
               static_cast<std::uint64_t>(static_cast<long long>(std::floor(x.z / d)) + dk) * 0x165667B19E3779F9ull);
  }
  void add(const physics::Vec3& x, int id) { cells[key(x, 0, 0, 0)].push_back(id); }
  template <class F>
  void near(const physics::Vec3& x, F f) const {
    for (long long di = -1; di <= 1; ++di)
      for (long long dj = -1; dj <= 1; ++dj)
        for (long long dk = -1; dk <= 1; ++dk)
          if (const auto it = cells.find(key(x, di, dj, dk)); it != cells.end())
            for (int id : it->second) f(id);
  }
};

// Points sorted into cubes of edge d (cube (i, j, k) holds floor(x / d) = (i, j, k)) over the
// cubes the points occupy, by a counting sort: each cube lists its points in increasing
// index, and near() visits the 27 cubes around x in the order PointGrid does, so that both
// grids meet the same points in the same order.
struct CubeGrid {
  double d = 1;
  long long lo[3] = {0, 0, 0}, n[3] = {0, 0, 0};
  std::vector<long long> start;
  std::vector<int> members;
  static long long cube(double v, double d) { return static_cast<long long>(std::floor(v / d)); }
  void build(const std::vector<physics::Vec3>& pts, double edge) {
    d = edge;
    start.assign(1, 0);
    members.clear();
    if (pts.empty()) return;
    long long hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = LLONG_MAX, hi[a] = LLONG_MIN;
    std::vector<long long> cell(pts.size());
    for (const physics::Vec3& x : pts) {
      const long long c[3] = {cube(x.x, d), cube(x.y, d), cube(x.z, d)};
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
    }
    for (int a = 0; a < 3; ++a) n[a] = hi[a] - lo[a] + 1;
    for (std::size_t m = 0; m < pts.size(); ++m)
      cell[m] = index(cube(pts[m].x, d), cube(pts[m].y, d), cube(pts[m].z, d));
    start.assign(static_cast<std::size_t>(n[0] * n[1] * n[2]) + 1, 0);
    for (long long c : cell) ++start[static_cast<std::size_t>(c) + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    members.resize(pts.size());
    std::vector<long long> fill(start.begin(), start.end() - 1);
    for (std::size_t m = 0; m < pts.size(); ++m)
      members[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell[m])]++)] = static_cast<int>(m);
  }
  long long index(long long i, long long j, long long k) const {
    return ((k - lo[2]) * n[1] + (j - lo[1])) * n[0] + (i - lo[0]);
  }
  template <class F>
  void near(const physics::Vec3& x, F f) const {
    if (members.empty()) return;
    const long long c[3] = {cube(x.x, d), cube(x.y, d), cube(x.z, d)};
    for (long long i = c[0] - 1; i <= c[0] + 1; ++i)
      for (long long j = c[1] - 1; j <= c[1] + 1; ++j)
        for (long long k = c[2] - 1; k <= c[2] + 1; ++k) {
          if (i < lo[0] || i >= lo[0] + n[0] || j < lo[1] || j >= lo[1] + n[1] || k < lo[2] || k >= lo[2] + n[2])
            continue;
          const std::size_t q = static_cast<std::size_t>(index(i, j, k));
          for (long long e = start[q]; e < start[q + 1]; ++e) f(members[static_cast<std::size_t>(e)]);
        }
  }
};

// Moves the rubble blocks of `sites` (rigidly, each by one shift) until no two bodies overlap
// by more than kRelaxTolerance d: each sweep moves a block by kRelaxGain times the sum of the
// pushes that would part its n overlapping pairs over sqrt(n) (a push: half of the overlap
// against another block, all of it against a `fixed` point: the sheet and the consolidated
// layer). The sweeps are Jacobi steps (every push from the positions at the sweep's start),
// parallel over the blocks; each block sums its pushes in its particles' order, so that the
// result does not depend on the threads.
void relax_blocks(std::vector<RubbleSite>& sites, const std::vector<physics::Vec3>& fixed, double d) {
  CubeGrid still;
  still.build(fixed, d);
  std::vector<std::size_t> rubble;
  for (std::size_t k = 0; k < sites.size(); ++k)
    if (sites[k].part != kConsolidated) rubble.push_back(k);
  // Blocks numbered by first appearance; each block's rubble particles in increasing order.
  std::unordered_map<std::uint64_t, int> number;
  std::vector<int> block_of(rubble.size());
  for (std::size_t m = 0; m < rubble.size(); ++m)
    block_of[m] = number.emplace(sites[rubble[m]].block, static_cast<int>(number.size())).first->second;
  const int blocks = static_cast<int>(number.size());
  std::vector<int> first(static_cast<std::size_t>(blocks) + 1, 0), members(rubble.size());
  for (int b : block_of) ++first[static_cast<std::size_t>(b) + 1];
  std::partial_sum(first.begin(), first.end(), first.begin());
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (std::size_t m = 0; m < rubble.size(); ++m)
      members[static_cast<std::size_t>(fill[static_cast<std::size_t>(block_of[m])]++)] = static_cast<int>(m);
  }
  const double d2 = d * d, tol = kRelaxTolerance * d;
  std::vector<physics::Vec3> x(rubble.size()), push(static_cast<std::size_t>(blocks));
  std::vector<int> pushes(static_cast<std::size_t>(blocks));
  CubeGrid moving;
  for (int sweep = 0; sweep < kRelaxSweeps; ++sweep) {
    for (std::size_t m = 0; m < rubble.size(); ++m) x[m] = sites[rubble[m]].x;
    moving.build(x, d);
    double worst = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(max : worst)
    for (int b = 0; b < blocks; ++b) {
      physics::Vec3 sum{0, 0, 0};
      int count = 0;
      for (int e = first[static_cast<std::size_t>(b)]; e < first[static_cast<std::size_t>(b) + 1]; ++e) {
        const physics::Vec3 a = x[static_cast<std::size_t>(members[static_cast<std::size_t>(e)])];
        auto part = [&](const physics::Vec3& y, double share) {
          const physics::Vec3 dx = a - y;
          const double r2 = physics::norm2(dx);
          if (!(r2 < d2) || r2 == 0) return;
          const double r = std::sqrt(r2), o = d - r;
          worst = std::max(worst, o);
          sum = sum + (share * o / r) * dx;
          ++count;
        };
        still.near(a, [&](int id) { part(fixed[static_cast<std::size_t>(id)], 1.0); });
        moving.near(a, [&](int id) {
          if (block_of[static_cast<std::size_t>(id)] != b) part(x[static_cast<std::size_t>(id)], 0.5);
        });
      }
      push[static_cast<std::size_t>(b)] = sum;
      pushes[static_cast<std::size_t>(b)] = count;
    }
    if (worst <= tol) return;
#pragma omp parallel for schedule(static)
    for (std::size_t m = 0; m < rubble.size(); ++m) {
      const std::size_t b = static_cast<std::size_t>(block_of[m]);
      if (pushes[b] > 0) sites[rubble[m]].x = x[m] + (kRelaxGain / std::sqrt(static_cast<double>(pushes[b]))) * push[b];
    }
  }
}

// Moves the turned or refilled blocks apart (relax_blocks, against the `fixed` points and the
// body's sites) and leaves out what then lies outside its part's outline.
void relax_and_shape(std::vector<RubbleSite>& sites, const std::vector<physics::Vec3>& fixed, double d,
                     const std::function<bool(int, const physics::Vec3&)>& inside) {
  std::vector<physics::Vec3> still = fixed;
  for (const RubbleSite& st : sites)
    if (st.part == 0) still.push_back(st.x);
  relax_blocks(sites, still, d);
  std::vector<RubbleSite> shaped;
  for (const RubbleSite& st : sites)
    if (st.part == 0 || inside(st.part, st.x)) shaped.push_back(st);
  sites.swap(shaped);
}

int remove_overlaps(std::vector<RubbleSite>& sites, const std::vector<physics::Vec3>& fixed, double d,
                    std::uint64_t seed, double slack = 0.0) {
  // No overlap between bodies: a rubble particle closer than (1 - slack) diameters to a fixed
  // point, a particle of the body (part 0) or one of another block is left out (blocks in a
  // random order, so that no block is favoured).
  PointGrid grid{d, {}};
  std::vector<std::pair<physics::Vec3, std::uint64_t>> placed;
  constexpr std::uint64_t kBody = ~0ull;
  auto place = [&](const physics::Vec3& x, std::uint64_t body) {
    grid.add(x, static_cast<int>(placed.size()));
    placed.push_back({x, body});
  };
  for (const physics::Vec3& x : fixed) place(x, kBody);
  for (const RubbleSite& st : sites)
    if (st.part == 0) place(st.x, kBody);
  std::vector<std::size_t> order;
  for (std::size_t k = 0; k < sites.size(); ++k)
    if (sites[k].part != 0) order.push_back(k);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return mix(sites[x].block ^ seed) < mix(sites[y].block ^ seed);
  });
  const double clear2 = d * d * (1.0 - slack) * (1.0 - slack) * (1.0 - 1e-9);
  std::vector<bool> drop(sites.size(), false);
  int removed = 0;
  for (std::size_t k : order) {
    const physics::Vec3 x = sites[k].x;
    bool overlaps = false;
    grid.near(x, [&](int id) {
      const auto& [y, body] = placed[static_cast<std::size_t>(id)];
      overlaps = overlaps || (body != sites[k].block && physics::norm2(y - x) < clear2);
    });
    if (overlaps) {
      drop[k] = true;
      ++removed;
    } else {
      place(x, sites[k].block);
    }
  }
  std::vector<RubbleSite> kept;
  for (std::size_t k = 0; k < sites.size(); ++k)
    if (!drop[k]) kept.push_back(sites[k]);
  sites.swap(kept);
  return removed;
}

}  // namespace

std::uint64_t rubble_block(double x, double y, double z, double block_size, std::uint64_t seed) {
  return BlockSeeds{block_size, seed}.nearest(x, y, z);
}

std::vector<std::uint64_t> blocks_to_remove(const std::vector<std::uint64_t>& site_blocks, double keep_share,
                                            std::uint64_t seed) {
  std::unordered_map<std::uint64_t, long long> block_sites;
  for (std::uint64_t b : site_blocks) ++block_sites[b];
  std::vector<std::uint64_t> order;
  for (const auto& [id, n] : block_sites) order.push_back(id);
  std::sort(order.begin(), order.end(), [&](std::uint64_t x, std::uint64_t y) {
    const std::uint64_t hx = mix(x ^ seed), hy = mix(y ^ seed);
    return hx != hy ? hx < hy : x < y;
  });
  const double total = static_cast<double>(site_blocks.size());
  double removed = 0;
  std::vector<std::uint64_t> gone;
  for (std::uint64_t id : order) {
    const double n = static_cast<double>(block_sites[id]);
    if (std::abs(total - removed - n - keep_share * total) > std::abs(total - removed - keep_share * total)) break;
    removed += n;
    gone.push_back(id);
  }
  return gone;
}

std::array<double, 9> block_rotation(std::uint64_t block, double tilt_deg, std::uint64_t seed) {
  const std::uint64_t hb = mix(block ^ mix(seed + 0x51ED27ull));
  // Axis uniform on the sphere (Archimedes: z uniform in [-1, 1], longitude uniform).
  const double z = 2.0 * unit(mix(hb + 1)) - 1.0, lon = 2.0 * M_PI * unit(mix(hb + 2));
  const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double ax = rho * std::cos(lon), ay = rho * std::sin(lon), az = z;
  const double th = (2.0 * unit(mix(hb + 3)) - 1.0) * tilt_deg * M_PI / 180.0;
  const double c = std::cos(th), sn = std::sin(th), k = 1.0 - c;                // Rodrigues' formula
  return {c + ax * ax * k,       ax * ay * k - az * sn, ax * az * k + ay * sn,  //
          ay * ax * k + az * sn, c + ay * ay * k,       ay * az * k - ax * sn,  //
          az * ax * k - ay * sn, az * ay * k + ax * sn, c + az * az * k};
}

std::array<double, 9> random_rotation(std::uint64_t block, std::uint64_t seed) {
  const std::uint64_t hb = mix(block ^ mix(seed + 0xA11CE5ull));
  const double u1 = unit(mix(hb + 1)), u2 = 2.0 * M_PI * unit(mix(hb + 2)), u3 = 2.0 * M_PI * unit(mix(hb + 3));
  const double a = std::sqrt(1.0 - u1), c = std::sqrt(u1);  // Shoemake (1992): q uniform on S^3
  const double w = a * std::sin(u2), x = a * std::cos(u2), y = c * std::sin(u3), z = c * std::cos(u3);
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),  //
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),  //
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

int fill_blocks_randomly(std::vector<RubbleSite>& sites, const std::vector<physics::Vec3>& fixed, double d,
                         double block_size, std::uint64_t seed,
                         const std::function<bool(int, const physics::Vec3&)>& inside) {
  const BlockSeeds seeds{block_size, seed};
  // The blocks in order of first appearance, each with the parts its sites had.
  std::vector<std::uint64_t> order;
  std::vector<physics::Vec3> centre;
  std::unordered_map<std::uint64_t, std::vector<int>> parts;
  std::vector<RubbleSite> out;
  for (const RubbleSite& st : sites) {
    if (st.part == 0) {
      out.push_back(st);
      continue;
    }
    auto [it, fresh] = parts.try_emplace(st.block);
    if (fresh) {
      order.push_back(st.block);
      centre.emplace_back();
      seeds.nearest(st.x.x, st.x.y, st.x.z, centre.back());
    }
    if (std::find(it->second.begin(), it->second.end(), st.part) == it->second.end()) it->second.push_back(st.part);
  }
  // A point's nearest seed lies within its own cube's, at most 0.9 b along each axis away.
  const double reach = std::sqrt(3.0) * 0.9 * block_size + d;
  const double row = d * std::sqrt(3.0) / 2.0, layer = d * std::sqrt(2.0 / 3.0);
  const int ni = static_cast<int>(std::ceil(reach / d)) + 1, nj = static_cast<int>(std::ceil(reach / row)) + 1,
            nk = static_cast<int>(std::ceil(reach / layer)) + 1;
  std::vector<std::vector<RubbleSite>> fill(order.size());
#pragma omp parallel for schedule(dynamic, 8)
  for (std::size_t b = 0; b < order.size(); ++b) {
    const std::uint64_t id = order[b];
    const auto m = random_rotation(id, seed);
    const std::uint64_t h = mix(id ^ mix(seed + 0xF1A5Eull));
    const physics::Vec3 phase{unit(mix(h + 1)) * d, unit(mix(h + 2)) * row, unit(mix(h + 3)) * 2 * layer};
    const std::vector<int>& mine = parts.at(id);
    for (int k = -nk; k <= nk; ++k)
      for (int j = -nj; j <= nj; ++j)
        for (int i = -ni; i <= ni; ++i) {
          // The sheet's lattice (build_sheet): rows a half diameter apart, every other layer
          // moved by half a diameter and a third of a row.
          const int odd = ((k % 2) + 2) % 2;
          const physics::Vec3 q{i * d + ((j % 2) ? 0.5 * d : 0.0) + (odd ? 0.5 * d : 0.0) - phase.x,
                                j * row + (odd ? row / 3.0 : 0.0) - phase.y, k * layer - phase.z};
          if (physics::norm2(q) > reach * reach) continue;
          const physics::Vec3 p =
              centre[b] + physics::Vec3{m[0] * q.x + m[1] * q.y + m[2] * q.z, m[3] * q.x + m[4] * q.y + m[5] * q.z,
                                        m[6] * q.x + m[7] * q.y + m[8] * q.z};
          if (seeds.nearest(p.x, p.y, p.z) != id) continue;
          for (int part : mine)
            if (inside(part, p)) {
              fill[b].push_back({p, part, id});
              break;
            }
        }
  }
  for (auto& f : fill) out.insert(out.end(), f.begin(), f.end());
  sites.swap(out);
  relax_and_shape(sites, fixed, d, inside);
  return remove_overlaps(sites, fixed, d, seed, kRelaxTolerance);
}

int loosen_blocks(std::vector<RubbleSite>& sites, const std::vector<physics::Vec3>& fixed, double d, double tilt_deg,
                  std::uint64_t seed, const std::function<bool(int, const physics::Vec3&)>& inside) {
  if (tilt_deg > 0) {
    std::unordered_map<std::uint64_t, std::pair<physics::Vec3, long long>> centre;
    for (const RubbleSite& st : sites)
      if (st.part != 0) {
        auto& c = centre[st.block];
        c.first = c.first + st.x;
        ++c.second;
      }
    std::unordered_map<std::uint64_t, std::array<double, 9>> turn;
    for (auto& [id, c] : centre) {
      c.first = (1.0 / static_cast<double>(c.second)) * c.first;
      turn[id] = block_rotation(id, tilt_deg, seed);
    }
    for (RubbleSite& st : sites) {
      if (st.part == 0) continue;
      const physics::Vec3 c = centre[st.block].first, q = st.x - c;
      const auto& m = turn[st.block];
      st.x = c + physics::Vec3{m[0] * q.x + m[1] * q.y + m[2] * q.z, m[3] * q.x + m[4] * q.y + m[5] * q.z,
                               m[6] * q.x + m[7] * q.y + m[8] * q.z};
    }
    relax_and_shape(sites, fixed, d, inside);
  }
  return remove_overlaps(sites, fixed, d, seed);
}

int freeze_settled_bonds(HostState& s, const std::vector<long long>& group, double d, double strength,
                         double freeze_gap) {
  if (!(strength > 0)) return 0;
  if (group.size() != s.size()) throw std::invalid_argument("freeze_settled_bonds: one body per particle");
  HostState probe;
  probe.x = s.x;
  bond_touching(probe, 0, d + freeze_gap);
  std::vector<BondPair> merged;
  std::vector<physics::BondState> merged_state;
  merged.reserve(s.bonds.size() + probe.bonds.size() / 4);
  merged_state.reserve(merged.capacity());
  std::size_t k = 0;
  int made = 0;
  for (const BondPair& c : probe.bonds) {
    if (group[static_cast<std::size_t>(c.i)] == group[static_cast<std::size_t>(c.j)]) continue;
    while (k < s.bonds.size() && bond_before(s.bonds[k], c)) {
      merged.push_back(s.bonds[k]);
      merged_state.push_back(s.bond_state[k++]);
    }
    if (k < s.bonds.size() && s.bonds[k].i == c.i && s.bonds[k].j == c.j) continue;  // bonded already
    BondPair b = c;
    b.rest = std::max(c.rest, d);  // an overlapping pair's bond carries the contact's compression on
    b.strength = static_cast<float>(strength);
    merged.push_back(b);
    merged_state.push_back(physics::BondState{});
    ++made;
  }
  for (; k < s.bonds.size(); ++k) {
    merged.push_back(s.bonds[k]);
    merged_state.push_back(s.bond_state[k]);
  }
  s.bonds.swap(merged);
  s.bond_state.swap(merged_state);
  return made;
}

void keep_rubble_share(std::vector<RubbleSite>& sites, double reference, double keep_share, double solid_fraction,
                       std::uint64_t seed, bool random_lattice) {
  std::vector<std::uint64_t> rubble;
  for (const RubbleSite& st : sites)
    if (st.part != 0) rubble.push_back(st.block);
  if (rubble.empty()) return;
  const double have = static_cast<double>(rubble.size()), keep = keep_share * reference;
  if (have < keep)
    throw std::invalid_argument(
        std::string("key 'ridge.porosity': the ") + (random_lattice ? "blocks' random lattices" : "turned blocks") +
        " already leave a porosity of " + std::to_string(1.0 - solid_fraction * have / reference) +
        " (ask for at least that, or " +
        (random_lattice ? "larger ridge.block_size)" : "a smaller ridge.block_tilt_deg)"));
  std::unordered_map<std::uint64_t, bool> gone;
  for (std::uint64_t id : blocks_to_remove(rubble, keep / have, seed)) gone[id] = true;
  std::vector<RubbleSite> kept;
  for (const RubbleSite& st : sites)
    if (st.part == 0 || !gone.count(st.block)) kept.push_back(st);
  sites.swap(kept);
}

int bond_bodies(HostState& s, const std::vector<long long>& group, double d, double freeze_strength,
                double freeze_gap) {
  const bool freeze = freeze_strength > 0;
  s.bonds.clear();
  s.bond_state.clear();
  bond_touching(s, 0, freeze ? d + freeze_gap : d * (1.0 + 1e-6));
  std::vector<BondPair> kept;
  std::vector<physics::BondState> kept_state;
  int freezes = 0;
  for (std::size_t k = 0; k < s.bonds.size(); ++k) {
    BondPair b = s.bonds[k];
    const bool same = group[static_cast<std::size_t>(b.i)] == group[static_cast<std::size_t>(b.j)];
    if (same && b.rest > d * (1.0 + 1e-6)) continue;  // a body's pairs beyond touching are no bonds
    if (!same) {
      if (!freeze) continue;
      b.strength = static_cast<float>(freeze_strength);
      ++freezes;
    }
    kept.push_back(b);
    kept_state.push_back(s.bond_state[k]);
  }
  s.bonds.swap(kept);
  s.bond_state.swap(kept_state);
  return freezes;
}

double lattice_solid_fraction(const SheetSpec& sheet, bool plate_model) {
  if (!plate_model) return M_PI / (3.0 * std::sqrt(2.0));
  const SheetLayout l = sheet_layout(sheet);
  return (sheet.thickness / l.layers) / (sheet.diameter * std::sqrt(2.0 / 3.0));
}

RidgeResult add_ridge(const SheetSpec& sheet, const RidgeSpec& r, double draft, bool plate_model, HostState& s) {
  const double d = sheet.diameter, rad = 0.5 * d, h = sheet.thickness;
  const double hc = r.consolidated_thickness > 0 ? r.consolidated_thickness : h;
  const double b = r.block_size > 0 ? r.block_size : h;
  if (!(r.distance > 0 && r.distance < sheet.length))
    throw std::invalid_argument(key("distance") +
                                "the ridge's axis must cross the sheet (0 < distance < sheet.length)");
  if (!(std::abs(r.angle_deg) < 60)) throw std::invalid_argument(key("angle_deg") + "within +-60 degrees");
  if (!(hc >= h)) throw std::invalid_argument(key("consolidated_thickness") + "at least the sheet's thickness");
  const double z_water = draft;                // the waterline in the sheet's frame (bottom face at 0)
  const double z_ctop = h - hc;                // the consolidated layer's bottom
  const double z_kb = z_water - r.keel_depth;  // the keel's bottom
  if (!(z_kb < z_ctop - d))
    throw std::invalid_argument(key("keel_depth") +
                                "the keel must reach at least a particle diameter below the "
                                "consolidated layer (" +
                                std::to_string(z_water - z_ctop + d) + " m below the waterline)");
  if (!(r.keel_slope_deg > 5 && r.keel_slope_deg <= 90))
    throw std::invalid_argument(key("keel_slope_deg") + "in (5, 90]");
  if (!(r.keel_bottom_width >= 0)) throw std::invalid_argument(key("keel_bottom_width") + "non-negative");
  if (!(r.sail_height >= 0)) throw std::invalid_argument(key("sail_height") + "non-negative");
  if (!(r.sail_slope_deg > 5 && r.sail_slope_deg <= 90))
    throw std::invalid_argument(key("sail_slope_deg") + "in (5, 90]");
  if (!(b >= 2 * d)) throw std::invalid_argument(key("block_size") + "at least two particle diameters");
  const double phi = lattice_solid_fraction(sheet, plate_model);
  const double keep_share = (1.0 - r.porosity) / phi;
  if (!(r.porosity > 0 && r.porosity < 1) || keep_share > 1.0)
    throw std::invalid_argument(key("porosity") + "in (" + std::to_string(std::max(0.0, 1.0 - phi)) +
                                ", 1): the lattice itself holds ice of solid fraction " + std::to_string(phi));

  const SheetLayout lay = sheet_layout(sheet);
  const double row = d * std::sqrt(3.0) / 2.0, layer = d * std::sqrt(2.0 / 3.0);
  const double e = 0.5 * (h - (lay.layers - 1) * layer);
  const double per_layer = h / lay.layers;  // each particle's share of a column's mass (plate model)
  const double ta = std::tan(r.keel_slope_deg * M_PI / 180.0), tb = std::tan(r.sail_slope_deg * M_PI / 180.0);
  const double w_top = r.keel_bottom_width + 2.0 * (z_ctop - z_kb) / ta;
  const double a = r.angle_deg * M_PI / 180.0, ca = std::cos(a), sa = std::sin(a);
  const SheetFrame frame = sheet_frame(sheet);

  RidgeResult out;
  out.keel_top_width = w_top;
  out.keel_depth = r.keel_depth;
  out.consolidated_draft_bottom = z_water - z_ctop;
  // The cross-section's area (trapezoid), per metre along the axis.
  out.keel_volume_per_m = 0.5 * (w_top + r.keel_bottom_width) * (z_ctop - z_kb);

  std::vector<RubbleSite> sites;
  const int k_lo = static_cast<int>(std::floor((z_kb - e) / layer)) - 1;
  const int k_hi = lay.layers - 1 + (r.sail_height > 0 ? static_cast<int>(std::ceil(r.sail_height / layer)) + 1 : 0);
  const BlockSeeds seeds{b, r.seed};
  long long rubble_keel = 0, rubble_sail = 0;
  for (int k = k_lo; k <= k_hi; ++k) {
    if (k >= 0 && k < lay.layers) continue;  // the sheet's own layers
    const int parity = ((k % 2) + 2) % 2;
    const double ox = parity ? 0.5 * d : 0.0, oy = parity ? row / 3.0 : 0.0;
    const double z = e + k * layer;
    for (int j = 0; j < lay.ny; ++j) {
      const double shift = std::fmod(((j % 2) ? 0.5 * d : 0.0) + ox, d);
      const int count = static_cast<int>(std::floor((sheet.length - shift) / d + 1e-9));
      for (int i = 0; i < count; ++i) {
        const double u = sheet.offset_along + rad + shift + i * d, v = sheet.offset_across + rad + oy + j * row;
        const double sn = std::abs((u - r.distance) * ca + (v - 0.5 * sheet.width) * sa);  // from the axis
        int part;
        // A site stands for its lattice cell (a layer high): it belongs to the part that holds
        // its centre, so that the parts' cells tile the asked shapes without bias.
        if (k < 0 && z >= z_ctop) {
          if (sn > 0.5 * w_top) continue;
          part = kConsolidated;
        } else if (k < 0) {
          if (z < z_kb || sn > 0.5 * r.keel_bottom_width + (z - z_kb) / ta) continue;
          part = kKeel;
        } else {
          if (z > h + r.sail_height || sn > (h + r.sail_height - z) / tb) continue;
          part = kSail;
        }
        const std::uint64_t blk = part == kConsolidated ? 0 : seeds.nearest(u, v, z);
        sites.push_back({{u, v, z}, part, blk});
        (part == kKeel ? rubble_keel : rubble_sail) += part != kConsolidated;
      }
    }
  }
  if (rubble_keel == 0) throw std::invalid_argument(key("keel_depth") + "the keel holds no particle");

  auto inside = [&](int part, const physics::Vec3& q) {
    const double sn = std::abs((q.x - r.distance) * ca + (q.y - 0.5 * sheet.width) * sa);
    if (part == kKeel) return q.z >= z_kb && q.z < z_ctop && sn <= 0.5 * r.keel_bottom_width + (q.z - z_kb) / ta;
    return q.z > h - e && q.z <= h + r.sail_height && sn <= (h + r.sail_height - q.z) / tb;
  };
  // The sheet's particles near the ridge: with the consolidated layer's sites (part 0, which
  // loosen_blocks takes from `sites`), the body the blocks meet.
  std::vector<physics::Vec3> fixed;
  {
    const double reach = 0.5 * w_top + 2.0 * d + (r.sail_height > 0 ? (r.sail_height + h) / tb : 0.0);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const physics::Vec3 l = frame.to_local(sheet, s.x[i]);
      if (std::abs((l.x - r.distance) * ca + (l.y - 0.5 * sheet.width) * sa) <= reach) fixed.push_back(l);
    }
  }
  out.overlap_removed = r.random_block_lattice ? fill_blocks_randomly(sites, fixed, d, b, r.seed, inside)
                                               : loosen_blocks(sites, fixed, d, r.block_tilt_deg, r.seed, inside);

  // Porosity: whole blocks removed in a random order until the rubble keeps its share of the
  // lattice's sites in the keel's and the sail's outlines.
  keep_rubble_share(sites, static_cast<double>(rubble_keel + rubble_sail), keep_share, phi, r.seed,
                    r.random_block_lattice);

  // Append the kept sites; the sheet and the consolidated layer are one body (group -1), each
  // block its own.
  std::vector<long long> group(s.size(), -1);
  std::unordered_map<std::uint64_t, long long> block_number;
  long long keel_kept = 0;
  std::unordered_map<std::uint64_t, bool> keel_block, sail_block;
  for (const RubbleSite& st : sites) {
    const physics::Vec3 x{sheet.origin.x + st.x.x * frame.along.x + st.x.y * frame.across.x,
                          sheet.origin.y + st.x.x * frame.along.y + st.x.y * frame.across.y, sheet.origin.z + st.x.z};
    const int idx = s.add_particle(x);
    // Buoyancy slab of the particle's mass share (plate model): h / L, centred.
    s.slab_lo[idx] = s.slab_hi[idx] = static_cast<float>(0.5 * per_layer);
    if (st.part == kConsolidated) {
      group.push_back(-1);
      ++out.consolidated;
    } else {
      const auto it = block_number.emplace(st.block, static_cast<long long>(block_number.size())).first;
      group.push_back(it->second);
      if (st.part == kKeel) {
        ++out.keel;
        ++keel_kept;
        keel_block[st.block] = true;
      } else {
        ++out.sail;
        sail_block[st.block] = true;
      }
    }
  }
  out.keel_blocks = static_cast<int>(keel_block.size());
  out.sail_blocks = static_cast<int>(sail_block.size());
  out.keel_porosity = 1.0 - phi * static_cast<double>(keel_kept) / static_cast<double>(rubble_keel);
  out.freeze_bonds = bond_bodies(s, group, d, r.freeze_settled ? 0.0 : r.freeze_bond_strength, r.freeze_gap);
  out.body = std::move(group);
  return out;
}

}  // namespace icedem
