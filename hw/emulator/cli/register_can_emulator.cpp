// Registers the actuator emulator with the component registry of the `alma` executable (type can_emulator).
#include "alma/emulator/emulator_component.hpp"
#include "alma/runtime/registry.hpp"

ALMA_REGISTER_COMPONENT(alma::emulator::EmulatorComponent, "can_emulator",
                        "ALMA C actuator emulator on the CAN buses (standalone dynamics or Bullet in the loop)");
