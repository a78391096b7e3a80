// Start-up check that Bullet is double precision, in the headers and in the linked libraries.
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <LinearMath/btScalar.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "alma/sim/bullet_robot.hpp"

namespace alma::sim {

static_assert(sizeof(btScalar) == sizeof(double), "alma needs Bullet in double precision (BT_USE_DOUBLE_PRECISION)");

void CheckBulletDoublePrecision() {
  if (!btIsDoublePrecision() || sizeof(btScalar) != sizeof(double)) {
    throw std::runtime_error("Bullet headers are not double precision: define BT_USE_DOUBLE_PRECISION");
  }
  // Runtime check of the library code: a free body of mass 1 pushed by 1 + 2^-40 N must accelerate by exactly
  // that amount; in single precision the library would round the force or the result to 1.
  const double force = 1.0 + std::ldexp(1.0, -40);
  btMultiBody body(0, 1.0, btVector3(1.0, 1.0, 1.0), false, false);
  body.setLinearDamping(0.0);
  body.setAngularDamping(0.0);
  body.finalizeMultiDof();
  body.addBaseForce(btVector3(force, 0.0, 0.0));
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  body.computeAccelerationsArticulatedBodyAlgorithmMultiDof(1.0, scratch_r, scratch_v, scratch_m, false, false,
                                                            false);
  const double v = body.getBaseVel().x();  // dt = 1: v = a = force / mass
  if (v != force) {
    throw std::runtime_error("the linked Bullet libraries are not double precision (expected a velocity of " +
                             std::to_string(force) + " with 2^-40 resolution, got " + std::to_string(v) +
                             "); link the *-float64 libraries (BulletConfig-float64.cmake)");
  }
}

}  // namespace alma::sim
