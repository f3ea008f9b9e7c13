// `pickplace`: the toolkit's one command-line program. Subcommands live in commands/.
#include <glog/logging.h>
#include <spdlog/spdlog.h>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli_checks.h"
#include "commands.h"
#include "pickplace/core/error.h"
#include "pickplace/core/logging.h"
#include "pickplace/core/version.h"

namespace pickplace::app {

void PrintJson(const nlohmann::json& value) { fmt::print("{}\n", value.dump(2)); }

namespace {

// -v was given (read before parsing).
bool g_verbose = false;

// The one line a failure prints, with the number of held warnings it leaves unprinted.
void PrintFailure(const std::string& kind, const std::string& message) {
  const int held = DiscardHeldLogs();
  const std::string note = held == 0 ? ""
                                     : fmt::format(" ({} warning{} before it: -v shows {})", held,
                                                   held == 1 ? "" : "s", held == 1 ? "it" : "them");
  std::string line = message;
  for (char& c : line) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!line.empty() && line.back() == ' ') line.pop_back();
  fmt::print(stderr, "pickplace: {}: {}{}\n", kind, line, note);
}

// What an unexpected exception says to the user: a library's own diagnostic (OpenCV's assertion
// text with its source path) only with -v; otherwise the function it failed in.
std::string InternalErrorMessage(const std::string& what) {
  constexpr std::string_view kOpenCvPrefix = "OpenCV(";
  if (what.rfind(kOpenCvPrefix, 0) != 0 || g_verbose) return what;
  std::string function;
  if (const size_t at = what.find("in function '"); at != std::string::npos) {
    const size_t start = at + std::string_view("in function '").size();
    function = what.substr(start, what.find('\'', start) - start);
  }
  return fmt::format(
      "an image operation failed inside OpenCV{}; please report the command line "
      "(-v shows OpenCV's message)",
      function.empty() ? "" : " (" + function + ")");
}

// The parser's message as one line, with where to look next.
std::string UsageMessage(const CLI::App& app, const CLI::ParseError& e,
                         const std::vector<std::string>& args) {
  std::string message = e.what();
  // The subcommand the user gave, if any, and whether the first word names one.
  const CLI::App* sub = &app;
  std::string path = "pickplace";
  for (const std::string& arg : args) {
    if (arg.empty() || arg[0] == '-') continue;
    const CLI::App* found = nullptr;
    for (const CLI::App* s : sub->get_subcommands({})) {
      if (s->get_name() == arg) found = s;
    }
    if (found == nullptr) {
      if (sub == &app) {
        std::vector<std::string> names;
        for (const CLI::App* s : app.get_subcommands({})) names.push_back(s->get_name());
        return fmt::format("'{}' is not a subcommand (one of: {})", arg, fmt::join(names, ", "));
      }
      break;
    }
    sub = found;
    path += " " + found->get_name();
  }
  if (dynamic_cast<const CLI::RequiredError*>(&e) != nullptr &&
      message.find("subcommand") != std::string::npos) {
    std::vector<std::string> names;
    for (const CLI::App* s : sub->get_subcommands({})) names.push_back(s->get_name());
    message = fmt::format("{} needs a subcommand (one of: {})", path, fmt::join(names, ", "));
  }
  for (char& c : message) {
    if (c == '\n') c = ' ';
  }
  return fmt::format("{} (see {} --help)", message, path);
}

int Run(int argc, char** argv) {
  GlobalOptions global;
  int exit_code = kExitOk;
  std::string no_result;
  const CommandContext ctx{&global, &exit_code, &no_result};
  const std::vector<std::string> args(argv + 1, argv + argc);
  // Logging is set up before parsing (the verbose flag is looked up directly), so nothing the
  // parse or a command logs escapes the policy of command.h.
  for (const std::string& a : args) {
    if (a == "-v" || a == "--verbose") global.verbose = true;
  }
  g_verbose = global.verbose;
  ConfigureCommandLogging(global.verbose);
  FLAGS_minloglevel = global.verbose ? google::GLOG_WARNING : google::GLOG_ERROR;

  CLI::App app{"pickplace: calibration and motion for vision-guided pick and place", "pickplace"};
  app.set_version_flag("--version", std::string(kVersion));
  // Global flags are accepted before or after the subcommand.
  app.fallthrough();
  app.add_flag("--json", global.json, "Machine-readable output (JSON) on stdout");
  app.add_flag("-v,--verbose", global.verbose, "Debug logging on stderr");
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success, 1 bad input or configuration, 2 a command line that does not "
      "parse, 3 a valid request without a usable result; every failure is one line on stderr.");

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
  RegisterTrackCommand(app, ctx);
  // Further Register<Name>Command(app, ctx) calls go above this line, one per subcommand.
  AddValueChecks(&app);

  if (const std::string bad = NonFiniteNegativeToken(args); !bad.empty()) {
    PrintFailure("usage", bad);
    return kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    PrintFailure("usage", UsageMessage(app, e, args));
    return kExitUsage;
  }
  if (exit_code == kExitNoResult && !no_result.empty()) {
    PrintFailure("no result", no_result);
  } else if (exit_code == kExitNoResult) {
    DiscardHeldLogs();  // the command printed why as its result (ik, plan)
  } else {
    WriteHeldLogs();
  }
  return exit_code;
}

}  // namespace
}  // namespace pickplace::app

int main(int argc, char** argv) {
  // glog (Ceres logs through it) to stderr only, never to files; main() sets its level.
  FLAGS_logtostderr = true;
  google::InitGoogleLogging(argv[0]);
  try {
    return pickplace::app::Run(argc, argv);
  } catch (const pickplace::Error& e) {
    pickplace::app::PrintFailure("error", e.what());
    return pickplace::app::kExitError;
  } catch (const std::exception& e) {
    pickplace::app::PrintFailure("internal error", pickplace::app::InternalErrorMessage(e.what()));
    return pickplace::app::kExitError;
  }
}
