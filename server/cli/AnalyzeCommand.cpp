#include "server/cli/Commands.h"

#include <iostream>

namespace towerscan::server {

void registerAnalyzeCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand("analyze", "(not built yet)");
  command->callback([&exit_code] {
    std::cerr << "towerscan analyze: this command is not built yet\n";
    exit_code = kExitFailure;
  });
}

}  // namespace towerscan::server
