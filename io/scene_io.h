// Scene manifests, camera JSON, GCP CSV and RPC coefficient files (formats.md).
// Parsing is strict: unknown keys, wrong types and out-of-range values are InputErrors naming
// the file, the field (or line) and what was expected. Relative paths are resolved against the
// folder of the file that names them.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <optional>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/scene.h"

namespace dimkit::io {

// Reads a camera JSON ("pinhole" or "rpc"). `world_crs` is the scene's CRS (needed by RPC).
// `image_path` (optional) is the camera's image: an RPC camera whose coefficients are those of the
// full product (.geom, RPC_*.XML, _RPC.TXT, .RPB beside a crop) takes the crop's origin in the
// product from the image's geotransform when that is a pixel grid (scale 1, no rotation, no CRS,
// as CARS' and shareloc's crops carry it), unless the camera gives "rpc_origin": [col, row].
std::unique_ptr<Camera> ReadCamera(const std::string& path, const std::string& world_crs = "",
                                   const std::string& image_path = "");
// The camera of a scene image, checked against the image itself (its raster header): InputError
// naming both when the image is missing or of another size.
std::unique_ptr<Camera> ReadImageCamera(const SceneImage& image, const std::string& world_crs);
// The same check for a camera from elsewhere: `image_path` must exist and be camera-sized;
// `camera_source` names where the camera came from in the message.
void CheckImageSize(const std::string& image_path, const Camera& camera, const std::string& camera_source);
// Writes a pinhole camera JSON (atomic). RPC cameras: WriteRpcCamera.
void WritePinholeCamera(const std::string& path, const PinholeCamera& camera);
// Writes an RPC camera JSON whose "rpc" points to rpc_file (relative to the JSON if possible).
// `rpc_origin` (when set) is written as given (see ReadCamera).
void WriteRpcCamera(const std::string& path, int width, int height, const std::string& rpc_file,
                    const std::array<double, 6>& correction,
                    const std::optional<std::array<double, 2>>& rpc_origin = std::nullopt);
nlohmann::json PinholeToJson(const PinholeCamera& camera);

// RPC00B coefficients from a _RPC.TXT, an .RPB, or any raster with RPC metadata (GDAL).
RpcCoefficients ReadRpcCoefficients(const std::string& path);
// Writes coefficients in _RPC.TXT form (the form GDAL reads beside an image).
void WriteRpcTxt(const std::string& path, const RpcCoefficients& rpc);

Scene ReadScene(const std::string& path);
// Writes a manifest; image/camera/lidar/gcp paths are written relative to the manifest folder.
void WriteScene(const std::string& path, const Scene& scene);
nlohmann::json SceneToJson(const Scene& scene, const std::string& manifest_dir);

std::vector<GroundPoint> ReadGroundPoints(const std::string& path);
std::vector<GcpObservation> ReadObservations(const std::string& path);
void WriteGroundPoints(const std::string& path, const std::vector<GroundPoint>& points);
void WriteObservations(const std::string& path, const std::vector<GcpObservation>& obs);

// Parses a JSON file; syntax errors name the file, line and column.
nlohmann::json ReadJsonFile(const std::string& path);
// Writes pretty JSON atomically.
void WriteJsonFile(const std::string& path, const nlohmann::json& j);

// Resolves `relative` against the folder of `anchor_file` (absolute paths stay as they are).
std::string ResolvePath(const std::string& anchor_file, const std::string& relative);

}  // namespace dimkit::io
