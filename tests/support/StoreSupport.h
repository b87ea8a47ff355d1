#pragma once
/// Recording scans in a store as an upload does, for the suites that link the storage layer.

#include "storage/ScanFiles.h"
#include "storage/SharedDirStore.h"
#include "storage/Store.h"

#include <string>

namespace towerscan::testing {

/// Records `scan` with a received file holding `bytes` (placed under scans/<id>.<format>).
inline storage::ScanCreation addScan(storage::Store& store, const storage::FileStore& files,
                                     const storage::NewScan& scan,
                                     const std::string& bytes = "ply") {
  storage::UploadFile file(files);
  file.write(bytes.data(), bytes.size());
  file.finish();
  return store.createScan(scan, {&file, {}, {}});
}

}  // namespace towerscan::testing
