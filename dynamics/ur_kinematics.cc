// Closed-form UR kinematics. Derivation notes (frame i = DH frame i, all angles radians):
//  - Joints 2, 3, 4 rotate about z1 = (s1, -c1, 0). The wrist centre p05 = p06 - d6 z6 lies at
//    height d4 along z1, i.e. s1 p05x - c1 p05y = d4, which gives theta1 (two signs: shoulder).
//  - R16 = R01^T R06 = Rz(theta2 + theta3 + theta4) Ry(-theta5) Rz(theta6), so
//    cos(theta5) = R16(2,2), |sin(theta5)| = |(R16(0,2), R16(1,2))| (sign: wrist), and
//    theta6 = atan2(-R16(2,1), R16(2,0)) after dividing by sin(theta5).
//  - T14 = T01^-1 T06 T46^-1: its x-axis gives theta2 + theta3 + theta4 and its origin
//    (a2 c2 + a3 c23, a2 s2 + a3 s23, d4) gives the planar two-link problem for theta2, theta3
//    (two signs: elbow).
// Branch signs: shoulder_left takes +acos(d4 / r) in theta1, elbow_up takes theta3 = +acos(c3),
// wrist_flip takes theta5 = -acos(c5). Every acos is evaluated as an atan2 of (sine, cosine).
#include "ecotraj/dynamics/ur_kinematics.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <initializer_list>

namespace ecotraj::dynamics {

const char* ToString(UrIkStatus status) {
  switch (status) {
    case UrIkStatus::kOk:
      return "ok";
    case UrIkStatus::kUnreachable:
      return "unreachable";
    case UrIkStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
// Slack on acos arguments: |x| <= 1 + kAcosTol is clamped into [-1, 1], beyond is unreachable.
constexpr double kAcosTol = 1e-12;
// Max deviation of R^T R from the identity accepted as a rotation.
constexpr double kOrthonormalTol = 1e-9;
// |sin(theta5)| below this is treated as the wrist singularity (theta6 := 0).
constexpr double kWristSingularTol = 1e-12;

// sin(alpha_i), cos(alpha_i) for alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), exact.
constexpr double kSinAlpha[6] = {1.0, 0.0, 0.0, 1.0, -1.0, 0.0};
constexpr double kCosAlpha[6] = {0.0, 1.0, 1.0, 0.0, 0.0, 1.0};

// Wraps to (-pi, pi]; also turns -0.0 into +0.0.
double WrapAngle(double a) {
  double r = std::remainder(a, kTwoPi);
  if (r <= -kPi) r += kTwoPi;
  if (r > kPi) r -= kTwoPi;
  return r + 0.0;
}

// Standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha) of joint `i` (0-based).
Eigen::Isometry3d DhTransform(int i, double theta, double d, double a) {
  const double ct = std::cos(theta);
  const double st = std::sin(theta);
  const double ca = kCosAlpha[i];
  const double sa = kSinAlpha[i];
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << ct, -st * ca, st * sa,  //
      st, ct * ca, -ct * sa,            //
      0.0, sa, ca;
  t.translation() << a * ct, a * st, d;
  return t;
}

bool IsFinite(const UrGeometry& g) {
  return std::isfinite(g.d1) && std::isfinite(g.a2) && std::isfinite(g.a3) && std::isfinite(g.d4) &&
         std::isfinite(g.d5) && std::isfinite(g.d6);
}

bool IsRigid(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.linear();
  if (!r.allFinite() || !t.translation().allFinite()) return false;
  const double err = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return err <= kOrthonormalTol && r.determinant() > 0.0;
}

std::string Lower(const std::string& s) {
  std::string out = s;
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// One word of a branch name: *flag = true for a word in `yes`, false for one in `no`; false
// (and *flag unchanged) for any other word.
bool ReadBranchWord(const std::string& word, std::initializer_list<const char*> yes,
                    std::initializer_list<const char*> no, bool* flag) {
  const auto in = [&](std::initializer_list<const char*> words) {
    return std::any_of(words.begin(), words.end(), [&](const char* w) { return word == w; });
  };
  if (in(yes)) {
    *flag = true;
  } else if (in(no)) {
    *flag = false;
  } else {
    return false;
  }
  return true;
}

}  // namespace

UrGeometry UrGeometry::Ur5e() {
  UrGeometry g;
  g.d1 = 0.1625;
  g.a2 = -0.425;
  g.a3 = -0.3922;
  g.d4 = 0.1333;
  g.d5 = 0.0997;
  g.d6 = 0.0996;
  return g;
}

std::string UrIkBranch::Name() const {
  std::string name = shoulder_left ? "left" : "right";
  name += elbow_up ? "-up" : "-down";
  name += wrist_flip ? "-flip" : "-noflip";
  return name;
}

std::optional<UrIkBranch> UrIkBranch::Parse(const std::string& name) {
  // Split into exactly three non-empty words at '-' or '_'.
  std::string words[3];
  int n = 0;
  for (char c : Lower(name)) {
    if (c == '-' || c == '_') {
      if (words[n].empty() || ++n == 3) return std::nullopt;
    } else {
      words[n] += c;
    }
  }
  if (n != 2 || words[2].empty()) return std::nullopt;

  UrIkBranch b;
  if (!ReadBranchWord(words[0], {"left", "lefty"}, {"right", "righty"}, &b.shoulder_left) ||
      !ReadBranchWord(words[1], {"up", "above"}, {"down", "below"}, &b.elbow_up) ||
      !ReadBranchWord(words[2], {"flip"}, {"noflip"}, &b.wrist_flip)) {
    return std::nullopt;
  }
  return b;
}

std::array<UrIkBranch, 8> UrIkBranch::All() {
  // Order: shoulder left before right, elbow up before down, wrist noflip before flip.
  std::array<UrIkBranch, 8> all;
  for (int i = 0; i < 8; ++i) {
    all[i].shoulder_left = (i & 4) == 0;
    all[i].elbow_up = (i & 2) == 0;
    all[i].wrist_flip = (i & 1) != 0;
  }
  return all;
}

Eigen::Isometry3d UrForwardKinematics(const UrGeometry& geometry, const Vector6d& q) {
  const double d[6] = {geometry.d1, 0.0, 0.0, geometry.d4, geometry.d5, geometry.d6};
  const double a[6] = {0.0, geometry.a2, geometry.a3, 0.0, 0.0, 0.0};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) t = t * DhTransform(i, q[i], d[i], a[i]);
  return t;
}

UrIkStatus UrInverseKinematics(const UrGeometry& geometry, const Eigen::Isometry3d& target,
                               const UrIkBranch& branch, Vector6d* q) {
  if (q == nullptr || !IsFinite(geometry) || !IsRigid(target)) return UrIkStatus::kInvalidInput;
  const UrGeometry& g = geometry;
  const Eigen::Matrix3d r06 = target.linear();
  const Eigen::Vector3d p06 = target.translation();

  // theta1 = atan2(p05y, p05x) + pi/2 +- acos(d4 / r).
  const Eigen::Vector3d p05 = p06 - g.d6 * r06.col(2);
  const double r = std::hypot(p05.x(), p05.y());
  const double abs_d4 = std::abs(g.d4);
  if (abs_d4 > r * (1.0 + kAcosTol)) return UrIkStatus::kUnreachable;
  const double sin_acos1 = std::sqrt(std::max(0.0, (r - abs_d4) * (r + abs_d4)));
  const double acos1 = std::atan2(sin_acos1, g.d4);
  const double theta1 =
      std::atan2(p05.y(), p05.x()) + 0.5 * kPi + (branch.shoulder_left ? acos1 : -acos1);

  // R16 = Rz(theta234) Ry(-theta5) Rz(theta6).
  const Eigen::Isometry3d t01 = DhTransform(0, theta1, g.d1, 0.0);
  const Eigen::Matrix3d r16 = t01.linear().transpose() * r06;
  const double c5 = r16(2, 2);
  const double abs_s5 = std::hypot(r16(0, 2), r16(1, 2));
  const double sign5 = branch.wrist_flip ? -1.0 : 1.0;
  const double theta5 = std::atan2(sign5 * abs_s5, c5);
  const double theta6 =
      abs_s5 < kWristSingularTol ? 0.0 : std::atan2(-sign5 * r16(2, 1), sign5 * r16(2, 0));

  // T14 = T01^-1 T06 (T45 T56)^-1.
  const Eigen::Isometry3d t46 =
      DhTransform(4, theta5, g.d5, 0.0) * DhTransform(5, theta6, g.d6, 0.0);
  const Eigen::Isometry3d t14 = t01.inverse() * target * t46.inverse();
  const double theta234 = std::atan2(t14.linear()(1, 0), t14.linear()(0, 0));
  const double px = t14.translation().x();
  const double py = t14.translation().y();

  // Planar two-link: |p|^2 = a2^2 + a3^2 + 2 a2 a3 cos(theta3).
  const double den = 2.0 * g.a2 * g.a3;
  if (den == 0.0) return UrIkStatus::kUnreachable;
  const double len = std::hypot(px, py);
  const double c3 = (len * len - g.a2 * g.a2 - g.a3 * g.a3) / den;
  if (std::abs(c3) > 1.0 + kAcosTol) return UrIkStatus::kUnreachable;
  // (1 - c3)(1 + c3) den^2 = ((a2 + a3)^2 - len^2) (len^2 - (a2 - a3)^2), in factored form.
  const double sum = std::abs(g.a2 + g.a3);
  const double diff = std::abs(g.a2 - g.a3);
  const double s3_den =
      std::sqrt(std::max(0.0, (sum - len) * (sum + len) * (len - diff) * (len + diff)));
  const double theta3 = std::atan2(branch.elbow_up ? s3_den : -s3_den, c3 * std::abs(den));
  const double theta2 =
      std::atan2(py, px) - std::atan2(g.a3 * std::sin(theta3), g.a2 + g.a3 * std::cos(theta3));
  const double theta4 = theta234 - theta2 - theta3;

  *q << WrapAngle(theta1), WrapAngle(theta2), WrapAngle(theta3), WrapAngle(theta4),
      WrapAngle(theta5), WrapAngle(theta6);
  return UrIkStatus::kOk;
}

}  // namespace ecotraj::dynamics
