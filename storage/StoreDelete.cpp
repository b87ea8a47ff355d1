// Store::deleteScan, apart from Store.cpp (which is near the size limit).
#include "storage/Store.h"

#include "storage/Dialect.h"

namespace towerscan::storage {

ScanDeletion Store::deleteScan(Id scan_id) {
  return with([&](Connection& db) {
    Transaction tx(db);
    ScanDeletion out;
    {
      Statement s(db, "SELECT file_path FROM scans WHERE id = ?");
      s.bind(1, scan_id);
      if (!s.step()) {
        out.outcome = ScanDeletion::Outcome::NotFound;
        return out;
      }
      out.files.push_back(s.text(0));
    }
    {
      // Every job of the scan, locked, so that none is claimed before it is deleted.
      Statement s(db,
                  "SELECT id, state FROM jobs WHERE scan_id = ? ORDER BY id" + lockRows(db, false));
      s.bind(1, scan_id);
      while (s.step()) {
        if (s.text(1) != "running") continue;
        out.outcome = ScanDeletion::Outcome::JobRunning;
        out.running_job = s.integer(0);
        out.files.clear();
        return out;
      }
    }
    {
      // Station 1 is the scan's own file, already listed.
      Statement s(db, "SELECT path FROM station_files WHERE scan_id = ? AND path != ?");
      s.bind(1, scan_id).bind(2, out.files[0]);
      while (s.step()) out.files.push_back(s.text(0));
    }
    Statement(db, "DELETE FROM assembly_checks WHERE upper_scan = ?1 OR lower_scan = ?1")
        .bind(1, scan_id)
        .run();
    out.checks = db.changes();
    Statement(db, "DELETE FROM jobs WHERE scan_id = ?").bind(1, scan_id).run();
    out.jobs = db.changes();
    for (const char* table : {"face_samples", "face_analyses", "station_files"}) {
      Statement(db, std::string("DELETE FROM ") + table + " WHERE scan_id = ?")
          .bind(1, scan_id)
          .run();
    }
    Statement(db, "DELETE FROM scans WHERE id = ?").bind(1, scan_id).run();
    tx.commit();
    return out;
  });
}

}  // namespace towerscan::storage
