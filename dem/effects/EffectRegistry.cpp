// See EffectRegistry.hpp. A new effect: its class in its own folder, one row here.
#include "dem/effects/EffectRegistry.hpp"

#include "dem/breakage/Breakage.hpp"

namespace needle::dem {

namespace {

struct Row {
  const char* name;
  std::unique_ptr<Effect> (*make)(const Scene&, Simulation&, const WorkClock&);
};

constexpr Row kRows[] = {
    {"breakage", [](const Scene& s, Simulation& sim, const WorkClock& w) -> std::unique_ptr<Effect> {
       return std::make_unique<BreakageEffect>(s, sim, w);
     }},
};

}  // namespace

std::vector<std::unique_ptr<Effect>> makeEffects(const Scene& scene, Simulation& sim, const WorkClock& work) {
  std::vector<std::unique_ptr<Effect>> out;
  for (const Row& r : kRows)
    if (scene.has(r.name)) out.push_back(r.make(scene, sim, work));
  return out;
}

EffectMaker sceneEffects(const WorkClock& work) {
  return [&work](const Scene& scene, Simulation& sim) { return makeEffects(scene, sim, work); };
}

std::vector<std::string> registeredEffects() {
  std::vector<std::string> names;
  for (const Row& r : kRows) names.push_back(r.name);
  return names;
}

}  // namespace needle::dem
