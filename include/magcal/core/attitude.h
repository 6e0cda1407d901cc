#pragma once
// Attitude quaternions as data files give them, and the one form the library works in.
//
// Files differ in three ways: the order of the four numbers (scalar first, w,x,y,z, or last,
// x,y,z,w), the direction of the rotation (body -> reference frame, as PX4's vehicle_attitude.q
// "from the FRD body frame to the NED earth frame", or reference -> body, as many star-tracker
// products give inertial -> body), and the quaternion algebra (Hamilton, i·j = k, or JPL /
// Shuster, i·j = −k, whose quaternion of a rotation matrix is the conjugate of Hamilton's).
//
// Internally magcal uses one form: q_ref_from_body, a unit Hamilton quaternion (w, x, y, z) with
// v_ref = q ⊗ v_body ⊗ q*, i.e. R_ref_from_body = q.toRotationMatrix() in Eigen.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <string_view>

namespace magcal {

/// How the four quaternion columns of a file are to be read. Default: scalar first, body to
/// reference, Hamilton (PX4 vehicle_attitude.q, ArduPilot's quaternion logs).
struct AttitudeConvention {
  enum class Order {
    kScalarFirst,  ///< columns are w, x, y, z
    kScalarLast,   ///< columns are x, y, z, w
  };
  enum class Direction {
    kBodyToReference,  ///< q rotates body-frame vectors into the reference frame
    kReferenceToBody,  ///< q rotates reference-frame vectors into the body frame
  };
  enum class Algebra {
    kHamilton,  ///< i·j = k (Eigen, PX4, ROS)
    kJpl,       ///< i·j = −k (JPL, Shuster; some star-tracker products)
  };
  Order order = Order::kScalarFirst;
  Direction direction = Direction::kBodyToReference;
  Algebra algebra = Algebra::kHamilton;
};

/// Parses a comma list of "scalar-first" | "scalar-last", "body-to-ref" | "ref-to-body",
/// "hamilton" | "jpl" (any order; what is not named keeps its default). Throws InputError.
AttitudeConvention ParseAttitudeConvention(std::string_view text);
/// "scalar-first,body-to-ref,hamilton" (every part named; ParseAttitudeConvention inverts it).
std::string ToString(const AttitudeConvention& convention);

/// q_ref_from_body (unit Hamilton quaternion) from the four numbers of a row in column order
/// (c0..c3 as the convention orders them), normalised. The caller checks the norm first.
Eigen::Quaterniond ReferenceFromBody(const Eigen::Vector4d& columns,
                                     const AttitudeConvention& convention);

/// The inverse of ReferenceFromBody: the four numbers a file of `convention` would hold.
Eigen::Vector4d AttitudeColumns(const Eigen::Quaterniond& q_ref_from_body,
                                const AttitudeConvention& convention);

}  // namespace magcal
