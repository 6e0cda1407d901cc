// Reading attitude quaternions in a file's convention (see attitude.h).
#include "magcal/core/attitude.h"

#include <vector>

#include "magcal/core/error.h"

namespace magcal {
namespace {

std::vector<std::string> SplitComma(std::string_view text) {
  std::vector<std::string> parts;
  std::string cur;
  for (char ch : text) {
    if (ch == ',') {
      parts.push_back(cur);
      cur.clear();
    } else if (ch != ' ') {
      cur += static_cast<char>(ch >= 'A' && ch <= 'Z' ? ch - 'A' + 'a' : ch);
    }
  }
  parts.push_back(cur);
  return parts;
}

}  // namespace

AttitudeConvention ParseAttitudeConvention(std::string_view text) {
  AttitudeConvention c;
  if (text.empty()) return c;
  for (const std::string& p : SplitComma(text)) {
    using C = AttitudeConvention;
    if (p == "scalar-first" || p == "wxyz") {
      c.order = C::Order::kScalarFirst;
    } else if (p == "scalar-last" || p == "xyzw") {
      c.order = C::Order::kScalarLast;
    } else if (p == "body-to-ref" || p == "body-to-reference") {
      c.direction = C::Direction::kBodyToReference;
    } else if (p == "ref-to-body" || p == "reference-to-body") {
      c.direction = C::Direction::kReferenceToBody;
    } else if (p == "hamilton") {
      c.algebra = C::Algebra::kHamilton;
    } else if (p == "jpl" || p == "shuster") {
      c.algebra = C::Algebra::kJpl;
    } else {
      throw InputError("attitude convention '" + std::string(text) + "': unknown part '" + p +
                       "' (expected a comma list of scalar-first|scalar-last, "
                       "body-to-ref|ref-to-body, hamilton|jpl)");
    }
  }
  return c;
}

std::string ToString(const AttitudeConvention& c) {
  using C = AttitudeConvention;
  std::string s = c.order == C::Order::kScalarFirst ? "scalar-first" : "scalar-last";
  s += c.direction == C::Direction::kBodyToReference ? ",body-to-ref" : ",ref-to-body";
  s += c.algebra == C::Algebra::kHamilton ? ",hamilton" : ",jpl";
  return s;
}

Eigen::Quaterniond ReferenceFromBody(const Eigen::Vector4d& v, const AttitudeConvention& c) {
  using C = AttitudeConvention;
  Eigen::Quaterniond q = c.order == C::Order::kScalarFirst
                             ? Eigen::Quaterniond(v[0], v[1], v[2], v[3])
                             : Eigen::Quaterniond(v[3], v[0], v[1], v[2]);
  q.normalize();
  // A JPL quaternion of a rotation is the conjugate of the Hamilton quaternion of that rotation;
  // a reference-to-body quaternion is the conjugate of the body-to-reference one.
  const bool conjugate =
      (c.direction == C::Direction::kReferenceToBody) != (c.algebra == C::Algebra::kJpl);
  return conjugate ? q.conjugate() : q;
}

Eigen::Vector4d AttitudeColumns(const Eigen::Quaterniond& q_ref_from_body,
                                const AttitudeConvention& c) {
  using C = AttitudeConvention;
  const bool conjugate =
      (c.direction == C::Direction::kReferenceToBody) != (c.algebra == C::Algebra::kJpl);
  const Eigen::Quaterniond q = conjugate ? q_ref_from_body.conjugate() : q_ref_from_body;
  return c.order == C::Order::kScalarFirst ? Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())
                                           : Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
}

}  // namespace magcal
