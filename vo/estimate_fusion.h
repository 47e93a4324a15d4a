// Two estimates of one planar motion, fused by their information matrices
// (inverse covariances): x = a + (A + B)^-1 B (b - a), which is
// (A + B)^-1 (A a + B b) with the yaw difference kept small. Either matrix
// may be rank-deficient (a tile joint constrains only the direction across
// it, stripes leave the shift along them free) as long as their sum is not:
// each estimate then decides the directions the other leaves open. Pure
// computation.
#pragma once

namespace suelo::vo {

// A motion (dx, dy in metres or pixels, dyaw in radians) and its information.
struct Estimate3 {
    double x[3] = {0, 0, 0};
    double info[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
};

// Solves h x = g for a symmetric 3 x 3 h; false when h is singular (its
// determinant below 1e-12 of the product of its diagonal, or not positive).
bool solve_sym3(const double h[3][3], const double g[3], double x[3]);

// out = the fusion of a and b; false (out = a) when the sum of their
// information is singular.
bool fuse_estimates(const Estimate3& a, const Estimate3& b, Estimate3& out);

// info' = J^T info J: the information of x = f(y) carried over to y, where
// J = df/dy (the information matrix of a linear map's argument).
void pull_back_information(const double info[3][3], const double jac[3][3], double out[3][3]);

// Directions an estimate barely sees are left to the other: the
// eigenvalues of `info` (the third parameter, a rotation, scaled by
// `radius` to the unit of the other two) below `ratio` times the largest
// become zero. Quantization and aliasing leave a trace of information along
// a joint or stripes that the floor does not give.
void drop_weak_directions(double info[3][3], double radius, double ratio);
// h x = g over the directions drop_weak_directions() keeps (a
// pseudo-inverse): no step along what h does not see. False when it keeps
// none.
bool solve_pseudo3(const double h[3][3], const double g[3], double radius, double ratio,
                   double x[3]);

}  // namespace suelo::vo
