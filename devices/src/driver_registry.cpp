#include "devices/driver_registry.h"

#include <stdexcept>

namespace sb::devices {
namespace {

template <class Factory>
void addTo(std::map<std::string, Factory, std::less<>>& drivers, std::string name, Factory factory,
           const char* what) {
  if (name.empty() || !factory)
    throw std::invalid_argument(std::string(what) + " driver: empty name or factory");
  const std::string shown = name;
  if (!drivers.emplace(std::move(name), std::move(factory)).second) {
    throw std::invalid_argument(std::string(what) + " driver \"" + shown + "\" registered twice");
  }
}

template <class Factory>
const Factory* find(const std::map<std::string, Factory, std::less<>>& drivers, std::string_view name) {
  const auto it = drivers.find(name);
  return it == drivers.end() ? nullptr : &it->second;
}

template <class Factory>
std::vector<std::string> namesOf(const std::map<std::string, Factory, std::less<>>& drivers) {
  std::vector<std::string> names;
  for (const auto& entry : drivers) names.push_back(entry.first);
  return names;
}

}  // namespace

void DriverRegistry::addTurntable(std::string name, TurntableFactory factory) {
  addTo(turntables_, std::move(name), std::move(factory), "turntable");
}

void DriverRegistry::addStarSimulator(std::string name, StarSimulatorFactory factory) {
  addTo(starSimulators_, std::move(name), std::move(factory), "star simulator");
}

const TurntableFactory* DriverRegistry::turntable(std::string_view name) const {
  return find(turntables_, name);
}

const StarSimulatorFactory* DriverRegistry::starSimulator(std::string_view name) const {
  return find(starSimulators_, name);
}

std::vector<std::string> DriverRegistry::turntableNames() const {
  return namesOf(turntables_);
}

std::vector<std::string> DriverRegistry::starSimulatorNames() const {
  return namesOf(starSimulators_);
}

std::string quotedList(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& name : names) {
    if (!out.empty()) out += ", ";
    out += '"' + name + '"';
  }
  return out;
}

}  // namespace sb::devices
