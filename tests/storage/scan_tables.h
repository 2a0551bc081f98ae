#pragma once

// The scan tables as a database's sqlite_schema holds them, for tests that
// check a database has the one definition of storage/scan_schema.h.

#include <string>

#include "storage/database.h"
#include "storage/scan_schema.h"

namespace utcell::storage::testing {

/// Every sqlite_schema row of `scans`, `scan_chunks` and `scan_samples`
/// (tables and their automatic indexes), one "type name: sql" line each, in
/// name order: the text SQLite keeps, so two databases compare byte for byte.
inline std::string ScanTablesSchema(Database& db) {
  Statement s = db.Prepare(
      "SELECT type, name, coalesce(sql, '') FROM sqlite_schema "
      "WHERE tbl_name IN ('scans', 'scan_chunks', 'scan_samples') "
      "ORDER BY name");
  std::string schema;
  while (s.Step())
    schema +=
        s.ColumnText(0) + " " + s.ColumnText(1) + ": " + s.ColumnText(2) + "\n";
  return schema;
}

/// ScanTablesSchema of an empty database given CreateScanTablesSql(home).
inline std::string ScanTablesSchemaOf(ScanTablesHome home) {
  Database db(":memory:");
  db.Execute(CreateScanTablesSql(home));
  return ScanTablesSchema(db);
}

}  // namespace utcell::storage::testing
