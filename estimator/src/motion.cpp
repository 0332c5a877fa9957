#include "standcal/estimator/motion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace standcal::estimator {

Status MotionOptions::Validate() const {
  for (int i = 0; i < 2; ++i) {
    if (!(speed_deg_s[i] > 0)) return InvalidArgument("plan.speed_deg_s: each axis' speed must be > 0 deg/s");
    if (!(accel_deg_s2[i] > 0))
      return InvalidArgument("plan.accel_deg_s2: each axis' acceleration must be > 0 deg/s^2");
  }
  if (!(settle_s >= 0)) return InvalidArgument("plan.settle_s must be >= 0");
  if (!(dwell_s >= 0)) return InvalidArgument("plan.dwell_s must be >= 0");
  if (!(block_settle_s >= 0)) return InvalidArgument("the block settle time must be >= 0");
  return OkStatus();
}

double TrapezoidMoveTime(double d, double v, double a) {
  d = std::abs(d);
  if (d == 0) return 0;
  if (d >= v * v / a) return d / v + v / a;
  return 2 * std::sqrt(d / a);
}

double MoveTime(const MotionOptions& m, double a0, double b0, double a1, double b1) {
  return std::max(TrapezoidMoveTime(a1 - a0, m.speed_deg_s[0], m.accel_deg_s2[0]),
                  TrapezoidMoveTime(b1 - b0, m.speed_deg_s[1], m.accel_deg_s2[1]));
}

RunTime ExpectedRunTime(const std::vector<std::pair<double, double>>& points, const MotionOptions& m) {
  RunTime r;
  double a = 0, b = 0;
  for (const auto& [pa, pb] : points) {
    r.moves_s += MoveTime(m, a, b, pa, pb);
    a = pa;
    b = pb;
  }
  r.positions = int(points.size());
  return WithPerPositionTimes(r, m);
}

RunTime WithPerPositionTimes(const RunTime& in, const MotionOptions& m) {
  RunTime r = in;
  r.settle_s = m.settle_s * r.positions;
  r.dwell_s = m.dwell_s * r.positions;
  r.block_settle_s = m.block_settle_s * r.positions;
  r.total_s = r.moves_s + r.settle_s + r.block_settle_s + r.dwell_s;
  return r;
}

double PathCost(const CostMatrix& c, const std::vector<int>& order) {
  double s = 0;
  int prev = 0;
  for (int v : order) {
    s += c[prev][v];
    prev = v;
  }
  return s;
}

std::vector<int> NearestNeighbourOrder(const CostMatrix& c) {
  const int n = int(c.size()) - 1;
  std::vector<int> order;
  std::vector<bool> used(n + 1, false);
  int here = 0;
  for (int step = 0; step < n; ++step) {
    int best = -1;
    for (int v = 1; v <= n; ++v)
      if (!used[v] && (best < 0 || c[here][v] < c[here][best])) best = v;
    used[best] = true;
    order.push_back(best);
    here = best;
  }
  return order;
}

namespace {
constexpr double kEps = 1e-9;

// One pass of 2-opt on the open path (node 0 fixed in front, free end).
bool TwoOptPass(const CostMatrix& c, std::vector<int>& o) {
  const int n = int(o.size());
  bool improved = false;
  for (int i = 0; i < n - 1; ++i)
    for (int k = i + 1; k < n; ++k) {
      const int before = i == 0 ? 0 : o[i - 1];
      const double old_cost = c[before][o[i]] + (k + 1 < n ? c[o[k]][o[k + 1]] : 0);
      const double new_cost = c[before][o[k]] + (k + 1 < n ? c[o[i]][o[k + 1]] : 0);
      if (new_cost < old_cost - kEps) {
        std::reverse(o.begin() + i, o.begin() + k + 1);
        improved = true;
      }
    }
  return improved;
}

// Or-opt: move a segment of length 1–3 elsewhere, possibly reversed (O(1) deltas).
bool OrOptPass(const CostMatrix& c, std::vector<int>& o) {
  const int n = int(o.size());
  for (int len = 1; len <= 3 && len < n; ++len)
    for (int i = 0; i + len <= n; ++i) {
      const int prev = i == 0 ? 0 : o[i - 1];
      const int next = i + len < n ? o[i + len] : -1;
      const int s0 = o[i], s1 = o[i + len - 1];
      const double removed = c[prev][s0] + (next >= 0 ? c[s1][next] - c[prev][next] : 0.0);
      // The segment's inner cost is the same in either direction (symmetric costs).
      std::vector<int> rest;
      rest.reserve(n - len);
      rest.insert(rest.end(), o.begin(), o.begin() + i);
      rest.insert(rest.end(), o.begin() + i + len, o.end());
      const int m = int(rest.size());
      for (int pos = 0; pos <= m; ++pos) {
        if (pos == i) continue;
        const int a = pos == 0 ? 0 : rest[pos - 1];
        const int b = pos < m ? rest[pos] : -1;
        for (int rev = 0; rev < 2; ++rev) {
          const int first = rev ? s1 : s0, last = rev ? s0 : s1;
          const double added = c[a][first] + (b >= 0 ? c[last][b] - c[a][b] : 0.0);
          if (added < removed - kEps) {
            std::vector<int> seg(o.begin() + i, o.begin() + i + len);
            if (rev) std::reverse(seg.begin(), seg.end());
            rest.insert(rest.begin() + pos, seg.begin(), seg.end());
            o = std::move(rest);
            return true;
          }
        }
      }
    }
  return false;
}

std::vector<int> HeldKarp(const CostMatrix& c) {
  const int n = int(c.size()) - 1;
  const int full = 1 << n;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dp(size_t(full) * n, inf);
  std::vector<int> parent(size_t(full) * n, -1);
  for (int v = 0; v < n; ++v) dp[size_t(1 << v) * n + v] = c[0][v + 1];
  for (int mask = 1; mask < full; ++mask)
    for (int v = 0; v < n; ++v) {
      const double here = dp[size_t(mask) * n + v];
      if (!(mask & (1 << v)) || here == inf) continue;
      for (int w = 0; w < n; ++w) {
        if (mask & (1 << w)) continue;
        const int next = mask | (1 << w);
        const double cost = here + c[v + 1][w + 1];
        if (cost < dp[size_t(next) * n + w]) {
          dp[size_t(next) * n + w] = cost;
          parent[size_t(next) * n + w] = v;
        }
      }
    }
  int end = 0;
  for (int v = 1; v < n; ++v)
    if (dp[size_t(full - 1) * n + v] < dp[size_t(full - 1) * n + end]) end = v;
  std::vector<int> order;
  for (int mask = full - 1, v = end; v >= 0;) {
    order.push_back(v + 1);
    const int p = parent[size_t(mask) * n + v];
    mask &= ~(1 << v);
    v = p;
  }
  std::reverse(order.begin(), order.end());
  return order;
}
}  // namespace

std::vector<int> ImproveOrder(const CostMatrix& c, std::vector<int> order) {
  for (int guard = 0; guard < 10000; ++guard) {
    bool changed = false;
    while (TwoOptPass(c, order)) changed = true;
    if (OrOptPass(c, order)) changed = true;
    if (!changed) break;
  }
  return order;
}

std::vector<int> BestOrder(const CostMatrix& c, int iterations) {
  const int n = int(c.size()) - 1;
  if (n <= 0) return {};
  if (n <= 12) return HeldKarp(c);
  std::vector<int> best = ImproveOrder(c, NearestNeighbourOrder(c));
  double best_cost = PathCost(c, best);
  std::mt19937 rng(12345);
  std::vector<int> current = best;
  double current_cost = best_cost;
  for (int it = 0; it < iterations; ++it) {
    // Double bridge on the open path: A B C D -> A C B D.
    std::vector<int> cut{int(rng() % n), int(rng() % n), int(rng() % n)};
    std::sort(cut.begin(), cut.end());
    if (cut[0] == cut[1] || cut[1] == cut[2]) continue;
    std::vector<int> kicked(current.begin(), current.begin() + cut[0]);
    kicked.insert(kicked.end(), current.begin() + cut[1], current.begin() + cut[2]);
    kicked.insert(kicked.end(), current.begin() + cut[0], current.begin() + cut[1]);
    kicked.insert(kicked.end(), current.begin() + cut[2], current.end());
    kicked = ImproveOrder(c, std::move(kicked));
    const double cost = PathCost(c, kicked);
    if (cost < current_cost - kEps) {
      current = std::move(kicked);
      current_cost = cost;
      if (cost < best_cost - kEps) {
        best = current;
        best_cost = cost;
      }
    }
  }
  return best;
}

std::vector<int> OrderPointsForMoveTime(const std::vector<std::pair<double, double>>& points,
                                        const MotionOptions& motion) {
  const int n = int(points.size());
  CostMatrix c(n + 1, std::vector<double>(n + 1, 0.0));
  auto at = [&](int i) { return i == 0 ? std::pair<double, double>{0, 0} : points[i - 1]; };
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) c[i][j] = MoveTime(motion, at(i).first, at(i).second, at(j).first, at(j).second);
  std::vector<int> order = BestOrder(c, n > 60 ? 300 : 2000);
  for (int& v : order) --v;
  return order;
}

}  // namespace standcal::estimator
