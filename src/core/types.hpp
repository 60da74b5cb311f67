// Small value types shared by every layer of satdem.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace satdem {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using Index = std::int32_t;  ///< particle / interaction index; 2^31 spheres is far beyond need

constexpr double kPi = 3.14159265358979323846;

}  // namespace satdem
