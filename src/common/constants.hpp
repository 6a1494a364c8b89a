#pragma once
// Physical constants shared by the rig, the fit and the wagon (SI).
namespace uicfit {
inline constexpr double kGravity = 9.81;  // m/s^2, as the seed's wagon data use it
}  // namespace uicfit
