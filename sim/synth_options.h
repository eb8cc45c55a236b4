// Options of the synthetic scene generator (`dimkit synth --config FILE.json`).
// Every field has a default; the JSON config may set any subset, with the same nesting and
// names as here. Unknown keys are errors (typos must not pass silently), and Check() names the
// key of any value out of range.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/camera.h"

namespace dimkit::sim {

struct CitySynthOptions {
  double width_m = 180;            // scene extent along world x, metres
  double depth_m = 150;            // along world y
  double terrain_slope_pct = 2.0;  // gentle slope of the ground plane, percent
  int buildings = 30;              // number of buildings, 10-60 in the aerial configurations
  double min_height_m = 3;         // building heights (eaves) are drawn in [min, max]
  double max_height_m = 40;
  double min_street_m = 3;         // street widths are drawn in [min, max]
  double max_street_m = 10;
  double block_min_m = 16;         // block sizes between streets
  double block_max_m = 30;
  double grid_rotation_deg = 12;   // the street grid is rotated against the image axes
  double courtyard_fraction = 0.15;  // share of buildings built around a courtyard
  double gabled_fraction = 0.35;     // share of pitched roofs (gabled), and hipped below
  double hipped_fraction = 0.2;
  double textureless_fraction = 0.15;  // share of flat roofs without any texture
  int trees = 25;
  int cars = 20;
  bool Check(std::string* error) const;
};

struct CameraSynthOptions {
  // "pinhole": an aerial frame-camera block. "rpc": a pushbroom-like satellite sensor whose
  // views look fore and aft along one track (B/H between neighbours = base_to_height); each
  // view is written as an RPC00B fitted to the sensor, and its truth is a height map.
  std::string model = "pinhole";
  int views = 5;                  // nadir views, along `strips` flight strips
  int strips = 2;
  double gsd_m = 0.08;            // ground sampling distance at the mean ground height
  int width = 768;                // image size in pixels (up to 4000 x 3000)
  int height = 576;
  double flying_height_m = 120;   // above the mean ground height (f = height / gsd)
  double base_to_height = 0.1;    // along-strip base / height between neighbours (0.06-0.13)
  double strip_base_to_height = 0.08;  // across-strip spacing / height
  double attitude_noise_deg = 0.8;  // random roll/pitch/yaw of each view (a real block is not
                                    // perfectly nadir)
  int oblique_views = 0;          // extra views tilted by `oblique_tilt_deg`
  double oblique_tilt_deg = 35;
  OpenCvDistortion distortion;          // OpenCV Brown coefficients applied to every view
  bool Check(std::string* error) const;
};

struct RenderSynthOptions {
  double sun_azimuth_deg = 135;    // clockwise from north (world +y)
  double sun_elevation_deg = 50;
  double ambient = 0.3;            // share of light that reaches shadows
  double noise_dn = 1.5;           // sensor noise, standard deviation in grey levels
  int supersampling = 2;           // n x n rays per pixel for the image (depth: pixel centre)
  // Radiometry of the written images: 8 bits (Byte), or 11 / 12 / 14 / 16 bits in UInt16 as
  // satellite products store them, the 0-255 rendering mapped linearly onto dark_dn..bright_dn
  // before rounding (0, 0: the full 0..2^bits - 1), NBITS declared in the file when nbits_tag.
  int bits = 8;
  double dark_dn = 0, bright_dn = 0;
  bool nbits_tag = false;
  bool Check(std::string* error) const;
};

struct LidarSynthOptions {
  double density = 12;             // points per square metre over the scene
  double altitude_m = 450;         // above the mean ground height
  double scan_angle_deg = 20;      // +/- across track
  int strips_per_direction = 2;    // flight lines along x and again along y
  double range_noise_m = 0.02;     // standard deviation along the beam
  double tree_transmission = 0.35; // chance that a pulse passes a tree canopy
  double noise_fraction = 0.0005;  // share of isolated outliers (class 7, "low/high noise")
  // The Lidar tile covers the ground footprint of the image block plus this margin in metres
  // (as a survey is cut to its area of interest); negative = the whole scene.
  double extent_margin_m = 20;
  // Written as a grid of square LAS tiles of this side (metres, as national programmes deliver
  // them) instead of one file; 0 = one file.
  double tile_m = 0;
  bool Check(std::string* error) const;
};

struct MisregistrationOptions {
  double rotation_deg = 0.01;      // angle of the rotation error of every camera written
  double position_m = 0.15;        // length of the centre error
  // RPC views: an image-space pointing bias of this length (px, random direction) added to each
  // given RPC on top of the position error, as the relative pointing errors of real satellite
  // RPCs (about a pixel within one Pleiades pass). synth.json lists each view's bias.
  double rpc_bias_px = 0;
  bool Check(std::string* error) const;
};

struct GcpSynthOptions {
  int count = 24;                  // ground control points (roof corners, road markings)
  double noise_px = 0.3;           // observation noise, standard deviation in pixels
  double check_fraction = 0.2;     // share marked role=check
  double ground_sigma_m = 0.03;    // written as sx, sy, sz
  bool Check(std::string* error) const;
};

struct SynthOptions {
  std::string name = "synthetic-block";
  std::string crs = "EPSG:2154";   // Lambert-93: large coordinates exercise double precision
  double origin_x = 600000;        // world coordinates of the scene's local origin
  double origin_y = 6800000;
  double ground_height_m = 150;    // mean terrain height
  uint64_t seed = 1;
  CitySynthOptions city;
  CameraSynthOptions cameras;
  RenderSynthOptions render;
  LidarSynthOptions lidar;
  MisregistrationOptions misregistration;
  GcpSynthOptions gcp;

  // Throws InputError naming the first key out of range.
  void Check() const;
};

// Reads options from a JSON object; keys absent keep their defaults. `source` names the file
// in messages. Throws InputError on unknown keys or wrong types.
SynthOptions SynthOptionsFromJson(const nlohmann::json& j, const std::string& source);
nlohmann::json SynthOptionsToJson(const SynthOptions& options);

}  // namespace dimkit::sim
