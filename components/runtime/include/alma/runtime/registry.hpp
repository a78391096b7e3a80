#pragma once
// Component registry: types by name, so a launch file can create them in any process.
// Register a component from a source compiled into the `alma` executable (your component's cli/*.cpp):
//
//   ALMA_REGISTER_COMPONENT(alma::wbc::WbcComponent, "wbc", "whole-body controller (RobotState+MpcPlan -> JointCommand)");
#include "alma/runtime/component.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace alma::runtime {

using ComponentFactory = std::function<std::unique_ptr<Component>(const ComponentContext&)>;

struct ComponentTypeInfo {
  std::string type;
  std::string description;
  ComponentFactory factory;
};

class ComponentRegistry {
 public:
  /// The process-wide registry that ALMA_REGISTER_COMPONENT fills.
  static ComponentRegistry& Global();

  /// Throws std::logic_error on a duplicate type.
  void Register(const std::string& type, const std::string& description, ComponentFactory factory);
  const ComponentTypeInfo* Find(const std::string& type) const;
  std::vector<const ComponentTypeInfo*> List() const;  ///< sorted by type
  /// Throws std::invalid_argument naming the known types when `type` is not registered.
  std::unique_ptr<Component> Create(const std::string& type, const ComponentContext& context) const;

 private:
  std::vector<ComponentTypeInfo> types_;
};

struct RegisterComponentType {
  RegisterComponentType(const char* type, const char* description, ComponentFactory factory) {
    ComponentRegistry::Global().Register(type, description, std::move(factory));
  }
};

}  // namespace alma::runtime

#define ALMA_COMPONENT_CONCAT_INNER(a, b) a##b
#define ALMA_COMPONENT_CONCAT(a, b) ALMA_COMPONENT_CONCAT_INNER(a, b)
#define ALMA_REGISTER_COMPONENT(Class, type, description)                                                       \
  static const ::alma::runtime::RegisterComponentType ALMA_COMPONENT_CONCAT(alma_component_registration_,      \
                                                                            __LINE__){                          \
      type, description, [](const ::alma::runtime::ComponentContext& c) -> std::unique_ptr<::alma::runtime::Component> { \
        return std::make_unique<Class>(c);                                                                      \
      }}
