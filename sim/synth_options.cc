#include "sim/synth_options.h"

#include <cmath>
#include <functional>
#include <map>

#include "core/error.h"

namespace dimkit::sim {
namespace {
using nlohmann::json;

// One table per options struct: key -> (read from JSON, write to JSON). Reading, writing and
// the unknown-key check all come from it, so a new option is declared once.
template <typename T>
struct Field {
  std::function<void(const json&, T*, const std::string& key)> read;
  std::function<json(const T&)> write;
};

template <typename T, typename V>
Field<T> Num(V T::*member) {
  return {[member](const json& j, T* o, const std::string& key) {
            if constexpr (std::is_same_v<V, bool>) {
              DIMKIT_REQUIRE(j.is_boolean(), key, ": expected true or false");
              o->*member = j.get<bool>();
            } else if constexpr (std::is_integral_v<V>) {
              DIMKIT_REQUIRE(j.is_number_integer(), key, ": expected an integer, got ", j.dump());
              o->*member = j.get<V>();
            } else {
              DIMKIT_REQUIRE(j.is_number(), key, ": expected a number, got ", j.dump());
              o->*member = j.get<V>();
            }
          },
          [member](const T& o) { return json(o.*member); }};
}

template <typename T>
Field<T> Str(std::string T::*member) {
  return {[member](const json& j, T* o, const std::string& key) {
            DIMKIT_REQUIRE(j.is_string(), key, ": expected a string, got ", j.dump());
            o->*member = j.get<std::string>();
          },
          [member](const T& o) { return json(o.*member); }};
}

template <typename T>
void ReadObject(const json& j, const std::map<std::string, Field<T>>& fields, T* out,
                const std::string& prefix) {
  DIMKIT_REQUIRE(j.is_object(), prefix.empty() ? "config" : prefix, ": expected an object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    auto f = fields.find(it.key());
    if (f == fields.end()) {
      std::string known;
      for (const auto& [k, v] : fields) known += (known.empty() ? "" : ", ") + k;
      throw InputError(StrCat("unknown key '", key, "' (known keys here: ", known, ")"));
    }
    f->second.read(it.value(), out, key);
  }
}

template <typename T>
json WriteObject(const std::map<std::string, Field<T>>& fields, const T& o) {
  json j = json::object();
  for (const auto& [k, f] : fields) j[k] = f.write(o);
  return j;
}

const std::map<std::string, Field<OpenCvDistortion>>& DistortionFields() {
  static const std::map<std::string, Field<OpenCvDistortion>> f = {
      {"k1", Num(&OpenCvDistortion::k1)}, {"k2", Num(&OpenCvDistortion::k2)}, {"k3", Num(&OpenCvDistortion::k3)},
      {"p1", Num(&OpenCvDistortion::p1)}, {"p2", Num(&OpenCvDistortion::p2)}};
  return f;
}

template <typename T, typename S>
Field<T> Sub(S T::*member, const std::map<std::string, Field<S>>& (*fields)()) {
  return {[member, fields](const json& j, T* o, const std::string& key) {
            ReadObject(j, fields(), &(o->*member), key);
          },
          [member, fields](const T& o) { return WriteObject(fields(), o.*member); }};
}

const std::map<std::string, Field<CitySynthOptions>>& CityFields() {
  using C = CitySynthOptions;
  static const std::map<std::string, Field<C>> f = {
      {"width_m", Num(&C::width_m)}, {"depth_m", Num(&C::depth_m)},
      {"terrain_slope_pct", Num(&C::terrain_slope_pct)}, {"buildings", Num(&C::buildings)},
      {"min_height_m", Num(&C::min_height_m)}, {"max_height_m", Num(&C::max_height_m)},
      {"min_street_m", Num(&C::min_street_m)}, {"max_street_m", Num(&C::max_street_m)},
      {"block_min_m", Num(&C::block_min_m)}, {"block_max_m", Num(&C::block_max_m)},
      {"grid_rotation_deg", Num(&C::grid_rotation_deg)},
      {"courtyard_fraction", Num(&C::courtyard_fraction)},
      {"gabled_fraction", Num(&C::gabled_fraction)}, {"hipped_fraction", Num(&C::hipped_fraction)},
      {"textureless_fraction", Num(&C::textureless_fraction)}, {"trees", Num(&C::trees)},
      {"cars", Num(&C::cars)}};
  return f;
}

const std::map<std::string, Field<CameraSynthOptions>>& CameraFields() {
  using C = CameraSynthOptions;
  static const std::map<std::string, Field<C>> f = {
      {"model", Str(&C::model)}, {"views", Num(&C::views)}, {"strips", Num(&C::strips)}, {"gsd_m", Num(&C::gsd_m)},
      {"width", Num(&C::width)}, {"height", Num(&C::height)},
      {"flying_height_m", Num(&C::flying_height_m)}, {"base_to_height", Num(&C::base_to_height)},
      {"strip_base_to_height", Num(&C::strip_base_to_height)},
      {"attitude_noise_deg", Num(&C::attitude_noise_deg)},
      {"oblique_views", Num(&C::oblique_views)}, {"oblique_tilt_deg", Num(&C::oblique_tilt_deg)},
      {"distortion", Sub(&C::distortion, &DistortionFields)}};
  return f;
}

const std::map<std::string, Field<RenderSynthOptions>>& RenderFields() {
  using R = RenderSynthOptions;
  static const std::map<std::string, Field<R>> f = {
      {"sun_azimuth_deg", Num(&R::sun_azimuth_deg)},
      {"sun_elevation_deg", Num(&R::sun_elevation_deg)}, {"ambient", Num(&R::ambient)},
      {"noise_dn", Num(&R::noise_dn)}, {"supersampling", Num(&R::supersampling)}, {"bits", Num(&R::bits)},
      {"dark_dn", Num(&R::dark_dn)}, {"bright_dn", Num(&R::bright_dn)}, {"nbits_tag", Num(&R::nbits_tag)}};
  return f;
}

const std::map<std::string, Field<LidarSynthOptions>>& LidarFields() {
  using L = LidarSynthOptions;
  static const std::map<std::string, Field<L>> f = {
      {"density", Num(&L::density)}, {"altitude_m", Num(&L::altitude_m)},
      {"scan_angle_deg", Num(&L::scan_angle_deg)},
      {"strips_per_direction", Num(&L::strips_per_direction)},
      {"range_noise_m", Num(&L::range_noise_m)},
      {"tree_transmission", Num(&L::tree_transmission)},
      {"noise_fraction", Num(&L::noise_fraction)},
      {"extent_margin_m", Num(&L::extent_margin_m)}, {"tile_m", Num(&L::tile_m)}};
  return f;
}

const std::map<std::string, Field<MisregistrationOptions>>& MisregFields() {
  using M = MisregistrationOptions;
  static const std::map<std::string, Field<M>> f = {{"rotation_deg", Num(&M::rotation_deg)},
                                                    {"position_m", Num(&M::position_m)},
                                                    {"rpc_bias_px", Num(&M::rpc_bias_px)}};
  return f;
}

const std::map<std::string, Field<GcpSynthOptions>>& GcpFields() {
  using G = GcpSynthOptions;
  static const std::map<std::string, Field<G>> f = {
      {"count", Num(&G::count)}, {"noise_px", Num(&G::noise_px)},
      {"check_fraction", Num(&G::check_fraction)}, {"ground_sigma_m", Num(&G::ground_sigma_m)}};
  return f;
}

const std::map<std::string, Field<SynthOptions>>& TopFields() {
  using S = SynthOptions;
  static const std::map<std::string, Field<S>> f = {
      {"name", Str(&S::name)}, {"crs", Str(&S::crs)}, {"origin_x", Num(&S::origin_x)},
      {"origin_y", Num(&S::origin_y)}, {"ground_height_m", Num(&S::ground_height_m)},
      {"seed", Num(&S::seed)},
      {"city", Sub(&S::city, &CityFields)}, {"cameras", Sub(&S::cameras, &CameraFields)},
      {"render", Sub(&S::render, &RenderFields)}, {"lidar", Sub(&S::lidar, &LidarFields)},
      {"misregistration", Sub(&S::misregistration, &MisregFields)},
      {"gcp", Sub(&S::gcp, &GcpFields)}};
  return f;
}

// Range checks: each returns false with the key and the allowed range in *error.
bool In(double v, double lo, double hi, const char* key, std::string* error) {
  if (v >= lo && v <= hi && std::isfinite(v)) return true;
  *error = StrCat(key, ": ", v, " is out of range [", lo, ", ", hi, "]");
  return false;
}

}  // namespace

bool CitySynthOptions::Check(std::string* e) const {
  return In(width_m, 20, 5000, "city.width_m", e) && In(depth_m, 20, 5000, "city.depth_m", e) &&
         In(terrain_slope_pct, 0, 15, "city.terrain_slope_pct", e) &&
         In(buildings, 0, 2000, "city.buildings", e) &&
         In(min_height_m, 2, 300, "city.min_height_m", e) &&
         In(max_height_m, min_height_m, 300, "city.max_height_m", e) &&
         In(min_street_m, 1, 50, "city.min_street_m", e) &&
         In(max_street_m, min_street_m, 50, "city.max_street_m", e) &&
         In(block_min_m, 8, 500, "city.block_min_m", e) &&
         In(block_max_m, block_min_m, 500, "city.block_max_m", e) &&
         In(grid_rotation_deg, -90, 90, "city.grid_rotation_deg", e) &&
         In(courtyard_fraction, 0, 1, "city.courtyard_fraction", e) &&
         In(gabled_fraction, 0, 1, "city.gabled_fraction", e) &&
         In(hipped_fraction, 0, 1 - gabled_fraction, "city.hipped_fraction", e) &&
         In(textureless_fraction, 0, 1, "city.textureless_fraction", e) &&
         In(trees, 0, 10000, "city.trees", e) && In(cars, 0, 10000, "city.cars", e);
}

bool CameraSynthOptions::Check(std::string* e) const {
  if (model != "pinhole" && model != "rpc") {
    *e = StrCat("cameras.model: expected \"pinhole\" or \"rpc\", got \"", model, "\"");
    return false;
  }
  if (!(In(views, 1, 100, "cameras.views", e) && In(strips, 1, views, "cameras.strips", e) &&
        In(gsd_m, 0.005, 5, "cameras.gsd_m", e) && In(width, 32, 4000, "cameras.width", e) &&
        In(height, 32, 3000, "cameras.height", e) &&
        In(flying_height_m, 10, 1e6, "cameras.flying_height_m", e) &&
        In(base_to_height, 0.001, 2, "cameras.base_to_height", e) &&
        In(strip_base_to_height, 0.001, 2, "cameras.strip_base_to_height", e) &&
        In(attitude_noise_deg, 0, 10, "cameras.attitude_noise_deg", e) &&
        In(oblique_views, 0, 16, "cameras.oblique_views", e) &&
        In(oblique_tilt_deg, 5, 60, "cameras.oblique_tilt_deg", e)))
    return false;
  if (model == "rpc") return true;  // fore/aft views of one track always overlap
  // Neighbours must share a view of the ground, or nothing can be matched between them.
  const double footprint_w = width * gsd_m, footprint_h = height * gsd_m;
  const double base = base_to_height * flying_height_m;
  if (views > strips && base >= 0.9 * footprint_w) {
    *e = StrCat("cameras.base_to_height: a base of ", base, " m leaves no overlap between "
                "neighbouring views (footprint ", footprint_w, " m wide)");
    return false;
  }
  if (strips > 1 && strip_base_to_height * flying_height_m >= 0.9 * footprint_h) {
    *e = StrCat("cameras.strip_base_to_height: strips ", strip_base_to_height * flying_height_m,
                " m apart leave no overlap (footprint ", footprint_h, " m high)");
    return false;
  }
  return true;
}

namespace {
bool CheckBits(const RenderSynthOptions& o, std::string* e) {
  if (o.bits != 8 && o.bits != 11 && o.bits != 12 && o.bits != 14 && o.bits != 16) {
    *e = StrCat("render.bits: expected 8, 11, 12, 14 or 16, got ", o.bits);
    return false;
  }
  const double top = std::ldexp(1.0, o.bits) - 1;
  if (!In(o.dark_dn, 0, top, "render.dark_dn", e) || !In(o.bright_dn, 0, top, "render.bright_dn", e)) return false;
  if (!(o.dark_dn == 0 && o.bright_dn == 0) && !(o.dark_dn < o.bright_dn)) {
    *e = StrCat("render.dark_dn must be below render.bright_dn, got ", o.dark_dn, " and ", o.bright_dn);
    return false;
  }
  if (o.bits == 8 && (o.dark_dn != 0 || o.bright_dn != 0 || o.nbits_tag)) {
    *e = "render.dark_dn, bright_dn and nbits_tag apply to render.bits above 8";
    return false;
  }
  return true;
}
}  // namespace

bool RenderSynthOptions::Check(std::string* e) const {
  return In(sun_azimuth_deg, -360, 360, "render.sun_azimuth_deg", e) &&
         In(sun_elevation_deg, 5, 90, "render.sun_elevation_deg", e) &&
         In(ambient, 0, 1, "render.ambient", e) && In(noise_dn, 0, 50, "render.noise_dn", e) &&
         In(supersampling, 1, 4, "render.supersampling", e) && CheckBits(*this, e);
}

bool LidarSynthOptions::Check(std::string* e) const {
  return In(density, 0.1, 200, "lidar.density", e) &&
         In(altitude_m, 50, 1e4, "lidar.altitude_m", e) &&
         In(scan_angle_deg, 1, 40, "lidar.scan_angle_deg", e) &&
         In(strips_per_direction, 1, 10, "lidar.strips_per_direction", e) &&
         In(range_noise_m, 0, 1, "lidar.range_noise_m", e) &&
         In(tree_transmission, 0, 1, "lidar.tree_transmission", e) &&
         In(noise_fraction, 0, 0.1, "lidar.noise_fraction", e) &&
         In(extent_margin_m, -1, 1e4, "lidar.extent_margin_m", e) && In(tile_m, 0, 1e5, "lidar.tile_m", e);
}

bool MisregistrationOptions::Check(std::string* e) const {
  return In(rotation_deg, 0, 5, "misregistration.rotation_deg", e) &&
         In(position_m, 0, 100, "misregistration.position_m", e) &&
         In(rpc_bias_px, 0, 1000, "misregistration.rpc_bias_px", e);
}

bool GcpSynthOptions::Check(std::string* e) const {
  return In(count, 0, 10000, "gcp.count", e) && In(noise_px, 0, 20, "gcp.noise_px", e) &&
         In(check_fraction, 0, 1, "gcp.check_fraction", e) &&
         In(ground_sigma_m, 0.0001, 10, "gcp.ground_sigma_m", e);
}

void SynthOptions::Check() const {
  std::string e;
  DIMKIT_REQUIRE(!name.empty(), "name: must not be empty");
  if (!(city.Check(&e) && cameras.Check(&e) && render.Check(&e) && lidar.Check(&e) &&
        misregistration.Check(&e) && gcp.Check(&e)))
    throw InputError(e);
  DIMKIT_REQUIRE(cameras.model != "rpc" || cameras.strips == 1, "cameras.strips: RPC scenes have one track (1), got ", cameras.strips);
  // The image block must sit inside the scene, or the views look at nothing.
  const double block_w = cameras.width * cameras.gsd_m +
                         (cameras.model == "rpc" ? 0.0 : cameras.base_to_height * cameras.flying_height_m *
                             ((cameras.views + cameras.strips - 1) / cameras.strips - 1));
  DIMKIT_REQUIRE(block_w <= city.width_m, "city.width_m: ", city.width_m,
                 " m is smaller than the image block (", block_w, " m along the strips)");
}

SynthOptions SynthOptionsFromJson(const nlohmann::json& j, const std::string& source) {
  SynthOptions o;
  try {
    ReadObject(j, TopFields(), &o, "");
  } catch (const InputError& e) {
    throw InputError(StrCat(source, ": ", e.what()));
  }
  return o;
}

nlohmann::json SynthOptionsToJson(const SynthOptions& o) { return WriteObject(TopFields(), o); }

}  // namespace dimkit::sim
