#include "storage/quota.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "storage/migrations.h"
#include "storage/scan_file.h"
#include "tests/storage/temp_dir.h"

namespace utcell::storage {
namespace {

using testing::TempDir;

TEST(Quota, NoneWithoutOne) {
  TempDir dir;
  Database db = OpenAndMigrate(dir.File("q.db"));
  ApplyQuota(db, 0);  // 0: no quota, the connection is left as it is
  EXPECT_FALSE(QuotaFreeBytes(db));
}

// 1 MiB + 1 byte at 16 KiB a page: 65 pages (page_size × count ≥ the quota),
// of which the migrated schema uses some; the rest is what may still be
// written.
TEST(Quota, RoundsUpToWholePagesAndCountsWhatIsLeft) {
  TempDir dir;
  Database db = OpenAndMigrate(dir.File("q.db"));
  const std::int64_t page = db.QueryInt64("PRAGMA page_size");
  ApplyQuota(db, (1u << 20) + 1);
  const std::int64_t pages = ((1 << 20) + 1 + page - 1) / page;
  EXPECT_EQ(db.QueryInt64("PRAGMA max_page_count"), pages);
  const std::int64_t used = db.QueryInt64("PRAGMA page_count") -
                            db.QueryInt64("PRAGMA freelist_count");
  ASSERT_TRUE(QuotaFreeBytes(db));
  EXPECT_EQ(*QuotaFreeBytes(db),
            static_cast<std::uint64_t>((pages - used) * page));
}

// The scan files beside the database take their bytes out of its share.
TEST(Quota, TheScanFilesCountAgainstIt) {
  TempDir dir;
  const std::string path = dir.File("q.db");
  Database db = OpenAndMigrate(path);
  const ScanFiles files(path);
  ASSERT_TRUE(files.enabled());
  ApplyQuota(db, 4u << 20);
  const std::uint64_t alone = *QuotaFreeBytes(db);
  {
    std::filesystem::create_directories(
        std::filesystem::path(files.PathOf("0123456789abcdef")).parent_path());
    std::ofstream scan(files.PathOf("0123456789abcdef"), std::ios::binary);
    scan << std::string(1u << 20, 'x');
  }
  ApplyQuota(db, 4u << 20);
  EXPECT_EQ(*QuotaFreeBytes(db), alone - (1u << 20));
}

}  // namespace
}  // namespace utcell::storage
