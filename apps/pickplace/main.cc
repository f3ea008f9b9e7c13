// `pickplace`: the toolkit's one command-line program. Subcommands live in commands/.
#include <spdlog/spdlog.h>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "commands.h"
#include "pickplace/core/error.h"
#include "pickplace/core/logging.h"
#include "pickplace/core/version.h"

namespace pickplace::app {

void PrintJson(const nlohmann::json& value) { fmt::print("{}\n", value.dump(2)); }

namespace {

int Run(int argc, char** argv) {
  GlobalOptions global;
  int exit_code = kExitOk;
  const CommandContext ctx{&global, &exit_code};

  CLI::App app{"pickplace: calibration and motion for vision-guided pick and place", "pickplace"};
  app.set_version_flag("--version", std::string(kVersion));
  // Global flags are accepted before or after the subcommand.
  app.fallthrough();
  app.add_flag("--json", global.json, "Machine-readable output (JSON) on stdout");
  app.add_flag("-v,--verbose", global.verbose, "Debug logging on stderr");
  app.require_subcommand(1);
  app.parse_complete_callback([&global]() { ConfigureLogging(global.verbose); });

  RegisterVersionCommand(app, ctx);
  RegisterFkCommand(app, ctx);
  RegisterIkCommand(app, ctx);
  RegisterSynthCommand(app, ctx);
  RegisterCalibrateCommand(app, ctx);
  RegisterCornersCommand(app, ctx);
  RegisterDetectCommand(app, ctx);
  RegisterPlanCommand(app, ctx);
  RegisterRegisterCommand(app, ctx);
  RegisterLocateCommand(app, ctx);
  RegisterArmCommand(app, ctx);
  RegisterArmsimCommand(app, ctx);
  RegisterSortCommand(app, ctx);
  RegisterReportCommand(app, ctx);
  RegisterColorsCommand(app, ctx);
  RegisterTicTacToeCommand(app, ctx);
  // Further Register<Name>Command(app, ctx) calls go above this line, one per subcommand.

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return exit_code;
}

}  // namespace
}  // namespace pickplace::app

int main(int argc, char** argv) {
  try {
    return pickplace::app::Run(argc, argv);
  } catch (const pickplace::Error& e) {
    fmt::print(stderr, "pickplace: error: {}\n", e.what());
    return pickplace::app::kExitError;
  } catch (const std::exception& e) {
    fmt::print(stderr, "pickplace: internal error: {}\n", e.what());
    return pickplace::app::kExitError;
  }
}
