#include "server/cli/Commands.h"
#include "server/cli/Console.h"

#include <iostream>

int main(int argc, char** argv) {
  using namespace towerscan::server;
  CLI::App app{"towerscan: virtual pre-assembly of steel bridge-tower segments from laser scans",
               "towerscan"};
  app.set_version_flag("--version", std::string("towerscan ") + TOWERSCAN_VERSION);
  app.require_subcommand(1);
  addGlobalOptions(app);
  int exit_code = kExitOk;
  registerInfoCommand(app, exit_code);
  registerSynthCommand(app, exit_code);
  registerAnalyzeCommand(app, exit_code);
  registerCheckCommand(app, exit_code);
  registerErectCommand(app, exit_code);
  registerSynthTowerCommand(app, exit_code);
  registerServeCommand(app, exit_code);
  registerWorkerCommand(app, exit_code);
  registerRunJobCommand(app, exit_code);
  addHelpFooters(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  return exit_code;
}
