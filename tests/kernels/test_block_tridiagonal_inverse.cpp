// Selected translational blocks of a block-tridiagonal inverse against a dense Eigen inverse.
#include "kernels/block_tridiagonal_inverse.hpp"

#include "tests/support/block_tridiagonal_fixtures.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

using cisim::kernels::Block6;
using cisim::kernels::BlockTridiagonal;
using cisim::kernels::BlockTridiagonalFactor;
using cisim::kernels::InverseBlocksWorkspace;

namespace {

using cisim::test::dense;

constexpr double kRelativeTolerance = 1e-10;

/// A 6x6 block of independent uniform entries in [-1, 1].
Block6 random_block(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Block6 b;
  for (int i = 0; i < 36; ++i) b.data()[i] = u(rng);
  return b;
}

/// A random, non-symmetric, block-diagonally dominant matrix of n block rows.
BlockTridiagonal dominant_matrix(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  BlockTridiagonal a;
  a.resize_and_zero(n);
  for (int i = 0; i < n; ++i) a.diagonal[i] = random_block(rng) + 8.0 * Block6::Identity();
  for (int i = 0; i + 1 < n; ++i) {
    a.lower[i] = random_block(rng);
    a.upper[i] = random_block(rng);
  }
  return a;
}

/// A beam-like tangent: a chain of n-1 random SPD 6x6 springs between consecutive nodes, stiff in
/// translation and soft in rotation, with node 0 clamped by a ground spring. SPD, and its
/// off-diagonal blocks of the inverse do not decay (like a cantilever's compliance).
BlockTridiagonal spring_chain(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  Eigen::Matrix<double, 6, 1> scale;
  scale << 30.0, 30.0, 30.0, 0.5, 0.5, 0.5;  // translations stiffer than rotations, as for a thin beam
  BlockTridiagonal a;
  a.resize_and_zero(n);
  const Block6 root = scale.cwiseSqrt().asDiagonal();
  auto spring = [&] {
    const Block6 r = random_block(rng);
    // root (R R^T + I) root is SPD with the chosen stiffness scales on its diagonal.
    return Block6(root * (r * r.transpose() + Block6::Identity()) * root);
  };
  a.diagonal[0] += spring();  // ground spring of the clamped base
  for (int e = 0; e + 1 < n; ++e) {
    const Block6 k = spring();
    a.diagonal[e] += k;
    a.diagonal[e + 1] += k;
    a.lower[e] -= k;
    a.upper[e] -= k;
  }
  return a;
}

/// A random rotation (from a normalised Gaussian quaternion), its rows an orthonormal frame.
Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized().toRotationMatrix();
}


/// The kernel's blocks, 9 k^2 values.
std::vector<double> kernel_blocks(const BlockTridiagonal& a, const std::vector<int>& rows) {
  BlockTridiagonalFactor f;
  REQUIRE(cisim::kernels::factorize(a, f));
  InverseBlocksWorkspace ws;
  ws.reserve(static_cast<int>(rows.size()));
  const std::size_t k = rows.size();
  std::vector<double> out(9 * k * k, -1.0);
  cisim::kernels::translational_inverse_blocks(f, rows, ws, out.data());
  return out;
}

/// The same blocks from a dense inverse of the assembled matrix.
std::vector<double> dense_blocks(const Eigen::MatrixXd& inverse, const std::vector<int>& rows) {
  const std::size_t k = rows.size();
  std::vector<double> out(9 * k * k);
  for (std::size_t a = 0; a < k; ++a)
    for (std::size_t b = 0; b < k; ++b)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out[9 * (a * k + b) + 3 * r + c] = inverse(6 * rows[a] + r, 6 * rows[b] + c);
  return out;
}

/// max |x - y| / max |y| (0 for empty sets): the blocks decay with distance, so an entrywise
/// relative error would measure round-off on numbers far below the scale of the inverse.
double relative_error(const std::vector<double>& x, const std::vector<double>& y) {
  double diff = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    diff = std::max(diff, std::abs(x[i] - y[i]));
    scale = std::max(scale, std::abs(y[i]));
  }
  return scale > 0.0 ? diff / scale : diff;
}

/// Sorted unique rows drawn at random from [0, n), about fraction of them.
std::vector<int> random_rows(int n, double fraction, std::mt19937_64& rng) {
  std::bernoulli_distribution pick(fraction);
  std::vector<int> rows;
  for (int i = 0; i < n; ++i)
    if (pick(rng)) rows.push_back(i);
  return rows;
}

/// The selections a test runs on a matrix of n block rows.
std::vector<std::vector<int>> selections(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<int>> s;
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  s.push_back(all);
  s.push_back({});
  s.push_back({0});
  s.push_back({n - 1});
  s.push_back({n / 2});
  if (n > 1) s.push_back({0, n - 1});
  for (int t = 0; t < 3; ++t) s.push_back(random_rows(n, 0.3, rng));
  // Adjacent pairs, as contacts between nodes a and a+1 produce, some sharing a node.
  if (n > 3) {
    std::set<int> pairs;
    std::uniform_int_distribution<int> node(0, n - 2);
    for (int c = 0; c < 4; ++c) {
      const int a = node(rng);
      pairs.insert(a);
      pairs.insert(a + 1);
    }
    s.emplace_back(pairs.begin(), pairs.end());
    s.push_back({n - 2, n - 1});
    s.push_back({0, 1, 2});
  }
  return s;
}

/// Checks every selection on matrix a against its dense inverse.
void check_against_dense(const BlockTridiagonal& a, unsigned seed) {
  const int n = a.block_rows();
  const Eigen::MatrixXd inverse = dense(a).partialPivLu().inverse();
  for (const auto& rows : selections(n, seed)) {
    INFO("n = " << n << ", k = " << rows.size() << ", first row = " << (rows.empty() ? -1 : rows.front()));
    const double error = relative_error(kernel_blocks(a, rows), dense_blocks(inverse, rows));
    INFO("relative error = " << std::scientific << error);
    CHECK(error <= kRelativeTolerance);
  }
}

}  // namespace

TEST_CASE("Translational inverse blocks of a non-symmetric matrix match a dense inverse", "[kernels][inverse]") {
  for (int n : {1, 2, 3, 7, 40}) check_against_dense(dominant_matrix(n, 300 + n), 17 + n);
}

TEST_CASE("Translational inverse blocks of an SPD spring chain match a dense inverse", "[kernels][inverse]") {
  for (int n : {1, 2, 5, 40}) check_against_dense(spring_chain(n, 500 + n), 23 + n);
}

TEST_CASE("Translational inverse blocks of an SPD spring chain are symmetric", "[kernels][inverse]") {
  const BlockTridiagonal a = spring_chain(30, 7);
  const std::vector<int> rows = {0, 3, 4, 17, 29};
  const std::vector<double> out = kernel_blocks(a, rows);
  const std::size_t k = rows.size();
  double asymmetry = 0.0, scale = 0.0;
  for (std::size_t p = 0; p < k; ++p)
    for (std::size_t q = 0; q < k; ++q)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          const double x = out[9 * (p * k + q) + 3 * r + c];
          asymmetry = std::max(asymmetry, std::abs(x - out[9 * (q * k + p) + 3 * c + r]));
          scale = std::max(scale, std::abs(x));
        }
  CHECK(asymmetry <= kRelativeTolerance * scale);
}

TEST_CASE("Delassus operator from translational inverse blocks matches H A^-1 H^T", "[kernels][inverse]") {
  for (int n : {2, 9, 40}) {
    for (const bool spd : {false, true}) {
      const BlockTridiagonal a = spd ? spring_chain(n, 900 + n) : dominant_matrix(n, 700 + n);
      std::mt19937_64 rng(n + (spd ? 1000 : 0));
      std::uniform_int_distribution<int> segment(0, n - 2);
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      // Contacts between node a and a+1 at xi, each with a random orthonormal frame (normal first).
      const int m = 6;
      std::vector<int> node(m);
      std::vector<double> xi(m);
      std::vector<Eigen::Matrix3d> frame(m);
      for (int c = 0; c < m; ++c) {
        node[c] = c == 1 ? node[0] : segment(rng);  // two contacts on one segment
        xi[c] = c == 2 ? 0.0 : unit(rng);           // one exactly at a node
        frame[c] = random_rotation(rng).transpose();
      }
      std::set<int> selected;
      for (int c = 0; c < m; ++c) selected.insert({node[c], node[c] + 1});
      const std::vector<int> rows(selected.begin(), selected.end());
      const std::vector<double> g = kernel_blocks(a, rows);
      const int k = static_cast<int>(rows.size());
      auto index_of = [&](int row) {
        return static_cast<int>(std::lower_bound(rows.begin(), rows.end(), row) - rows.begin());
      };
      auto g_block = [&](int p, int q) {
        using Block3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
        return Eigen::Map<const Block3>(g.data() + 9 * (index_of(p) * k + index_of(q)));
      };

      Eigen::MatrixXd w(3 * m, 3 * m);
      for (int c = 0; c < m; ++c)
        for (int d = 0; d < m; ++d) {
          const double wc[2] = {1.0 - xi[c], xi[c]}, wd[2] = {1.0 - xi[d], xi[d]};
          Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
          for (int p = 0; p < 2; ++p)
            for (int q = 0; q < 2; ++q) sum += wc[p] * wd[q] * g_block(node[c] + p, node[d] + q);
          w.block<3, 3>(3 * c, 3 * d) = frame[c] * sum * frame[d].transpose();
        }

      Eigen::MatrixXd h = Eigen::MatrixXd::Zero(3 * m, 6 * n);
      for (int c = 0; c < m; ++c) {
        h.block<3, 3>(3 * c, 6 * node[c]) = (1.0 - xi[c]) * frame[c];
        h.block<3, 3>(3 * c, 6 * (node[c] + 1)) = xi[c] * frame[c];
      }
      const Eigen::MatrixXd w_dense = h * dense(a).partialPivLu().solve(h.transpose());
      INFO("n = " << n << ", spd = " << spd);
      const double error = (w - w_dense).cwiseAbs().maxCoeff() / w_dense.cwiseAbs().maxCoeff();
      INFO("relative error = " << std::scientific << error);
      CHECK(error <= kRelativeTolerance);
    }
  }
}

TEST_CASE("Translational inverse blocks do not reallocate a reserved workspace", "[kernels][inverse]") {
  const BlockTridiagonal a = dominant_matrix(20, 11);
  BlockTridiagonalFactor f;
  REQUIRE(cisim::kernels::factorize(a, f));
  InverseBlocksWorkspace ws;
  ws.reserve(8);
  const Block6* storage[3] = {ws.diagonal.data(), ws.chain_upper.data(), ws.chain_lower_transposed.data()};
  std::vector<double> out(9 * 64);
  const std::vector<std::vector<int>> reused = {{1, 2, 3, 4, 10, 11, 18, 19}, {5}, {0, 19}};
  for (const std::vector<int>& rows : reused) cisim::kernels::translational_inverse_blocks(f, rows, ws, out.data());
  CHECK(ws.diagonal.data() == storage[0]);
  CHECK(ws.chain_upper.data() == storage[1]);
  CHECK(ws.chain_lower_transposed.data() == storage[2]);
  // A selection larger than the reservation grows the workspace instead of overrunning it.
  std::vector<int> all(20);
  for (int i = 0; i < 20; ++i) all[i] = i;
  out.resize(9 * 400);
  cisim::kernels::translational_inverse_blocks(f, all, ws, out.data());
  CHECK(ws.capacity() >= 20);
}
