// A DEM scene as the user writes it (JSON): materials and their pairs, particle groups, walls,
// the named effects, the time step, phases and outputs. Parsing checks every value and names
// the JSON path of anything wrong; `needle-dem validate` stops here.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/json/JsonInput.hpp"
#include "dem/contact/Materials.hpp"
#include "dem/math/Vec3.hpp"

namespace needle::dem {

struct ParticleGroup {
  std::string material;
  int material_index = 0;
  // Generated particles:
  long count = 0;
  double radius = 0;
  std::string ar_form = "mono";  // mono | gaussian | list
  double ar_value = 0, ar_mean = 0, ar_sd = 0, ar_min = 1;
  std::vector<double> ar_list;
  std::string region = "box";    // box | cylinder
  Vec3 box_min, box_max;
  Vec3 cyl_center;               // x, y of the axis; z range in z_min/z_max
  double cyl_radius = 0, z_min = 0, z_max = 0;
  std::string orientation = "random";  // random | fixed
  Vec3 fixed_axis{0, 0, 1};
  Vec3 velocity;
  // Or read from CSV (id,x,y,z,vx,vy,vz,radius[,length,ax,ay,az]):
  std::filesystem::path csv;
};

struct WallSpec {
  std::string name, type, material, role;  // role: "", "lid", "impeller"
  int material_index = 0;
  Vec3 point, normal, axis_point, axis{0, 0, 1};
  double radius = 0;
  bool inside = true;  // cylinder: particles inside it (a drum) or outside (a shaft, a roller)
  std::filesystem::path stl;
  double scale = 1;
  Vec3 offset;
};

struct WallAction {
  std::optional<double> rotate_rad_s;
  std::optional<Vec3> velocity;
  std::optional<double> servo_stress, servo_force;
  double servo_area = 0, servo_max_speed = 0.05;
  Vec3 servo_direction;  // zero: a plane's normal
  bool stop = false;
};

struct PhaseSpec {
  std::string name;
  std::optional<double> duration;        // s
  std::optional<long> steps;
  std::optional<double> kinetic_energy_below, min_time, max_time;  // J, s
  std::optional<double> lid_force_reaches;  // N
  std::optional<double> revolutions;        // of the impeller
  long check_every = 100;
  std::map<std::string, WallAction> walls;
  bool breakage = false;
};

struct OutputSpec {
  std::filesystem::path folder = "run";
  long series_every = 100, snapshot_every = 0, frames_every = 0, checkpoint_every = 0, histogram_every = 0;
  // A checkpoint also every this many minutes of wall time (0: none), so a long run that is
  // killed, or blows up, loses at most that much; checkpoints do not change the trajectory.
  double checkpoint_minutes = 10;
  double progress_seconds = 10;
  std::vector<double> histogram_edges;  // aspect-ratio classes (breakage outputs)
};

struct Scene {
  std::filesystem::path path;
  nlohmann::json json;  // as read (canonical form goes into the provenance)
  unsigned long long seed = 1;
  MaterialTable materials;
  std::map<std::string, int> material_index;
  std::vector<ParticleGroup> groups;
  std::vector<WallSpec> walls;
  std::vector<std::string> effects;  // named effects that are built
  Vec3 gravity{0, 0, -9.81};
  double viscous_damping = 0;        // 1/s, background damping for settling (effect "viscous_damping")
  std::optional<double> dt, dt_fraction;
  // A step above kMaxRayleighFraction of the Rayleigh time is refused unless the scene sets
  // time_step.allow_large: contacts would be resolved in too few steps to be trusted.
  static constexpr double kMaxRayleighFraction = 0.5;
  bool allow_large_dt = false;
  // Neighbour skin (m): a fixed value, or 0 for the default (Simulation: adaptive for rods,
  // 0.1 d for spheres); adaptive_skin: "adaptive" named for any particles.
  double skin = 0;
  bool adaptive_skin = false;
  // Steps between renumberings of the particles in space (SpatialOrder) at a neighbour build;
  // 0: never; unset: Simulation's default (kSortEvery from kSortMinParticles particles on).
  std::optional<long> sort_every;
  std::vector<PhaseSpec> phases;
  OutputSpec output;
  nlohmann::json breakage;           // the breakage effect's parameters (issue 4), if named

  bool has(const std::string& effect) const;
  static Scene load(const std::filesystem::path& path);
  static Scene fromJson(nlohmann::json j, const std::string& name, const std::filesystem::path& folder);
};

// The effect names a scene may list, one row each in the registry (dem/scene/Scene.cpp).
std::vector<std::string> knownEffects();

}  // namespace needle::dem
