// The camera models the project knows, by name. The models themselves live one per header
// (kannala_brandt4.h, scaramuzza.h, pinhole_radtan.h); camera_models.h lists them.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace pickplace::camera {

enum class CameraModelType {
  kKannalaBrandt4,  // "kb4": OpenCV cv::fisheye (Kannala-Brandt, 4 coefficients)
  kScaramuzza,      // "scaramuzza": MATLAB fisheyeIntrinsics (Scaramuzza's omnidirectional model)
  kPinholeRadtan,   // "pinhole": OpenCV's pinhole with 5 radial-tangential coefficients
};

// The name used in files and on the command line: "kb4", "scaramuzza", "pinhole".
std::string_view CameraModelName(CameraModelType type);

// Parses a name as written by CameraModelName. Throws pickplace::Error quoting `name` and listing
// the valid names.
CameraModelType ParseCameraModelType(std::string_view name);

// Every model type, in the order of the model list (camera_models.h).
std::vector<CameraModelType> AllCameraModelTypes();

// "kb4, scaramuzza, pinhole": for help texts and error messages.
std::string CameraModelNamesList();

}  // namespace pickplace::camera
