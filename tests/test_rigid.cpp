// Rigid transforms: validation, composition, inverse, motion compensation.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "mvp/camera/rigid.hpp"

namespace {

template <class S>
mvp::Mat3<S> random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q.toRotationMatrix().cast<S>();
}

template <class S>
mvp::Mat4<S> random_rigid_matrix(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-10, 10);
  mvp::Mat4<S> m = mvp::Mat4<S>::Identity();
  m.template topLeftCorner<3, 3>() = random_rotation<S>(rng);
  m.template topRightCorner<3, 1>() = mvp::Vec3d(u(rng), u(rng), u(rng)).cast<S>();
  return m;
}

template <class S>
std::string message_of(const mvp::Mat4<S>& m) {
  try {
    (void)mvp::Rigid3<S>::from_matrix(m, "T_test");
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

template class mvp::Rigid3<float>;
template class mvp::Rigid3<double>;

TEST_CASE_TEMPLATE("Rigid3 accepts rigid matrices and round-trips them", S, float, double) {
  std::mt19937 rng(1);
  for (int i = 0; i < 100; ++i) {
    const mvp::Mat4<S> m = random_rigid_matrix<S>(rng);
    const auto t = mvp::Rigid3<S>::from_matrix(m);
    CHECK((t.matrix() - m).cwiseAbs().maxCoeff() == S(0));
  }
}

TEST_CASE_TEMPLATE("Rigid3 composition and inverse match 4x4 matrix algebra", S, float, double) {
  std::mt19937 rng(2);
  const S tol = std::is_same_v<S, float> ? S(1e-4) : S(1e-12);
  for (int i = 0; i < 100; ++i) {
    const mvp::Mat4<S> a = random_rigid_matrix<S>(rng), b = random_rigid_matrix<S>(rng);
    const auto ta = mvp::Rigid3<S>::from_matrix(a), tb = mvp::Rigid3<S>::from_matrix(b);
    CHECK(((ta * tb).matrix() - a * b).cwiseAbs().maxCoeff() < tol);
    CHECK((ta.inverse().matrix() - a.inverse()).cwiseAbs().maxCoeff() < tol);
    CHECK(((ta * ta.inverse()).matrix() - mvp::Mat4<S>::Identity()).cwiseAbs().maxCoeff() < tol);
    const mvp::Vec3<S> p(S(1.5), S(-2), S(3));
    const mvp::Vec4<S> ph = a * mvp::Vec4<S>(p.x(), p.y(), p.z(), 1);
    CHECK((ta * p - ph.template head<3>()).cwiseAbs().maxCoeff() < tol);
  }
}

TEST_CASE_TEMPLATE("Rigid3 rejects what is not a rigid transform, naming the problem", S, float,
                   double) {
  std::mt19937 rng(3);
  const mvp::Mat4<S> good = random_rigid_matrix<S>(rng);

  SUBCASE("scale") {
    mvp::Mat4<S> m = good;
    m.template topLeftCorner<3, 3>() *= S(1.01);
    CHECK(message_of<S>(m).find("not orthonormal") != std::string::npos);
    CHECK(message_of<S>(m).find("T_test") != std::string::npos);
  }
  SUBCASE("shear / non-orthonormal") {
    mvp::Mat4<S> m = good;
    m(0, 1) += S(0.01);
    CHECK(message_of<S>(m).find("not orthonormal") != std::string::npos);
  }
  SUBCASE("reflection") {
    mvp::Mat4<S> m = good;
    m.template block<3, 1>(0, 0) *= S(-1);
    CHECK(message_of<S>(m).find("determinant") != std::string::npos);
  }
  SUBCASE("NaN and inf") {
    mvp::Mat4<S> m = good;
    m(1, 2) = std::numeric_limits<S>::quiet_NaN();
    CHECK(message_of<S>(m).find("element (1,2)") != std::string::npos);
    m = good;
    m(2, 3) = std::numeric_limits<S>::infinity();
    CHECK(message_of<S>(m).find("not finite") != std::string::npos);
  }
  SUBCASE("bad last row") {
    mvp::Mat4<S> m = good;
    m(3, 0) = S(0.5);
    CHECK(message_of<S>(m).find("last row") != std::string::npos);
    m = good;
    m(3, 3) = S(2);
    CHECK(message_of<S>(m).find("(3,3)") != std::string::npos);
  }
  SUBCASE("within tolerance is accepted") {
    mvp::Mat4<S> m = good;
    m(0, 0) += mvp::Tolerance<S>::rigid / 10;
    CHECK(message_of<S>(m).empty());
  }
}

TEST_CASE("motion_compensated_cam_from_lidar follows the documented chain") {
  std::mt19937 rng(4);
  using R = mvp::Rigid3d;
  const R cam_from_ego = R::from_matrix(random_rigid_matrix<double>(rng));
  const R g_cam = R::from_matrix(random_rigid_matrix<double>(rng));
  const R g_lidar = R::from_matrix(random_rigid_matrix<double>(rng));
  const R ego_from_lidar = R::from_matrix(random_rigid_matrix<double>(rng));
  const mvp::Mat4d expected =
      cam_from_ego.matrix() * g_cam.matrix().inverse() * g_lidar.matrix() * ego_from_lidar.matrix();
  const R got =
      mvp::motion_compensated_cam_from_lidar(cam_from_ego, g_cam, g_lidar, ego_from_lidar);
  CHECK((got.matrix() - expected).cwiseAbs().maxCoeff() < 1e-9);
  // A static rig (same ego pose at both times) reduces to cam_from_ego * ego_from_lidar.
  const R fixed =
      mvp::motion_compensated_cam_from_lidar(cam_from_ego, g_lidar, g_lidar, ego_from_lidar);
  CHECK((fixed.matrix() - (cam_from_ego * ego_from_lidar).matrix()).cwiseAbs().maxCoeff() < 1e-9);
}
