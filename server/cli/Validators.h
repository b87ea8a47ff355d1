#pragma once
/// Argument checks shared by the subcommands, so that each problem reads the same everywhere.

#include <CLI/CLI.hpp>

#include <string>

namespace towerscan::server {

/// "" for a readable regular file; else "PATH: no such file" or "PATH: is a directory, not a
/// scan file". Every command that takes a file refuses with this (exit status 2).
[[nodiscard]] std::string scanFileProblem(const std::string& path);
/// CLI11 validator form of scanFileProblem.
[[nodiscard]] CLI::Validator scanFile();

/// The exit status for an engine error: 2 (as for a file on the command line) when a file
/// named by the user, such as a manifest's station file, is missing; else 1.
[[nodiscard]] int exitCodeFor(const std::exception& error);

/// A number >= `least`, refused as "must be at least 0 mm (got -5)"; `unit` may be empty.
[[nodiscard]] CLI::Validator atLeast(double least, const std::string& unit);

/// A file name ending in .svg (any case): "--svg faces" would write a file no viewer opens.
[[nodiscard]] CLI::Validator svgFileName();
/// A file name ending in .pdf (any case), for --pdf.
[[nodiscard]] CLI::Validator pdfFileName();

}  // namespace towerscan::server
