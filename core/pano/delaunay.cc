#include "core/pano/delaunay.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace panoptes::pano {
namespace {

// (q - p) x (r - p) > 0: r lies to the left of p -> q in x-right, y-up terms. Every triangle turns
// the other way (the hull too): a point p outside sees hull edge q -> r when Turns(p, q, r).
bool Turns(const cv::Point2d& p, const cv::Point2d& q, const cv::Point2d& r) {
  return (q.y - p.y) * (r.x - q.x) - (q.x - p.x) * (r.y - q.y) < 0;
}

// Whether p lies inside the circumcircle of a, b, c (turning as the triangles).
bool InCircle(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c, const cv::Point2d& p) {
  const double dx = a.x - p.x, dy = a.y - p.y, ex = b.x - p.x, ey = b.y - p.y, fx = c.x - p.x, fy = c.y - p.y;
  const double ap = dx * dx + dy * dy, bp = ex * ex + ey * ey, cp = fx * fx + fy * fy;
  return dx * (ey * cp - bp * fy) - dy * (ex * cp - bp * fx) + ap * (ex * fy - ey * fx) < 0;
}

// The circumcentre of a, b, c less a (infinite or NaN for collinear points).
cv::Point2d CircumOffset(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
  const double dx = b.x - a.x, dy = b.y - a.y, ex = c.x - a.x, ey = c.y - a.y;
  const double bl = dx * dx + dy * dy, cl = ex * ex + ey * ey, d = 0.5 / (dx * ey - dy * ex);
  return {(ey * bl - dy * cl) * d, (dx * cl - ex * bl) * d};
}

// The triangulation under construction: triangle t's corners are vertex[3t..3t+2], half-edge e
// runs from vertex[e] to vertex[next(e)], twin[e] is the opposite half-edge (-1 on the hull).
class Sweep {
 public:
  explicit Sweep(const std::vector<cv::Point2d>& p) : p_(p) {}

  std::vector<std::array<int, 3>> Run() {
    const int n = int(p_.size());
    // The points with finite coordinates (no other is a vertex).
    std::vector<int> order;
    order.reserve(size_t(n));
    for (int i = 0; i < n; ++i)
      if (std::isfinite(p_[size_t(i)].x) && std::isfinite(p_[size_t(i)].y)) order.push_back(i);
    if (order.size() < 3) return {};
    // The seed: the point nearest the centre of the bounding box, its nearest neighbour, and the
    // point making the smallest circumcircle with both.
    double x0 = p_[size_t(order[0])].x, x1 = x0, y0 = p_[size_t(order[0])].y, y1 = y0;
    for (int i : order) x0 = std::min(x0, p_[i].x), x1 = std::max(x1, p_[i].x), y0 = std::min(y0, p_[i].y), y1 = std::max(y1, p_[i].y);
    const cv::Point2d mid((x0 + x1) / 2, (y0 + y1) / 2);
    auto nearest = [&](const cv::Point2d& to, int other) {  // other: a point it must not coincide with
      int best = -1;
      double d_best = std::numeric_limits<double>::infinity();
      for (int i : order) {
        const double d = (p_[i] - to).dot(p_[i] - to);
        if (d < d_best && (other < 0 || d > 0)) best = i, d_best = d;
      }
      return best;
    };
    const int i0 = nearest(mid, -1), i1 = nearest(p_[i0], i0);
    if (i1 < 0) return {};  // every point at one position
    int i2 = -1;
    double r_best = std::numeric_limits<double>::infinity();
    for (int i : order) {
      if (i == i0 || i == i1) continue;
      const cv::Point2d o = CircumOffset(p_[i0], p_[i1], p_[i]);
      if (const double r = o.dot(o); r < r_best) i2 = i, r_best = r;
    }
    if (i2 < 0) return {};  // every point on one line
    int a = i0, b = i1, c = i2;
    if (Turns(p_[a], p_[b], p_[c])) std::swap(b, c);
    centre_ = p_[a] + CircumOffset(p_[a], p_[b], p_[c]);
    // The rest by their distance from the seed's circumcentre: each new point lies outside the hull.
    std::vector<double> dist(static_cast<size_t>(n));
    for (int i : order) dist[size_t(i)] = (p_[i] - centre_).dot(p_[i] - centre_);
    std::stable_sort(order.begin(), order.end(), [&](int u, int v) { return dist[size_t(u)] < dist[size_t(v)]; });

    // The hull: a cycle through next_ / prev_ turning as the triangles, tri_[v] the half-edge of
    // its edge from v; hash_ finds a hull vertex by its angle about the centre.
    hash_.assign(size_t(std::max(1, int(std::ceil(std::sqrt(double(n)))))), -1);
    next_.assign(size_t(n), -1), prev_.assign(size_t(n), -1), tri_.assign(size_t(n), -1);
    vertex_.reserve(size_t(6 * n)), twin_.reserve(size_t(6 * n));
    next_[a] = prev_[c] = b, next_[b] = prev_[a] = c, next_[c] = prev_[b] = a;
    tri_[a] = 0, tri_[b] = 1, tri_[c] = 2;
    hull_start_ = a;
    for (int v : {a, b, c}) hash_[Key(p_[v])] = v;
    AddTriangle(a, b, c, -1, -1, -1);

    cv::Point2d last(std::numeric_limits<double>::quiet_NaN(), 0);
    for (int i : order) {
      const cv::Point2d& q = p_[i];
      if (q == last) continue;  // a repeated position: its first point only
      last = q;
      if (i == a || i == b || i == c) continue;
      // A hull edge the point sees: from the hull vertex nearest its angle, along the hull.
      int start = 0;
      for (size_t j = 0, key = Key(q); j < hash_.size(); ++j) {
        start = hash_[(key + j) % hash_.size()];
        if (start != -1 && start != next_[start]) break;
      }
      start = prev_[start];
      int e = start;
      while (!Turns(q, p_[e], p_[next_[e]])) {
        e = next_[e];
        if (e == start) {
          e = -1;
          break;
        }
      }
      if (e == -1) continue;  // on the hull within rounding (a near repeat)
      // The first triangle, then those of the hull edges it sees on either side.
      int t = AddTriangle(e, i, next_[e], -1, -1, tri_[e]);
      tri_[i] = Legalise(t + 2);
      tri_[e] = t;
      int m = next_[e];
      while (Turns(q, p_[m], p_[next_[m]])) {
        const int nm = next_[m];
        t = AddTriangle(m, i, nm, tri_[i], -1, tri_[m]);
        tri_[i] = Legalise(t + 2);
        next_[m] = m;  // off the hull
        m = nm;
      }
      if (e == start) {
        while (Turns(q, p_[prev_[e]], p_[e])) {
          const int pe = prev_[e];
          t = AddTriangle(pe, i, e, -1, tri_[e], tri_[pe]);
          Legalise(t + 2);
          tri_[pe] = t;
          next_[e] = e;  // off the hull
          e = pe;
        }
      }
      hull_start_ = prev_[i] = e;
      next_[e] = prev_[m] = i;
      next_[i] = m;
      hash_[Key(q)] = i;
      hash_[Key(p_[e])] = e;
    }
    std::vector<std::array<int, 3>> out(vertex_.size() / 3);
    for (size_t t = 0; t < out.size(); ++t) out[t] = {vertex_[3 * t], vertex_[3 * t + 1], vertex_[3 * t + 2]};
    return out;
  }

 private:
  // The hash's bucket of a point's angle about the centre (a monotone pseudo-angle).
  size_t Key(const cv::Point2d& q) const {
    const double dx = q.x - centre_.x, dy = q.y - centre_.y, s = std::abs(dx) + std::abs(dy);
    const double r = s > 0 ? dx / s : 0, angle = (dy > 0 ? 3 - r : 1 + r) / 4;  // [0, 1]
    return size_t(std::floor(angle * double(hash_.size()))) % hash_.size();
  }
  void Link(int e, int f) {
    twin_[size_t(e)] = f;
    if (f != -1) twin_[size_t(f)] = e;
  }
  int AddTriangle(int a, int b, int c, int ta, int tb, int tc) {
    const int t = int(vertex_.size());
    vertex_.insert(vertex_.end(), {a, b, c});
    twin_.insert(twin_.end(), {-1, -1, -1});
    Link(t, ta), Link(t + 1, tb), Link(t + 2, tc);
    return t;
  }
  // Flips half-edge e's edge, and those it exposes, until every circumcircle on the way is empty;
  // returns the half-edge that ends where e's triangle's first edge began (the caller's hull edge).
  int Legalise(int e) {
    int ar = 0;
    stack_.clear();
    while (true) {
      const int b = twin_[size_t(e)], a0 = e - e % 3;
      ar = a0 + (e + 2) % 3;
      if (b == -1) {
        if (stack_.empty()) break;
        e = stack_.back(), stack_.pop_back();
        continue;
      }
      const int b0 = b - b % 3, al = a0 + (e + 1) % 3, bl = b0 + (b + 2) % 3;
      const int p0 = vertex_[size_t(ar)], pr = vertex_[size_t(e)], pl = vertex_[size_t(al)], p1 = vertex_[size_t(bl)];
      if (InCircle(p_[p0], p_[pr], p_[pl], p_[p1])) {
        vertex_[size_t(e)] = p1, vertex_[size_t(b)] = p0;
        const int hbl = twin_[size_t(bl)];
        if (hbl == -1) {  // the flipped edge was on the hull: its vertex's half-edge moves
          int v = hull_start_;
          do {
            if (tri_[v] == bl) {
              tri_[v] = e;
              break;
            }
            v = prev_[v];
          } while (v != hull_start_);
        }
        Link(e, hbl), Link(b, twin_[size_t(ar)]), Link(ar, bl);
        stack_.push_back(b0 + (b + 1) % 3);
      } else {
        if (stack_.empty()) break;
        e = stack_.back(), stack_.pop_back();
      }
    }
    return ar;
  }

  const std::vector<cv::Point2d>& p_;
  cv::Point2d centre_;
  std::vector<int> hash_, next_, prev_, tri_, vertex_, twin_, stack_;
  int hull_start_ = 0;
};

}  // namespace

std::vector<std::array<int, 3>> DelaunayTriangles(const std::vector<cv::Point2d>& points) { return Sweep(points).Run(); }

}  // namespace panoptes::pano
