#include <gtest/gtest.h>

#include "format/status.h"

namespace pdeanim {
namespace {

TEST(Status, CodesAreStableAndNamed) {
  // The numeric codes are part of the C API; renumbering one breaks every binding.
  EXPECT_EQ(static_cast<int>(ErrorCode::Truncated), 3);
  EXPECT_EQ(static_cast<int>(ErrorCode::ChecksumMismatch), 6);
  EXPECT_EQ(static_cast<int>(ErrorCode::NotAvailable), 11);
  Status s(ErrorCode::Corrupt, "chunk 'SEGM' at offset 12: bad term count");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.toString(), "Corrupt: chunk 'SEGM' at offset 12: bad term count");
  EXPECT_TRUE(Status().ok());
}

}  // namespace
}  // namespace pdeanim
