// libFuzzer target for one of the YAML readers (clang only; see CMakeLists.txt), chosen at
// compile time by PICKPLACE_FUZZ_READER: any bytes either read or are refused with
// pickplace::Error; anything else (another exception, a crash, a sanitizer report, a hang) is a
// finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "pickplace/camera/camera_io.h"
#include "pickplace/cell/work_cell.h"
#include "pickplace/core/error.h"
#include "pickplace/core/yaml.h"
#include "pickplace/datasets/dataset.h"
#include "pickplace/motion/robot_model.h"
#include "pickplace/vision/color_classes.h"

namespace {

namespace fs = std::filesystem;

#define PICKPLACE_READER_robot 1
#define PICKPLACE_READER_cell 2
#define PICKPLACE_READER_camera 3
#define PICKPLACE_READER_colors 4
#define PICKPLACE_READER_dataset 5
#define PICKPLACE_CONCAT(a, b) a##b
#define PICKPLACE_READER_ID(name) PICKPLACE_CONCAT(PICKPLACE_READER_, name)
#define PICKPLACE_THIS_READER PICKPLACE_READER_ID(PICKPLACE_FUZZ_READER)

#if PICKPLACE_THIS_READER == PICKPLACE_READER_dataset
// The dataset reader takes a file: each input is written to this process's own folder.
const fs::path& ScratchFolder() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("pickplace_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}
#endif

void Read(const std::string& text) {
#if PICKPLACE_THIS_READER == PICKPLACE_READER_robot
  pickplace::motion::RobotModel::FromYaml(pickplace::YamlNode::LoadString(text, "fuzz.yaml"));
#elif PICKPLACE_THIS_READER == PICKPLACE_READER_cell
  // A camera named by file resolves against a folder that does not exist (then the built-ins).
  pickplace::cell::ReadWorkCell(pickplace::YamlNode::LoadString(text, "fuzz.yaml"), "/nonexistent");
#elif PICKPLACE_THIS_READER == PICKPLACE_READER_camera
  pickplace::camera::ReadCamera(pickplace::YamlNode::LoadString(text, "fuzz.yaml"));
#elif PICKPLACE_THIS_READER == PICKPLACE_READER_colors
  pickplace::vision::ReadColorClasses(pickplace::YamlNode::LoadString(text, "fuzz.yaml"));
#elif PICKPLACE_THIS_READER == PICKPLACE_READER_dataset
  const fs::path manifest = ScratchFolder() / "dataset.yaml";
  {
    std::ofstream out(manifest, std::ios::binary | std::ios::trunc);
    out << text;
  }
  pickplace::datasets::ReadManifest(manifest);
#else
#error "PICKPLACE_FUZZ_READER must be robot, cell, camera, colors or dataset"
#endif
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    Read(text);
  } catch (const pickplace::Error&) {
    // Refused with a reason: the expected outcome for most inputs.
  }
  return 0;
}
