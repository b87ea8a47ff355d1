#pragma once
/// The few POSIX file steps the on-disk stores share (SharedDirStore, ResumableUploads).

#include <filesystem>
#include <string>

namespace towerscan::storage {

/// Throws the FileError of errno for `what` ("write upload: No space left on device").
[[noreturn]] void throwErrno(const std::string& what);
/// 32 random hex digits, for names no client chooses.
[[nodiscard]] std::string randomName();
/// fsyncs a folder, so that a rename or a new file in it survives a crash (on NFS too).
void fsyncDir(const std::filesystem::path& dir);

}  // namespace towerscan::storage
