#include "limo/sim/world/car_params.hpp"

namespace limo::sim::world {

namespace {
constexpr double kGravity = 9.81;
}

double CarParams::staticLoadFront() const {
  return 0.5 * (chassis_mass * kGravity * cog_to_rear / wheelbase) + wheel_mass * kGravity;
}

double CarParams::staticLoadRear() const {
  return 0.5 * (chassis_mass * kGravity * (wheelbase - cog_to_rear) / wheelbase) +
         wheel_mass * kGravity;
}

}  // namespace limo::sim::world
