#include "alma/runtime/registry.hpp"

#include <algorithm>
#include <stdexcept>

namespace alma::runtime {

ComponentRegistry& ComponentRegistry::Global() {
  static ComponentRegistry registry;
  return registry;
}

void ComponentRegistry::Register(const std::string& type, const std::string& description, ComponentFactory factory) {
  if (Find(type) != nullptr) throw std::logic_error("component type '" + type + "' registered twice");
  types_.push_back({type, description, std::move(factory)});
}

const ComponentTypeInfo* ComponentRegistry::Find(const std::string& type) const {
  for (const auto& t : types_) {
    if (t.type == type) return &t;
  }
  return nullptr;
}

std::vector<const ComponentTypeInfo*> ComponentRegistry::List() const {
  std::vector<const ComponentTypeInfo*> out;
  for (const auto& t : types_) out.push_back(&t);
  std::sort(out.begin(), out.end(), [](auto* a, auto* b) { return a->type < b->type; });
  return out;
}

std::unique_ptr<Component> ComponentRegistry::Create(const std::string& type, const ComponentContext& context) const {
  const ComponentTypeInfo* info = Find(type);
  if (info == nullptr) {
    std::string known;
    for (const auto* t : List()) known += (known.empty() ? "" : ", ") + t->type;
    throw std::invalid_argument("unknown component type '" + type + "' (registered: " +
                                (known.empty() ? "none" : known) + ")");
  }
  ComponentContext c = context;
  c.type = type;
  return info->factory(c);
}

}  // namespace alma::runtime
