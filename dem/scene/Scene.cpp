// See Scene.hpp.
#include "dem/scene/Scene.hpp"

#include <fstream>

#include <algorithm>
#include <numbers>

namespace needle::dem {

namespace {

// A file the scene names must exist and be readable (relative names resolve against the scene's folder).
void requireFile(const JsonInput& where, const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) where.fail("\"" + file.string() + "\": file not found");
  if (!std::ifstream(file)) where.fail("\"" + file.string() + "\": cannot be read");
}


Vec3 vec3(const JsonInput& j) {
  const auto v = j.numbers();
  if (v.size() != 3) j.fail("must be [x, y, z], got " + std::to_string(v.size()) + " numbers");
  return {v[0], v[1], v[2]};
}

Vec3 unitVec3(const JsonInput& j) {
  const Vec3 v = vec3(j);
  const double n = norm(v);
  if (!(n > 0)) j.fail("must be a non-zero vector");
  return (1.0 / n) * v;
}

int materialRef(const Scene& s, const JsonInput& j) {
  const std::string name = j.string();
  const auto it = s.material_index.find(name);
  if (it == s.material_index.end()) {
    std::string names;
    for (const auto& [n, _] : s.material_index) names += (names.empty() ? "" : ", ") + n;
    j.fail("unknown material \"" + name + "\" (defined: " + names + ")");
  }
  return it->second;
}

// The effects registry: one row per effect a scene can name. Walls are effects too (each
// wall in "walls" is built and applied only because it is listed there).
struct EffectRow {
  const char* name;
  const char* what;
};
constexpr EffectRow kEffects[] = {
    {"gravity", "body force m g on every particle (\"gravity\": [gx, gy, gz], default [0, 0, -9.81])"},
    {"friction", "Mindlin tangential contact force with history and Coulomb cap"},
    {"contact_damping", "the restitution damping of the normal and tangential contact forces"},
    {"viscous_damping", "background drag -c m v on translation and rotation (\"viscous_damping\": c, 1/s), for settling"},
    {"breakage", "internal loads at planes along each particle and splitting (\"breakage\": {...})"},
};

void readMaterials(Scene& s, const JsonInput& r) {
  const JsonInput mats = r.at("materials");
  if (mats.size() == 0) mats.fail("needs at least one material");
  for (std::size_t k = 0; k < mats.size(); ++k) {
    const JsonInput m = mats.at(k);
    m.allowOnly({"name", "density", "young", "poisson", "tensile_strength", "shear_strength", "notes"});
    Material mat;
    mat.name = m.at("name").string();
    if (s.material_index.count(mat.name)) m.at("name").fail("material \"" + mat.name + "\" is defined twice");
    mat.density = m.has("density") ? m.at("density").positive() : 0.0;
    mat.young = m.at("young").positive();
    mat.poisson = m.at("poisson").number();
    if (!(mat.poisson > -1 && mat.poisson < 0.5)) m.at("poisson").fail("must lie in (-1, 0.5)");
    if (auto t = m.find("tensile_strength")) mat.tensile_strength = t->positive();
    mat.shear_strength = m.has("shear_strength") ? m.at("shear_strength").positive() : mat.tensile_strength;
    s.material_index[mat.name] = static_cast<int>(s.materials.materials.size());
    s.materials.materials.push_back(mat);
  }
  const std::size_t n = s.materials.size();
  s.materials.pairs.assign(n * n, PairProperties{});
  std::vector<bool> set(n * n, false);
  const JsonInput pairs = r.at("interactions");
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const JsonInput p = pairs.at(k);
    p.allowOnly({"between", "friction", "restitution", "notes"});
    const JsonInput between = p.at("between");
    if (between.size() != 2) between.fail("must name two materials");
    const int a = materialRef(s, between.at(0)), b = materialRef(s, between.at(1));
    const double mu = p.at("friction").nonNegative();
    const double e = p.at("restitution").number();
    if (!(e > 0 && e <= 1)) p.at("restitution").fail("must lie in (0, 1]");
    const PairProperties pp = pairProperties(s.materials.materials[a], s.materials.materials[b], mu, e);
    s.materials.pairs[a * n + b] = s.materials.pairs[b * n + a] = pp;
    set[a * n + b] = set[b * n + a] = true;
  }
  s.materials.pairs.shrink_to_fit();
  // Every pair that can meet must be defined: checked once particles and walls are known.
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b)
      if (!set[a * n + b]) s.materials.pairs[a * n + b].Ystar = -1;  // marks undefined
}

void readParticles(Scene& s, const JsonInput& r, const std::filesystem::path& folder) {
  const JsonInput groups = r.at("particles");
  if (groups.size() == 0) groups.fail("needs at least one particle group");
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const JsonInput g = groups.at(k);
    ParticleGroup pg;
    pg.material = g.at("material").string();
    pg.material_index = materialRef(s, g.at("material"));
    if (!(s.materials.materials[pg.material_index].density > 0))
      g.at("material").fail("particles need a material with a density");
    if (g.has("csv")) {
      g.allowOnly({"material", "csv", "notes"});
      pg.csv = g.at("csv").string();
      if (pg.csv.is_relative()) pg.csv = folder / pg.csv;
      requireFile(g.at("csv"), pg.csv);
      s.groups.push_back(pg);
      continue;
    }
    g.allowOnly({"material", "count", "radius", "aspect_ratio", "region", "orientation", "velocity", "notes"});
    pg.count = g.at("count").integerAtLeast(1);
    pg.radius = g.at("radius").positive();
    const JsonInput ar = g.at("aspect_ratio");
    if (ar.isNumber()) {
      pg.ar_value = ar.number();
      if (pg.ar_value < 1) ar.fail("an aspect ratio L/D is at least 1 (a sphere)");
    } else {
      pg.ar_form = ar.at("form").oneOf({"mono", "gaussian", "list"});
      if (pg.ar_form == "mono") {
        ar.allowOnly({"form", "value"});
        pg.ar_value = ar.at("value").number();
        if (pg.ar_value < 1) ar.at("value").fail("an aspect ratio L/D is at least 1 (a sphere)");
      } else if (pg.ar_form == "gaussian") {
        ar.allowOnly({"form", "mean", "sd", "min"});
        pg.ar_mean = ar.at("mean").number();
        pg.ar_sd = ar.at("sd").positive();
        pg.ar_min = ar.has("min") ? ar.at("min").number() : 1.0;
        if (pg.ar_min < 1) ar.at("min").fail("must be >= 1 (a sphere)");
      } else {
        ar.allowOnly({"form", "values"});
        pg.ar_list = ar.at("values").numbers();
        if (static_cast<long>(pg.ar_list.size()) != pg.count)
          ar.at("values").fail("needs one aspect ratio per particle (" + std::to_string(pg.count) + ")");
        for (std::size_t i = 0; i < pg.ar_list.size(); ++i)
          if (pg.ar_list[i] < 1) ar.at("values").at(i).fail("an aspect ratio L/D is at least 1");
      }
    }
    const JsonInput region = g.at("region");
    region.allowOnly({"box", "cylinder"});
    if (auto b = region.find("box")) {
      b->allowOnly({"min", "max"});
      pg.region = "box";
      pg.box_min = vec3(b->at("min"));
      pg.box_max = vec3(b->at("max"));
      if (!(pg.box_max.x > pg.box_min.x && pg.box_max.y > pg.box_min.y && pg.box_max.z > pg.box_min.z))
        b->at("max").fail("must exceed min in every coordinate");
    } else if (auto c = region.find("cylinder")) {
      c->allowOnly({"center", "radius", "z_min", "z_max"});
      pg.region = "cylinder";
      const auto cc = c->at("center").numbers();
      if (cc.size() != 2) c->at("center").fail("must be [x, y] of the axis");
      pg.cyl_center = {cc[0], cc[1], 0};
      pg.cyl_radius = c->at("radius").positive();
      pg.z_min = c->at("z_min").number();
      pg.z_max = c->at("z_max").number();
      if (!(pg.z_max > pg.z_min)) c->at("z_max").fail("must exceed z_min");
    } else {
      region.fail("needs \"box\" or \"cylinder\"");
    }
    if (auto o = g.find("orientation")) {
      if (o->isString()) {
        pg.orientation = o->oneOf({"random"});
      } else {
        pg.orientation = "fixed";
        pg.fixed_axis = unitVec3(*o);
      }
    }
    if (auto v = g.find("velocity")) pg.velocity = vec3(*v);
    s.groups.push_back(pg);
  }
}

void readWalls(Scene& s, const JsonInput& r, const std::filesystem::path& folder) {
  const auto walls = r.find("walls");
  if (!walls) return;
  for (std::size_t k = 0; k < walls->size(); ++k) {
    const JsonInput w = walls->at(k);
    WallSpec ws;
    ws.name = w.at("name").string();
    for (const auto& other : s.walls)
      if (other.name == ws.name) w.at("name").fail("wall \"" + ws.name + "\" is defined twice");
    ws.type = w.at("type").oneOf({"plane", "cylinder", "mesh"});
    ws.material = w.at("material").string();
    ws.material_index = materialRef(s, w.at("material"));
    if (auto role = w.find("role")) ws.role = role->oneOf({"lid", "impeller"});
    if (ws.type == "plane") {
      w.allowOnly({"name", "type", "material", "role", "point", "normal", "notes"});
      ws.point = vec3(w.at("point"));
      ws.normal = unitVec3(w.at("normal"));
    } else if (ws.type == "cylinder") {
      w.allowOnly({"name", "type", "material", "role", "axis_point", "axis", "radius", "inside", "notes"});
      ws.axis_point = vec3(w.at("axis_point"));
      ws.axis = unitVec3(w.at("axis"));
      ws.radius = w.at("radius").positive();
      if (auto in = w.find("inside")) ws.inside = in->boolean();
    } else {
      w.allowOnly({"name", "type", "material", "role", "stl", "scale", "offset", "axis_point", "axis", "notes"});
      ws.stl = w.at("stl").string();
      if (ws.stl.is_relative()) ws.stl = folder / ws.stl;
      requireFile(w.at("stl"), ws.stl);
      ws.scale = w.has("scale") ? w.at("scale").positive() : 1.0;
      if (auto o = w.find("offset")) ws.offset = vec3(*o);
      if (auto p = w.find("axis_point")) ws.axis_point = vec3(*p);
      if (auto a = w.find("axis")) ws.axis = unitVec3(*a);
    }
    s.walls.push_back(ws);
  }
}

WallAction readAction(const Scene& s, const JsonInput& a) {
  a.allowOnly({"rotate", "velocity", "servo", "stop"});
  WallAction act;
  if (auto rot = a.find("rotate")) {
    rot->allowOnly({"rpm", "rad_s"});
    if (rot->has("rpm") == rot->has("rad_s")) rot->fail("give the rate once, as \"rpm\" or \"rad_s\"");
    act.rotate_rad_s = rot->has("rpm") ? rot->at("rpm").number() * 2 * std::numbers::pi / 60 : rot->at("rad_s").number();
  }
  if (auto v = a.find("velocity")) act.velocity = vec3(*v);
  if (auto sv = a.find("servo")) {
    sv->allowOnly({"stress", "force", "area", "max_speed", "direction"});
    if (auto d = sv->find("direction")) act.servo_direction = unitVec3(*d);
    if (sv->has("stress") == sv->has("force")) sv->fail("give the target once, as \"stress\" (Pa, with \"area\") or \"force\" (N)");
    if (sv->has("stress")) {
      act.servo_stress = sv->at("stress").positive();
      act.servo_area = sv->at("area").positive();
    } else {
      act.servo_force = sv->at("force").positive();
    }
    act.servo_max_speed = sv->has("max_speed") ? sv->at("max_speed").positive() : 0.05;
  }
  if (auto st = a.find("stop")) act.stop = st->boolean();
  (void)s;
  return act;
}

// An action the wall's type cannot carry out is refused, not ignored: only meshes turn (a turning
// cylinder, such as a shaft, is not modelled), meshes cannot hold a force, and a cylinder's servo
// needs the direction it moves in (it has no normal).
void checkActionFits(const JsonInput& a, const WallAction& act, const WallSpec& wall) {
  if (act.rotate_rad_s && wall.type != "mesh")
    a.at("rotate").fail("only mesh walls turn; \"" + wall.name + "\" is a " + wall.type +
                        " (a turning plane or cylinder is not modelled)");
  if ((act.servo_stress || act.servo_force) && wall.type == "mesh")
    a.at("servo").fail("a mesh wall cannot hold a force; use a plane (a lid) for \"" + wall.name + "\"");
  if ((act.servo_stress || act.servo_force) && wall.type == "cylinder" && !(norm2(act.servo_direction) > 0))
    a.at("servo").fail("a cylinder's servo needs \"direction\": the way it moves to press harder");
}

void readPhases(Scene& s, const JsonInput& r) {
  const JsonInput phases = r.at("phases");
  if (phases.size() == 0) phases.fail("needs at least one phase");
  for (std::size_t k = 0; k < phases.size(); ++k) {
    const JsonInput p = phases.at(k);
    p.allowOnly({"name", "duration", "steps", "until", "check_every", "walls", "breakage", "notes"});
    PhaseSpec ph;
    ph.name = p.at("name").string();
    if (auto d = p.find("duration")) ph.duration = d->positive();
    if (auto st = p.find("steps")) ph.steps = st->integerAtLeast(1);
    if (auto u = p.find("until")) {
      u->allowOnly({"kinetic_energy_below", "lid_force_reaches", "revolutions", "min_time", "max_time"});
      if (auto v = u->find("kinetic_energy_below")) ph.kinetic_energy_below = v->positive();
      if (auto v = u->find("lid_force_reaches")) ph.lid_force_reaches = v->positive();
      if (auto v = u->find("revolutions")) ph.revolutions = v->positive();
      if (auto v = u->find("min_time")) ph.min_time = v->nonNegative();
      if (auto v = u->find("max_time")) ph.max_time = v->positive();
      if (!ph.kinetic_energy_below && !ph.lid_force_reaches && !ph.revolutions)
        u->fail("needs a condition: kinetic_energy_below (J), lid_force_reaches (N) or revolutions");
      if (!ph.max_time && !ph.duration && !ph.steps) u->fail("needs \"max_time\" (s), so that the phase ends even if the condition is never met");
    }
    if (!ph.duration && !ph.steps && !ph.kinetic_energy_below && !ph.lid_force_reaches && !ph.revolutions)
      p.fail("needs \"duration\" (s), \"steps\" or \"until\"");
    if (auto c = p.find("check_every")) ph.check_every = c->integerAtLeast(1);
    if (auto w = p.find("walls")) {
      if (!w->isObject()) w->fail("must be an object: wall name -> action");
      for (auto it = w->raw().begin(); it != w->raw().end(); ++it) {
        const auto wall = std::find_if(s.walls.begin(), s.walls.end(), [&](const WallSpec& x) { return x.name == it.key(); });
        if (wall == s.walls.end()) w->at(it.key()).fail("no wall named \"" + it.key() + "\" in /walls");
        ph.walls[it.key()] = readAction(s, w->at(it.key()));
        checkActionFits(w->at(it.key()), ph.walls[it.key()], *wall);
      }
    }
    if (auto b = p.find("breakage")) ph.breakage = b->boolean();
    if (ph.breakage && !s.has("breakage")) p.at("breakage").fail("the scene does not name the \"breakage\" effect");
    s.phases.push_back(ph);
  }
}

void readOutput(Scene& s, const JsonInput& r, const std::filesystem::path& folder) {
  const auto o = r.find("output");
  if (!o) return;
  o->allowOnly({"folder", "series_every", "snapshot_every", "frames_every", "checkpoint_every", "checkpoint_minutes", "histogram_every",
                "histogram_edges", "progress_seconds"});
  if (auto f = o->find("folder")) s.output.folder = f->string();
  (void)folder;
  if (auto v = o->find("series_every")) s.output.series_every = v->integerAtLeast(1);
  if (auto v = o->find("snapshot_every")) s.output.snapshot_every = v->integerAtLeast(0);
  if (auto v = o->find("frames_every")) s.output.frames_every = v->integerAtLeast(0);
  if (auto v = o->find("checkpoint_every")) s.output.checkpoint_every = v->integerAtLeast(0);
  if (auto v = o->find("checkpoint_minutes")) s.output.checkpoint_minutes = v->nonNegative();
  if (auto v = o->find("histogram_every")) s.output.histogram_every = v->integerAtLeast(0);
  if (auto v = o->find("histogram_edges")) {
    s.output.histogram_edges = v->numbers();
    for (std::size_t k = 1; k < s.output.histogram_edges.size(); ++k)
      if (!(s.output.histogram_edges[k] > s.output.histogram_edges[k - 1])) v->at(k).fail("edges must increase strictly");
    if (s.output.histogram_edges.size() < 2) v->fail("needs at least 2 edges");
  }
  if (auto v = o->find("progress_seconds")) s.output.progress_seconds = v->positive();
}

}  // namespace

std::vector<std::string> knownEffects() {
  std::vector<std::string> v;
  for (const auto& e : kEffects) v.push_back(e.name);
  return v;
}

bool Scene::has(const std::string& effect) const { return std::find(effects.begin(), effects.end(), effect) != effects.end(); }

Scene Scene::load(const std::filesystem::path& path) {
  return fromJson(JsonInput::parseFile(path), path.string(), path.parent_path());
}

Scene Scene::fromJson(nlohmann::json j, const std::string& name, const std::filesystem::path& folder) {
  Scene s;
  s.path = name;
  s.json = std::move(j);
  const JsonInput r(s.json, name, "");
  r.allowOnly({"description", "notes", "seed", "materials", "interactions", "particles", "walls", "effects", "gravity",
               "viscous_damping", "breakage", "time_step", "neighbor", "phases", "output"});
  if (auto sd = r.find("seed")) s.seed = static_cast<unsigned long long>(sd->integerAtLeast(0));
  const JsonInput effects = r.at("effects");
  for (std::size_t k = 0; k < effects.size(); ++k) {
    const std::string e = effects.at(k).string();
    const bool known = std::any_of(std::begin(kEffects), std::end(kEffects), [&](const EffectRow& row) { return e == row.name; });
    if (!known) {
      std::string names;
      for (const auto& row : kEffects) names += std::string(names.empty() ? "" : ", ") + row.name;
      effects.at(k).fail("unknown effect \"" + e + "\" (known: " + names + "; walls are listed under \"walls\")");
    }
    if (s.has(e)) effects.at(k).fail("effect \"" + e + "\" is named twice");
    s.effects.push_back(e);
  }
  if (auto g = r.find("gravity")) {
    if (!s.has("gravity")) g->fail("set, but the effect \"gravity\" is not named in /effects");
    s.gravity = vec3(*g);
  }
  if (auto v = r.find("viscous_damping")) {
    if (!s.has("viscous_damping")) v->fail("set, but the effect \"viscous_damping\" is not named in /effects");
    s.viscous_damping = v->nonNegative();
  } else if (s.has("viscous_damping")) {
    r.fail("the effect \"viscous_damping\" needs \"viscous_damping\": c (1/s)");
  }
  if (auto b = r.find("breakage")) {
    if (!s.has("breakage")) b->fail("set, but the effect \"breakage\" is not named in /effects");
    s.breakage = b->raw();
  }
  readMaterials(s, r);
  readParticles(s, r, folder);
  readWalls(s, r, folder);
  // Every material pair that can touch must be defined in /interactions.
  auto needPair = [&](int a, int b, const std::string& where) {
    if (s.materials.pair(a, b).Ystar < 0)
      r.at("interactions").fail("no entry for materials \"" + s.materials.materials[a].name + "\" and \"" +
                                s.materials.materials[b].name + "\" (needed by " + where + ")");
  };
  for (const auto& g1 : s.groups) {
    for (const auto& g2 : s.groups) needPair(g1.material_index, g2.material_index, "the particles");
    for (const auto& w : s.walls) needPair(g1.material_index, w.material_index, "wall \"" + w.name + "\"");
  }
  if (auto ts = r.find("time_step")) {
    ts->allowOnly({"value", "fraction_of_rayleigh", "allow_large", "notes"});
    if (auto a = ts->find("allow_large")) s.allow_large_dt = a->boolean();
    if (ts->has("value") == ts->has("fraction_of_rayleigh")) ts->fail("give \"value\" (s) or \"fraction_of_rayleigh\"");
    if (auto v = ts->find("value")) s.dt = v->positive();
    if (auto v = ts->find("fraction_of_rayleigh")) {
      s.dt_fraction = v->positive();
      if (*s.dt_fraction > 1) v->fail("must be <= 1 (0.1-0.3 is usual)");
      if (*s.dt_fraction > Scene::kMaxRayleighFraction && !s.allow_large_dt)
        v->fail("is above half the Rayleigh time: contacts would be resolved in too few steps (0.1-0.3 is usual; "
                "set \"allow_large\": true to run it anyway)");
    }
  } else {
    s.dt_fraction = 0.2;
  }
  if (auto nb = r.find("neighbor")) {
    nb->allowOnly({"skin", "sort_every"});
    if (auto skin = nb->find("skin")) {
      if (skin->isString()) {
        skin->oneOf({"adaptive"});  // the only word it takes
        s.adaptive_skin = true;
      } else {
        s.skin = skin->positive();
      }
    }
    if (auto every = nb->find("sort_every")) s.sort_every = every->integerAtLeast(0);
  }
  readPhases(s, r);
  readOutput(s, r, folder);
  return s;
}

}  // namespace needle::dem
