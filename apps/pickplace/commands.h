// The list of subcommands; main() registers each in this order (also the --help order).
#pragma once

#include "command.h"

namespace pickplace::app {

void RegisterVersionCommand(CLI::App& app, const CommandContext& ctx);
void RegisterFkCommand(CLI::App& app, const CommandContext& ctx);
void RegisterIkCommand(CLI::App& app, const CommandContext& ctx);
void RegisterSynthCommand(CLI::App& app, const CommandContext& ctx);
void RegisterCalibrateCommand(CLI::App& app, const CommandContext& ctx);
void RegisterCornersCommand(CLI::App& app, const CommandContext& ctx);
void RegisterDetectCommand(CLI::App& app, const CommandContext& ctx);
void RegisterPlanCommand(CLI::App& app, const CommandContext& ctx);
void RegisterRegisterCommand(CLI::App& app, const CommandContext& ctx);
void RegisterLocateCommand(CLI::App& app, const CommandContext& ctx);
void RegisterArmCommand(CLI::App& app, const CommandContext& ctx);
void RegisterArmsimCommand(CLI::App& app, const CommandContext& ctx);
void RegisterSortCommand(CLI::App& app, const CommandContext& ctx);
void RegisterReportCommand(CLI::App& app, const CommandContext& ctx);
void RegisterColorsCommand(CLI::App& app, const CommandContext& ctx);
void RegisterTicTacToeCommand(CLI::App& app, const CommandContext& ctx);
void RegisterTrackCommand(CLI::App& app, const CommandContext& ctx);
// Subcommands added by later work register here.

}  // namespace pickplace::app
