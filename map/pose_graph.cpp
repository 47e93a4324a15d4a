#include "map/pose_graph.h"

#include <Eigen/Sparse>
#include <cmath>

namespace suelo::map {
namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

double wrap(double a) {
    return std::remainder(a, 2 * M_PI);
}

// The edge's error and its Jacobians with respect to both nodes.
Vec3 edge_error(const Se2& xi, const Se2& xj, const Se2& z, Mat3* A, Mat3* B) {
    const double ci = std::cos(xi.yaw), si = std::sin(xi.yaw);
    const double cz = std::cos(z.yaw), sz = std::sin(z.yaw);
    Eigen::Matrix2d Ri_t, Rz_t, dRi_t;
    Ri_t << ci, si, -si, ci;
    Rz_t << cz, sz, -sz, cz;
    dRi_t << -si, ci, -ci, -si;
    const Eigen::Vector2d dt(xj.x - xi.x, xj.y - xi.y), tz(z.x, z.y);
    Vec3 e;
    e.head<2>() = Rz_t * (Ri_t * dt - tz);
    e(2) = wrap(xj.yaw - xi.yaw - z.yaw);
    if (A && B) {
        A->setZero();
        B->setZero();
        A->block<2, 2>(0, 0) = -Rz_t * Ri_t;
        A->block<2, 1>(0, 2) = Rz_t * dRi_t * dt;
        (*A)(2, 2) = -1;
        B->block<2, 2>(0, 0) = Rz_t * Ri_t;
        (*B)(2, 2) = 1;
    }
    return e;
}

Vec3 weights(const GraphEdge& e) {
    const double wxy = 1.0 / (e.sigma_xy * e.sigma_xy), wy = 1.0 / (e.sigma_yaw * e.sigma_yaw);
    return Vec3(wxy, wxy, wy);
}

void add_block(std::vector<Eigen::Triplet<double>>& t, size_t r, size_t c, const Mat3& m) {
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            t.emplace_back(static_cast<int>(3 * r + i), static_cast<int>(3 * c + j), m(i, j));
}

}  // namespace

size_t PoseGraph::add_node(const Se2& pose, bool fixed) {
    nodes_.push_back(pose);
    fixed_.push_back(fixed);
    return nodes_.size() - 1;
}

double PoseGraph::chi2() const {
    double sum = 0;
    for (const GraphEdge& e : edges_) {
        const Vec3 r = edge_error(nodes_[e.from], nodes_[e.to], e.measured, nullptr, nullptr);
        sum += r.dot(weights(e).cwiseProduct(r));
    }
    return sum;
}

// A step this small (m, rad) moves nothing the map can tell: converged.
constexpr double kConverged = 1e-7;

double PoseGraph::optimize(int iterations) {
    const size_t n = nodes_.size();
    if (n == 0) return 0;
    // The sparsity is the same every iteration: its ordering and symbolic
    // factorization once, the numeric one per iteration.
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
    for (int it = 0; it < iterations; ++it) {
        std::vector<Eigen::Triplet<double>> trip;
        trip.reserve(edges_.size() * 36 + n * 3);
        Eigen::VectorXd b = Eigen::VectorXd::Zero(static_cast<long>(3 * n));
        for (const GraphEdge& e : edges_) {
            Mat3 A, B;
            const Vec3 r = edge_error(nodes_[e.from], nodes_[e.to], e.measured, &A, &B);
            const Mat3 W = weights(e).asDiagonal();
            add_block(trip, e.from, e.from, A.transpose() * W * A);
            add_block(trip, e.from, e.to, A.transpose() * W * B);
            add_block(trip, e.to, e.from, B.transpose() * W * A);
            add_block(trip, e.to, e.to, B.transpose() * W * B);
            b.segment<3>(static_cast<long>(3 * e.from)) += A.transpose() * W * r;
            b.segment<3>(static_cast<long>(3 * e.to)) += B.transpose() * W * r;
        }
        // Fixed nodes held by a stiff prior; every node gets a faint one so
        // a node no edge reaches leaves the system regular.
        for (size_t i = 0; i < n; ++i)
            add_block(trip, i, i, Mat3::Identity() * (fixed_[i] ? 1e15 : 1e-6));
        Eigen::SparseMatrix<double> H(static_cast<long>(3 * n), static_cast<long>(3 * n));
        H.setFromTriplets(trip.begin(), trip.end());
        if (it == 0) solver.analyzePattern(H);
        solver.factorize(H);
        if (solver.info() != Eigen::Success) return -1;
        const Eigen::VectorXd dx = solver.solve(-b);
        double largest = 0;
        for (size_t i = 0; i < n; ++i) {
            if (fixed_[i]) continue;
            nodes_[i].x += dx(static_cast<long>(3 * i));
            nodes_[i].y += dx(static_cast<long>(3 * i + 1));
            nodes_[i].yaw += dx(static_cast<long>(3 * i + 2));
            largest =
                std::max(largest, dx.segment<3>(static_cast<long>(3 * i)).cwiseAbs().maxCoeff());
        }
        if (largest < kConverged) break;
    }
    return chi2();
}

}  // namespace suelo::map
