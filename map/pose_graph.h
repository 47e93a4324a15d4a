// An SE(2) pose graph: the floor map's keyframes (and the frames that closed
// a loop on them) as nodes, the odometry between consecutive ones and the
// loop closures as edges, each with its standard deviations. optimize()
// runs Gauss-Newton on the sparse normal equations (Eigen's SimplicialLDLT):
// the error of an edge i -> j measuring z is
//   e = [ R_z^T (R_i^T (t_j - t_i) - t_z) ;  theta_j - theta_i - theta_z ]
// (g2o's EdgeSE2). Fixed nodes (the map's origin, a loaded map) do not move.
// Off the real-time path: it allocates.
#pragma once

#include <cstddef>
#include <vector>

#include "base/se2.h"

namespace suelo::map {

struct GraphEdge {
    size_t from = 0, to = 0;
    Se2 measured;                              // node `to` seen from node `from`
    double sigma_xy = 1e-4, sigma_yaw = 1e-3;  // m, rad
};

class PoseGraph {
  public:
    size_t add_node(const Se2& pose, bool fixed = false);
    void add_edge(const GraphEdge& e) { edges_.push_back(e); }
    const Se2& node(size_t i) const { return nodes_[i]; }
    void set_node(size_t i, const Se2& p) { nodes_[i] = p; }
    size_t nodes() const { return nodes_.size(); }
    size_t edges() const { return edges_.size(); }
    const std::vector<GraphEdge>& edge_list() const { return edges_; }
    bool fixed(size_t i) const { return fixed_[i]; }
    // Gauss-Newton; returns the final sum of squared (whitened) errors, or
    // a negative number when the system is singular.
    double optimize(int iterations = 8);
    double chi2() const;

  private:
    std::vector<Se2> nodes_;
    std::vector<bool> fixed_;
    std::vector<GraphEdge> edges_;
};

}  // namespace suelo::map
