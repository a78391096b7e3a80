// Loads the installed ALMA C URDF with alma::model and fills a JointState (alma::msgs); prints what it found.
#include <alma/model/model.hpp>
#include <alma/msg/JointState.h>

#include <iostream>

int main() {
  const alma::model::Model model = alma::model::Model::FromUrdfFile(ALMA_URDF);
  alma::msg::JointState js;
  js.q()[0] = 0.25;
  std::cout << "consumer: nq=" << model.nq() << " nv=" << model.nv() << " joint_state.q[0]="
            << js.q()[0] << "\n";
  return model.nv() > 6 ? 0 : 1;
}
